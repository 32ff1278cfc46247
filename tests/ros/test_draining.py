"""railtwin_ros.draining.PolledIntake: the executor never runs its subscriptions, a round takes all.

In the test process over DDS (no other node): messages published to a polled subscription stay
in the reader's history while the executor spins, and one round of the intake passes them all
on, the ``first`` topics before the others; ``take_first`` takes the ``first`` topics only. A
KEEP_LAST subscription is not polled.
"""

from __future__ import annotations

import time

import pytest
from railtwin_ros.draining import PolledIntake
from railtwin_ros.qos import stream_qos
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import String

from tests.ros.conftest import spin_for, spin_until

N = 40


@pytest.mark.ros
@pytest.mark.timeout(120)
def test_a_round_takes_every_queued_message_odometry_first(client: Node) -> None:
    intake = PolledIntake(client, period_s=1000.0)  # rounds only when the test calls take()
    got: list[tuple[str, str]] = []
    qos = stream_qos('reliable')
    intake.subscribe(String, '/intake/blocks', lambda m: got.append(('block', m.data)), qos)
    intake.subscribe(String, '/intake/odom', lambda m: got.append(('odom', m.data)), qos, first=True)
    blocks = client.create_publisher(String, '/intake/blocks', qos)
    odom = client.create_publisher(String, '/intake/odom', qos)
    matched = (blocks.get_subscription_count, odom.get_subscription_count)
    assert spin_until(client, lambda: all(count() == 1 for count in matched), 30)

    for i in range(N):  # the blocks are sent before the odometry
        blocks.publish(String(data=str(i)))
    for i in range(N):
        odom.publish(String(data=str(i)))
    spin_for(client, 1.0)  # the executor spins: it must not deliver any of them
    assert got == []
    deadline = time.monotonic() + 30
    while not got and time.monotonic() < deadline:  # take_first: the odometry only
        intake.take_first()
        time.sleep(0.1)
    assert got
    assert {k for k, _ in got} == {'odom'}

    rounds: list[list[tuple[str, str]]] = []
    deadline = time.monotonic() + 30
    while len(got) < 2 * N and time.monotonic() < deadline:
        before = len(got)
        intake.take()
        rounds.append(got[before:])
        time.sleep(0.2)
    assert len(got) == 2 * N
    for r in rounds:  # within a round every odometry message comes before every block
        kinds = [k for k, _ in r]
        assert kinds == sorted(kinds, key=lambda k: k != 'odom'), kinds
    for kind in ('block', 'odom'):
        assert [d for k, d in got if k == kind] == [str(i) for i in range(N)]  # each in order, none lost
    assert intake.rounds == len(rounds)


@pytest.mark.ros
@pytest.mark.timeout(120)
def test_a_keep_last_subscription_is_left_to_the_executor(client: Node) -> None:
    intake = PolledIntake(client, period_s=1000.0)
    got: list[str] = []
    sub = intake.subscribe(String, '/intake/sensor', lambda m: got.append(m.data), qos_profile_sensor_data)
    pub = client.create_publisher(String, '/intake/sensor', qos_profile_sensor_data)
    assert spin_until(client, lambda: pub.get_subscription_count() == 1, 30)
    deadline = time.monotonic() + 30
    while not got and time.monotonic() < deadline:  # best effort: a message may be missed, send again
        pub.publish(String(data='x'))
        spin_for(client, 0.1)
    assert got  # the executor delivered it, no round was taken
    assert intake.take() == 0  # nothing of it was polled
    assert sub.callback_group is client.default_callback_group
