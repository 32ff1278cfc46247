"""sim_node as a real process: 13 streams, continuity, odometry, lock-step with a replay under
/clock, what-ifs at run time and refusals. The replayed bag is the bundled SYNTHETIC reference.
"""

from __future__ import annotations

import math
import re
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from railtwin.bag import BagReader
from railtwin.bag.codec import stamp_to_ns
from railtwin.blocks import NS_PER_S
from railtwin.layout import load_layout
from railtwin.units import kmh_to_mps
from railtwin_msgs.msg import AccelBlock
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from tests.conftest import ROOT, RosRun, last_json
from tests.railtwin.dynamics.hand import R_ROLL, two_dof_floor_rms
from tests.ros.conftest import call_service, spin_until, start_replay
from tests.ros.recording import wait_recorded

BAG = ROOT / 'bags' / 'suspended_monorail_reference'


def _record(ros: RosRun, out: Path, sources: list[str]) -> object:
    return ros.start('railtwin_ros', 'record', output=str(out), sources=sources)


def _profile_twin(ros: RosRun, **params: object) -> subprocess.Popen[bytes]:
    """sim_node on its own speed profile from the first block (no start delay)."""
    return ros.start('railtwin_sim', 'sim_node', speed_source='profile', start_delay=0.0, **params)


def _stop_recorder(ros: RosRun, proc: object, bag: Path, tmp_path: Path, expected: dict[str, int]) -> None:
    """Stop the recorder once its growing file holds the ``expected`` message counts (the last
    blocks may still be in flight when the twin ends; the recorder tells nothing until stopped)."""
    wait_recorded(bag, tmp_path / 'probes', lambda c: all(c.get(t, 0) >= n for t, n in expected.items()))
    proc.send_signal(signal.SIGINT)  # type: ignore[attr-defined]
    ros.finish(proc, timeout=30)  # type: ignore[arg-type]


@pytest.mark.ros
def test_profile_run_publishes_13_continuous_streams_and_odometry(ros: RosRun, tmp_path: Path) -> None:
    bag = tmp_path / 'sim'
    recorder = _record(ros, bag, ['sim'])
    monitor = ros.start('railtwin_ros', 'topic_monitor', source='sim', expect_samples=4000, quiet=True)
    # The stream starts once the recorder and the monitor are matched on every topic.
    sim = _profile_twin(ros, speed_kmh=20.0, duration=2.0, min_subscribers=2)
    ros.finish(sim, timeout=60)
    summary = last_json(ros.finish(monitor))
    _stop_recorder(ros, recorder, bag, tmp_path, {'/sim/floor/mid/accel': 20, '/sim/odom': 20})
    assert len(summary['topics']) == 13
    for counts in summary['topics'].values():
        assert counts['samples'] == 4000
        assert counts['lost_samples'] == 0
        assert counts['stamp_errors'] == 0
    with BagReader(bag) as reader:
        floor = [b for t, b in reader.blocks(['/sim/floor/mid/accel'])]
        odom = list(reader.odometry('/sim/odom'))
    assert {b.sample_rate for b in floor} == {2000.0}
    assert floor[0].channels == (32, 33)  # lateral and vertical
    assert floor[0].unavailable_channels == (31,)  # no longitudinal DOF: declared, not filled
    assert np.all(np.isfinite(np.concatenate([b.samples for b in floor])))
    assert len(odom) == 20  # one per block of 200 samples
    np.testing.assert_allclose([o.speed for o in odom], kmh_to_mps(20))
    # Distance is the integral of the speed: 20 km/h for 0.1 s per block.
    np.testing.assert_allclose(np.diff([o.distance for o in odom]), kmh_to_mps(20) * 0.1, rtol=1e-9)


