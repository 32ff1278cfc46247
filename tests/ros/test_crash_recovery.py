"""Crashes: a recorder killed with kill -9 leaves a bag that ``railtwin bag recover`` repairs;
analysis_node killed with kill -9 and started again resumes within one window.

Real processes; the streams are the SYNTHETIC test source and the bundled SYNTHETIC reference.
"""

from __future__ import annotations

import json
import signal
import subprocess
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from railtwin.bag import BagReader
from railtwin.bag.codec import stamp_to_ns
from railtwin.layout import load_layout
from railtwin_msgs.msg import Spectrum
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from tests.conftest import RosRun
from tests.ros.conftest import spin_until, start_replay
from tests.ros.recording import wait_recorded


@pytest.mark.ros
def test_a_bag_of_a_killed_recorder_is_recovered(ros: RosRun, tmp_path: Path) -> None:
    broken = tmp_path / 'broken'
    recorder = ros.start('railtwin_ros', 'record', output=str(broken))
    # Runs until stopped; starts once the recorder is matched on every topic, so that each
    # stream in the bag begins at index 0.
    ros.start('railtwin_ros', 'synthetic_source', rate=2.0, start_delay=0.0, min_subscribers=1)
    # Kill once 2 s of signal of every location are durable (flushed chunks, read by recovering
    # the file as it grows), not after a fixed wait.
    topics = [f'/sim/{loc}/accel' for loc in load_layout().locations]
    durable = wait_recorded(broken, tmp_path / 'probes', lambda c: min(c.get(t, 0) for t in topics) >= 40)
    durable = {t: durable[t] for t in topics}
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
    assert len(per_topic) == 13
    for topic, n in durable.items():  # nothing that was flushed before the kill is lost
        assert len(per_topic[topic]) >= n
    with BagReader(fixed) as bag:
        odom = sum(1 for _ in bag.odometry('/sim/odom'))
    assert report['saved_messages'] == saved + odom  # the report says what it saved
    assert report['truncated'] is True
    for indices in per_topic.values():
        # What survives is a contiguous prefix of each stream: every complete record, in order.
        assert indices == list(range(0, 100 * len(indices), 100))


@pytest.mark.ros
def test_a_killed_analysis_node_started_again_resumes_within_one_window(ros: RosRun, client: Node) -> None:
    # In data (sim) time, not wall time: the restarted node's first floor spectrum is made of
    # data after the crash only, and ends within one low-band window (4 s) plus one update
    # (1 s) and one block of the first data it took. That first stamp comes from the node's
    # /diagnostics (first_sample_stamp_ns of the stream), not from the moment this client saw
    # the new subscription: the replay's writer matches it up to 0.6 s of data later
    # (measured 2026-12-15: 0.0-0.6 s), which once made this bound fail 1-2 runs in 3.
    spectra: list[int] = []
    first: dict[str, int] = {}
    ok: dict[str, bool] = {}
    clock = [0]

    def on_spectrum(msg: Spectrum) -> None:
        if msg.source == 'measured' and msg.channel == 33:  # floor: the 4 s low band only
            spectra.append(stamp_to_ns(msg.header.stamp))

    def on_diag(msg: DiagnosticArray) -> None:
        for s in msg.status:
            if s.name == 'analysis_node: stream /measured/floor/mid':
                ok['floor'] = s.level == DiagnosticStatus.OK
                values = {kv.key: kv.value for kv in s.values}
                if 'first_sample_stamp_ns' in values:
                    first['floor'] = int(values['first_sample_stamp_ns'])

    client.create_subscription(Spectrum, '/analysis/spectrum', on_spectrum, 100)
    client.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)

    def on_clock(m: Clock) -> None:
        clock[0] = stamp_to_ns(m.clock)

    client.create_subscription(Clock, '/clock', on_clock, 10)
    analysis = ros.start('railtwin_analysis', 'analysis_node', use_sim_time=True, sources=['measured'])
    start_replay(ros, rate=1.0, start_offset=20.0)
    topic = '/measured/floor/mid/accel'

    spin_until(client, lambda: len(spectra) >= 3, 60.0)
    assert spectra, 'no spectrum before the crash'
    analysis.send_signal(signal.SIGKILL)
    analysis.wait(timeout=10)
    spin_until(client, lambda: client.count_subscribers(topic) == 0, 30.0)
    crashed_at = clock[0]
    spectra.clear()
    first.clear()
    ros.start('railtwin_analysis', 'analysis_node', use_sim_time=True, sources=['measured'])
    spin_until(client, lambda: client.count_subscribers(topic) == 1, 60.0)
    subscribed_at = clock[0]
    assert subscribed_at > crashed_at
    spin_until(client, lambda: bool(spectra) and 'floor' in first, 60.0)
    assert spectra, 'no spectrum after the restart'
    assert 'floor' in first, 'the restarted node reports no first sample stamp'
    took = first['floor']
    assert took > crashed_at
    assert took - subscribed_at <= 5 * 10**9  # only catches a node that lets its first data go
    # a window of what the restarted node took only (its first sample is 4 s less one sample
    # period, 0.5 ms at 2 kHz, before its stamp)
    assert spectra[0] - 4 * 10**9 + 500_000 >= took
    assert spectra[0] - took <= (4.0 + 1.0 + 0.1) * 10**9
    spin_until(client, lambda: ok.get('floor') is True, 30.0)
    assert ok.get('floor') is True
