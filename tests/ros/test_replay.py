"""The replay node plays the bundled (SYNTHETIC) reference bag: every block, in order, on time.

Real processes over DDS from the colcon install tree; the test process itself is an rclpy
client for the clock and the pause/resume/set_rate services.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from railtwin.bag import BagReader
from railtwin.bag.codec import stamp_to_ns
from railtwin.blocks import NS_PER_S
from railtwin_msgs.srv import SetRate
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from tests.conftest import ROOT, RosRun, last_json
from tests.ros.conftest import call_service, spin_until

BAG = ROOT / 'bags' / 'suspended_monorail_reference'


def _expected(offset_s: float) -> dict[str, list[int]]:
    with BagReader(BAG) as bag:
        start = bag.start_ns + round(offset_s * NS_PER_S)
        out: dict[str, list[int]] = {}
        for topic, block in bag.blocks():
            if block.stamp_ns >= start:
                out.setdefault(topic, []).append(block.next_index)
    return out


@pytest.mark.ros
@pytest.mark.parametrize(('rate', 'offset'), [(1.0, 145.0), (20.0, 100.0)])
def test_every_block_arrives_in_order_with_the_recorded_stamps(
    ros: RosRun, rate: float, offset: float
) -> None:
    expected = _expected(offset)
    topics = sorted(expected)
    monitor = ros.start('railtwin_ros', 'topic_monitor', topics=topics, timeout=3.0, quiet=True)
    replay = ros.start(
        'railtwin_ros',
        'replay',
        bag=str(BAG),
        rate=rate,
        start_offset=offset,
        delay=0.5,
        wait_for_subscribers=topics,  # the monitor matched on every topic: it sees the first block
    )
    ros.finish(replay, timeout=60)
    summary = last_json(ros.finish(monitor))
    assert summary['silent_topics'] == []
    for topic in topics:
        counts = summary['topics'][topic]
        assert counts['blocks'] == len(expected[topic]), topic
        assert counts['next_index'] == expected[topic][-1], topic
        assert counts['lost_samples'] == 0
        assert counts['repeated_blocks'] == 0
        assert counts['stamp_errors'] == 0  # stamps = recorded first stamp + index / rate


def _clock_ticks(node: Node, clocks: list[tuple[float, int]], ticks: int) -> list[tuple[float, int]]:
    """The next ``ticks`` /clock messages: (receive time s, bag time ns)."""
    clocks.clear()
    assert spin_until(node, lambda: len(clocks) >= ticks, 60.0), f'{len(clocks)} of {ticks} clock ticks'
    return list(clocks)


def _rate(ticks: list[tuple[float, int]]) -> float:
    """Bag seconds per wall second: the median slope over pairs of ticks >= 0.5 s apart.

    Every tick carries the bag time of its own publication (position = p0 + rate (now - w0)),
    so a late tick is not a wrong one; the median of many long pairs is immune to the odd late
    delivery of a loaded machine.
    """
    slopes = [
        (c1 - c0) / NS_PER_S / (t1 - t0)
        for i, (t0, c0) in enumerate(ticks)
        for t1, c1 in ticks[i + 1 :]
        if t1 - t0 >= 0.5
    ]
    assert slopes, 'ticks too close in time'
    return float(np.median(slopes))


@pytest.mark.ros
def test_pause_resume_and_rate_change_while_playing(ros: RosRun, client: Node, tmp_path: Path) -> None:
    del tmp_path
    clocks: list[tuple[float, int]] = []

    def on_clock(m: Clock) -> None:
        clocks.append((time.monotonic(), stamp_to_ns(m.clock)))

    client.create_subscription(Clock, '/clock', on_clock, 10)
    ros.start('railtwin_ros', 'replay', bag=str(BAG), start_paused=True, loop=True, delay=0.5)
    res = call_service(client, Trigger, '/replay/pause', Trigger.Request())  # idempotent while paused
    assert res.success
    assert len({c for _, c in _clock_ticks(client, clocks, 50)}) == 1  # paused: the clock stands
    assert call_service(client, Trigger, '/replay/resume', Trigger.Request()).success
    _clock_ticks(client, clocks, 2)  # the service reply may precede the next tick
    assert _rate(_clock_ticks(client, clocks, 150)) == pytest.approx(1.0, rel=0.2)
    request = SetRate.Request()
    request.rate = 4.0
    assert call_service(client, SetRate, '/replay/set_rate', request).success
    _clock_ticks(client, clocks, 2)
    assert _rate(_clock_ticks(client, clocks, 150)) == pytest.approx(4.0, rel=0.2)
    request.rate = -1.0
    refused = call_service(client, SetRate, '/replay/set_rate', request)
    assert not refused.success
    assert 'must be a number > 0' in refused.message
    # Not idempotent: sent once (a second request after a dropped response would toggle back).
    toggled = call_service(client, Trigger, '/replay/toggle_paused', Trigger.Request(), attempts=1)
    assert toggled.message == 'paused'