@pytest.mark.ros
def test_the_straddle_preset_runs_the_coupled_train_through_sim_node(ros: RosRun, tmp_path: Path) -> None:
    from railtwin.dynamics import load_preset  # noqa: PLC0415
    from railtwin.dynamics.coupled import CoupledSimulator  # noqa: PLC0415

    bag = tmp_path / 'sim'
    recorder = _record(ros, bag, ['sim'])
    sim = _profile_twin(ros, preset='straddle_monorail', speed_kmh=43.0, duration=2.0, min_subscribers=1)
    ros.finish(sim, timeout=120)
    _stop_recorder(ros, recorder, bag, tmp_path, {'/sim/bogie1/frame/accel': 20})
    with BagReader(bag) as reader:
        frame = [b for t, b in reader.blocks(['/sim/bogie1/frame/accel'])]
    samples = np.concatenate([b.samples[:, b.axes.index('z')] for b in frame])
    assert samples.size == 4000
    assert all(b.axes == ('y', 'z') for b in frame)  # the lateral plane is modelled, x is not
    assert [b.first_sample_index for b in frame] == list(range(0, 4000, 200))
    # The node streams the core's coupled train-beam simulation of the preset.
    ref = CoupledSimulator.from_preset(load_preset('straddle_monorail'), seed=0).step(4000, kmh_to_mps(43))
    np.testing.assert_allclose(samples, ref.series('bogie1/frame'), rtol=1e-5, atol=1e-6)


@pytest.mark.ros
def test_twin_follows_a_replay_in_lock_step_on_the_recorded_timeline(ros: RosRun, tmp_path: Path) -> None:
    bag = tmp_path / 'twin'
    offset = 130.0
    with BagReader(BAG) as ref:
        t0 = ref.start_ns
        start = t0 + round(offset * NS_PER_S)
        measured = [b for _, b in ref.blocks(['/measured/floor/mid/accel']) if b.stamp_ns >= start]
        m_odom = [o for o in ref.odometry('/measured/odom') if o.stamp_ns >= start]
    m_end = measured[-1].stamp_ns + round(measured[-1].n_samples * NS_PER_S / 2000)
    recorder = _record(ros, bag, ['sim'])
    # The twin subscribes to the odometry (and so lets the replay start) once the recorder is
    # matched on its topics: the recording holds the twin from its first block.
    sim = ros.start('railtwin_sim', 'sim_node', use_sim_time=True, speed_source='odometry', min_subscribers=1)
    replay = start_replay(ros, rate=5.0, start_offset=offset, delay=2.0)
    ros.finish(replay, timeout=90)
    # Once the recording covers the replayed span to within two blocks of 0.1 s (the claim
    # below), nothing the test checks is still in flight.
    covering = (m_end - m_odom[0].stamp_ns) // 100_000_000 - 2
    _stop_recorder(ros, recorder, bag, tmp_path, {'/sim/floor/mid/accel': covering})
    with BagReader(bag) as reader:
        twin = [b for _, b in reader.blocks(['/sim/floor/mid/accel'])]
        s_odom = list(reader.odometry('/sim/odom'))
    assert twin, 'the twin published nothing'
    # Same timeline, sample-aligned: every twin stamp is a recorded sample time.
    assert all((b.stamp_ns - t0) % 500_000 == 0 for b in twin)
    assert twin[0].stamp_ns == m_odom[0].stamp_ns
    # Contiguous and covering the replayed span to within two blocks.
    assert [b.first_sample_index for b in twin] == list(range(0, 200 * len(twin), 200))
    t_end = twin[-1].stamp_ns + round(twin[-1].n_samples * NS_PER_S / 2000)
    # Two blocks on the twin's grid, which starts at the first odometry stamp: the recorded span's
    # end lies between two of its points (CI: 200.5 ms short, 0.5 ms of it the grids' offset).
    offgrid = (m_end - m_odom[0].stamp_ns) % 100_000_000
    assert -2 * 100_000_000 <= m_end - t_end <= 2 * 100_000_000 + offgrid  # two blocks either way
    # The twin runs the recorded speed history.
    m_t = np.array([o.stamp_ns for o in m_odom], dtype=np.float64)
    m_v = np.array([o.speed for o in m_odom])
    for o in s_odom[::10]:
        assert o.speed == pytest.approx(np.interp(o.stamp_ns, m_t, m_v), abs=1e-6)
    assert sim.poll() is None  # sim_node still running, waiting for the clock


@pytest.mark.ros
def test_the_twin_holds_its_stream_until_every_topic_has_a_subscriber(ros: RosRun) -> None:
    sim = _profile_twin(ros, duration=1.0, min_subscribers=1)
    ros.wait_for_line(sim, 'twin suspended_monorail')  # set up: without the gate it would publish now
    assert sim.poll() is None
    monitor = ros.start('railtwin_ros', 'topic_monitor', source='sim', expect_samples=2000, quiet=True)
    summary = last_json(ros.finish(monitor))
    ros.finish(sim)
    assert len(summary['topics']) == 13
    for counts in summary['topics'].values():
        assert counts['samples'] == 2000  # from index 0: nothing was published before the match
        assert counts['lost_samples'] == 0


