"""Crashes: a recorder killed with kill -9 leaves a bag that ``railtwin bag recover`` repairs;
analysis_node killed with kill -9 and started again resumes within one window.

Real processes; the streams are the SYNTHETIC test source and the bundled SYNTHETIC reference.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from railtwin.bag import BagReader
from railtwin_msgs.msg import Spectrum
from rclpy.node import Node

from tests.conftest import ROOT, RosRun

BAG = ROOT / 'bags' / 'suspended_monorail_reference'


@pytest.mark.ros
def test_a_bag_of_a_killed_recorder_is_recovered(ros: RosRun, tmp_path: Path) -> None:
    broken = tmp_path / 'broken'
    recorder = ros.start('railtwin_ros', 'record', output=str(broken))
    # Runs until stopped; starts once the recorder is matched on every topic, so that each
    # stream in the bag begins at index 0.
    ros.start('railtwin_ros', 'synthetic_source', rate=2.0, start_delay=0.0, min_subscribers=1)
    time.sleep(6.0)  # discovery, then several seconds of signal at 2x, flushed every second
    recorder.send_signal(signal.SIGKILL)
    recorder.wait(timeout=10)
    assert not (broken / 'metadata.yaml').exists()  # the recording never closed
    fixed = tmp_path / 'fixed'
    done = subprocess.run(
        ['railtwin', 'bag', 'recover', str(broken), '--out', str(fixed), '--json'],
        capture_output=True,
        text=True,
        check=False,
        env=ros.env,
    )
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    with BagReader(fixed) as bag:
        per_topic: dict[str, list[int]] = {}
        for topic, block in bag.blocks():
            per_topic.setdefault(topic, []).append(block.first_sample_index)
    saved = sum(len(v) for v in per_topic.values())
    assert saved >= 13 * 40  # at least 2 s of signal of every location survived
    with BagReader(fixed) as bag:
        odom = sum(1 for _ in bag.odometry('/sim/odom'))
    assert report['saved_messages'] == saved + odom  # the report says what it saved
    assert report['truncated'] is True
    for indices in per_topic.values():
        # What survives is a contiguous prefix of each stream: every complete record, in order.
        assert indices == list(range(0, 100 * len(indices), 100))


@pytest.fixture
def client(ros: RosRun) -> Iterator[Node]:
    os.environ.update({k: ros.env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    rclpy.init()
    node = rclpy.create_node('crash_test_client')
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


@pytest.mark.ros
def test_a_killed_analysis_node_started_again_resumes_within_one_window(ros: RosRun, client: Node) -> None:
    spectra: list[float] = []
    ok: dict[str, bool] = {}

    def on_spectrum(msg: Spectrum) -> None:
        if msg.source == 'measured' and msg.channel == 33:
            spectra.append(time.monotonic())

    def on_diag(msg: DiagnosticArray) -> None:
        for s in msg.status:
            if s.name == 'analysis_node: stream /measured/floor/mid':
                ok['floor'] = s.level == DiagnosticStatus.OK

    client.create_subscription(Spectrum, '/analysis/spectrum', on_spectrum, 100)
    client.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
    analysis = ros.start('railtwin_analysis', 'analysis_node', use_sim_time=True, sources=['measured'])
    ros.start(
        'railtwin_ros',
        'replay',
        bag=str(BAG),
        rate=1.0,
        start_offset=20.0,
        delay=1.0,
        wait_for_subscribers=['/measured/odom'],
    )

    def spin(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(client, timeout_sec=0.05)

    end = time.monotonic() + 30.0
    while time.monotonic() < end and len(spectra) < 3:
        rclpy.spin_once(client, timeout_sec=0.05)
    assert spectra, 'no spectrum before the crash'
    analysis.send_signal(signal.SIGKILL)
    analysis.wait(timeout=10)
    spectra.clear()
    restarted_at = time.monotonic()
    ros.start('railtwin_analysis', 'analysis_node', use_sim_time=True, sources=['measured'])
    end = time.monotonic() + 20.0
    while time.monotonic() < end and not spectra:
        rclpy.spin_once(client, timeout_sec=0.05)
    assert spectra, 'no spectrum after the restart'
    # One low-band window is 4 s of data at 1x; allow the node's start-up (about 2 s) on top.
    assert spectra[0] - restarted_at <= 4.0 + 4.0
    spin(2.0)
    assert ok.get('floor') is True