@pytest.mark.ros
def test_the_twin_starts_anyway_when_its_subscribers_never_come(ros: RosRun) -> None:
    sim = _profile_twin(ros, duration=0.5, min_subscribers=3, wait_timeout=1.0)
    out = ros.finish(sim, timeout=30)
    assert 'too few subscribers on /sim/' in out
    assert '(0 of 3)' in out
    assert 'starting anyway' in out
    assert 'profile finished after 1000 samples' in out


def _set(node: Node, name: str, value: float) -> tuple[bool, str]:
    req = SetParameters.Request()
    req.parameters = [
        Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
    ]
    result = call_service(node, SetParameters, '/sim_node/set_parameters', req).results[0]
    return bool(result.successful), str(result.reason)


def _amplitude(blocks: dict[int, np.ndarray], start: int, stop: int, kmh: float) -> float:
    """Amplitude (m/s^2) of the order-1 line in samples [start, stop) of the stream (least squares)."""
    x = np.concatenate([blocks[i] for i in sorted(blocks) if start <= i < stop]).astype(np.float64)
    t = (start + np.arange(x.size)) / 2000.0
    w = 2 * np.pi * kmh / 3.6 / (2 * np.pi * R_ROLL)
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, x, rcond=None)
    return float(np.hypot(coef[0], coef[1]))


@pytest.mark.ros
def test_what_if_takes_effect_without_a_gap_and_bad_values_are_refused(ros: RosRun, client: Node) -> None:
    # The effect is read from the published stream: the floor line's amplitude at 20 km/h is the
    # hand-calculated 2-DOF response with 1.0 MN/m secondary springs before the change and with
    # 0.3 MN/m after it (tests/railtwin/dynamics/hand.py), each once the transient has decayed.
    blocks: dict[int, np.ndarray] = {}

    def on_block(m: AccelBlock) -> None:
        # Samples are row-major (sample, channel); the line is on the vertical channel.
        samples = np.asarray(m.samples, dtype=np.float32).reshape(-1, len(m.channels))
        blocks[int(m.first_sample_index)] = samples[:, list(m.axes).index('z')]

    client.create_subscription(AccelBlock, '/sim/floor/mid/accel', on_block, 50)
    diags: list[dict[str, str]] = []

    def on_diag(m: DiagnosticArray) -> None:
        diags.extend({kv.key: kv.value for kv in s.values} for s in m.status if s.name == 'sim_node: twin')

    client.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
    monitor = ros.start('railtwin_ros', 'topic_monitor', source='sim', timeout=2.0, quiet=True)
    sim = ros.start(
        'railtwin_sim',
        'sim_node',
        speed_source='profile',
        speed_kmh=20.0,
        duration=20.0,
        start_delay=0.0,
        min_subscribers=2,  # the monitor and this client
    )

    def newest() -> int:
        return max(blocks, default=-1)

    assert spin_until(client, lambda: newest() >= 3 * 2000)
    before = _amplitude(blocks, 1 * 2000, 3 * 2000, 20.0)
    ok, reason = _set(client, 'model.secondary.stiffness', 0.3e6)
    assert ok, reason
    changed = newest() + 200  # the change applies at a block after this one
    refused, reason = _set(client, 'model.secondary.stiffness', -5.0)
    assert not refused
    assert 'secondary.stiffness' in reason
    refused, reason = _set(client, 'model.carbody.mass', 0.0)
    assert not refused
    assert changed + 4 * 2000 <= 40000, 'the what-if came too late in the 20 s run'
    assert spin_until(client, lambda: newest() >= changed + 4 * 2000)
    after = _amplitude(blocks, changed + 2 * 2000, changed + 4 * 2000, 20.0)
    peak = math.sqrt(2)  # a sine's amplitude over its RMS
    assert before == pytest.approx(peak * two_dof_floor_rms(1.0e6, [20.0])[0], rel=0.02)
    assert after == pytest.approx(peak * two_dof_floor_rms(0.3e6, [20.0])[0], rel=0.02)
    applied = [d for d in diags if d.get('what_ifs_applied') == '1']
    assert applied, diags
    assert 'secondary.stiffness=300000' in applied[-1]['overrides']
    ros.finish(sim, timeout=60)
    summary = last_json(ros.finish(monitor))
    assert summary['lost_samples'] == 0  # no gap in the index across the change
    assert all(c['next_index'] == 40000 for c in summary['topics'].values())


@pytest.mark.ros
def test_run_time_values_are_validated_as_at_start_up(ros: RosRun, client: Node) -> None:
    """Issue 13, cases 10 and 14: NaN, inf and below-minimum values are refused with the reason,
    a model the solver cannot take too, and the node runs on (it ends by its own duration)."""
    sim = ros.start('railtwin_sim', 'sim_node', speed_source='profile', duration=3.0, start_delay=2.0)
    for value, reason in ((float('nan'), 'finite'), (float('inf'), 'finite'), (-1.0, 'below the minimum')):
        accepted, why = _set(client, 'duration', value)
        assert not accepted
        assert reason in why
    accepted, why = _set(client, 'model.secondary.stiffness', 1e30)
    assert not accepted
    assert 'diagonalised' in why
    text = ros.finish(sim, timeout=90)  # exit 0 after its 3 s: the refused values changed nothing
    assert 'profile finished after 6000 samples' in text
    assert 'Traceback' not in text


@pytest.mark.ros
def test_unknown_preset_is_one_line_and_exit_2(ros: RosRun) -> None:
    proc = ros.start('railtwin_sim', 'sim_node', preset='no_such_vehicle')
    text = ros.wait(proc, timeout=30)
    assert proc.returncode == 2
    assert 'Traceback' not in text
    assert 'no_such_vehicle' in text


@pytest.mark.ros
def test_replay_loop_restarts_the_twin_cleanly(ros: RosRun, client: Node) -> None:
    topic = '/sim/floor/mid/accel'
    # No silence timeout on the monitor: a twin that cannot keep up at 4x on a loaded machine
    # is silent for seconds at a time (each loop restarts it before it caught up), which is
    # not what this test is about. The monitor prints its block count once a second (stderr)
    # and is stopped by a signal once it has taken in every block the client saw.
    monitor = ros.start('railtwin_ros', 'topic_monitor', source='sim')
    # The twin starts once the monitor is matched on every stream: a monitor that matched late
    # missed a whole loop (CI of e0cf23e: 33 blocks and 1 restart against the client's 4).
    sim = ros.start('railtwin_sim', 'sim_node', use_sim_time=True, min_subscribers=1)
    replay = start_replay(ros, rate=4.0, start_offset=146.0, loop=True)
    firsts: list[int] = []

    def on_block(m: AccelBlock) -> None:
        firsts.append(int(m.first_sample_index))

    client.create_subscription(AccelBlock, topic, on_block, 50)
    # A restart is a block at index 0 after the first one (a twin starved of CPU may restart
    # again before its second block of a loop: 0, 0 is a restart too).
    assert spin_until(client, lambda: firsts[1:].count(0) >= 4)
    replay.send_signal(signal.SIGINT)
    ros.finish(replay)  # the clock stops, and with it the twin
    spin_until(client, lambda: False, 1.0)  # the blocks still in flight to the client
    # The monitor, matched before the first block on all 13 streams (published in step), must
    # get at least what the client got on one.
    wanted = len(load_layout().locations) * len(firsts)
    assert spin_until(client, lambda: _monitor_blocks(ros.output(monitor)) >= wanted, 60.0), (
        wanted,
        ros.output(monitor)[-500:],
    )
    monitor.send_signal(signal.SIGINT)
    counts = last_json(ros.finish(monitor))['topics'][topic]
    sim.send_signal(signal.SIGINT)
    ros.finish(sim)
    assert counts['restarts'] >= firsts[1:].count(0), (counts, firsts)
    assert counts['lost_samples'] == 0
    assert counts['repeated_blocks'] == 0


def _monitor_blocks(text: str) -> int:
    """The block count of the monitor's last status line (0 before its first)."""
    counts = re.findall(r'\[topic_monitor\] \d+ topics, (\d+) blocks', text)
    return int(counts[-1]) if counts else 0


@pytest.mark.ros
def test_a_paused_replay_pauses_the_twin(ros: RosRun, client: Node) -> None:
    # Counted in /clock ticks (100 per second of wall time, each carrying the bag time), not in
    # seconds: while the clock stands, the twin publishes nothing past it.
    received: list[tuple[int, int]] = []
    clocks: list[int] = []
    topic = '/sim/floor/mid/accel'

    def on_block(m: AccelBlock) -> None:
        received.append((int(m.first_sample_index), stamp_to_ns(m.header.stamp)))

    def on_clock(m: Clock) -> None:
        clocks.append(stamp_to_ns(m.clock))

    client.create_subscription(AccelBlock, topic, on_block, 50)
    client.create_subscription(Clock, '/clock', on_clock, 10)
    ros.start('railtwin_sim', 'sim_node', use_sim_time=True)
    ros.start('railtwin_ros', 'replay', bag=str(BAG), start_offset=10.0, start_paused=True, delay=1.0)

    def frozen_ticks(n: int) -> int:
        """Wait for n more clock ticks; they must all show one bag time, which is returned."""
        first = len(clocks)
        assert spin_until(client, lambda: len(clocks) >= first + n)
        assert len(set(clocks[first:])) == 1, 'the clock moved while paused'
        return clocks[-1]

    assert spin_until(
        client, lambda: client.count_publishers(topic) >= 1 and client.count_subscribers('/clock') >= 2
    )
    frozen_ticks(100)
    assert received == []  # paused from the start: the clock stands still, the twin waits
    call_service(client, Trigger, '/replay/resume', Trigger.Request())
    assert spin_until(client, lambda: len(received) >= 15)
    call_service(client, Trigger, '/replay/pause', Trigger.Request())
    # The pause has reached the clock (10 ticks alike).
    assert spin_until(client, lambda: len(set(clocks[-10:])) == 1)
    held = frozen_ticks(100)  # the twin's blocks up to the held time are in
    at_pause = len(received)
    assert frozen_ticks(100) == held
    assert len(received) == at_pause
    assert all(stamp < held for _, stamp in received)  # nothing beyond the held clock
    assert [i for i, _ in received] == list(range(0, 200 * len(received), 200))


@pytest.mark.ros
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_sim_node_stops_cleanly_on_a_signal(ros: RosRun, sig: signal.Signals) -> None:
    sim = ros.start('railtwin_sim', 'sim_node', speed_source='profile', start_delay=0.0)
    # Running: past start-up and publishing (a monitor has its first 0.1 s of signal).
    ros.finish(
        ros.start('railtwin_ros', 'topic_monitor', topics=['/sim/floor/mid/accel'], expect_samples=200)
    )
    sim.send_signal(sig)
    text = ros.wait(sim, timeout=20)
    assert sim.returncode == 0, text
    assert 'Traceback' not in text


@pytest.mark.ros
def test_nonlinear_preset_publishes_its_lateral_channels(ros: RosRun, tmp_path: Path) -> None:
    """The micro-suspended monorail (seed 003) in the nonlinear engine: y and z channels arrive
    in another process (the recorder), x stays declared unavailable; the curve entry is in them."""
    bag = tmp_path / 'sim'
    recorder = _record(ros, bag, ['sim'])
    monitor = ros.start('railtwin_ros', 'topic_monitor', source='sim', expect_samples=3000, quiet=True)
    sim = _profile_twin(
        ros,
        preset='micro_suspended_monorail',
        set=['route.start=0.5'],
        speed_kmh=15.0,
        duration=1.5,
        min_subscribers=2,
    )
    # Generous bounds that only catch hangs: a fresh install tree compiles the engine's kernel
    # (numba) in sim_node's first block, tens of seconds on a loaded machine.
    ros.finish(sim, timeout=300)
    summary = last_json(ros.finish(monitor, timeout=300))
    _stop_recorder(ros, recorder, bag, tmp_path, {'/sim/floor/mid/accel': 15, '/sim/bogie1/frame/accel': 15})
    for counts in summary['topics'].values():
        assert counts['samples'] == 3000
        assert counts['lost_samples'] == 0
    with BagReader(bag) as reader:
        floor = [b for t, b in reader.blocks(['/sim/floor/mid/accel'])]
        frame = [b for t, b in reader.blocks(['/sim/bogie1/frame/accel'])]
    assert floor[0].channels == (32, 33)  # lateral and vertical
    assert floor[0].unavailable_channels == (31,)  # no longitudinal DOF: declared, not filled
    lateral = np.concatenate([b.samples[:, 0] for b in frame])
    assert np.all(np.isfinite(lateral))
    assert np.max(np.abs(lateral)) > 0.01  # the bogie enters the curve 0.5 m after the start
