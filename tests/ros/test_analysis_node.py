"""analysis_node as a real process: the bundled (SYNTHETIC) reference run replayed into it
yields the wheel-eccentricity finding and the car-body resonance; a stream that stops shows
STALE on /diagnostics; with ``split_spectra`` each channel and band also has its own topic; the
twin's run through a tight curve gives blows on /analysis/impulses, placed on the run.
"""

from __future__ import annotations

import math
import signal
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from railtwin.analysis.curving import STEADY_LIMIT
from railtwin.bag.codec import stamp_to_ns
from railtwin.cli.main import main as railtwin_cli
from railtwin.topics import IMPULSE_TOPIC, SPECTRUM_TOPIC, spectrum_topic
from railtwin.units import mps_to_kmh
from railtwin_msgs.msg import AccelBlock, Detection, Impulse, Spectrum
from railtwin_ros.qos import EVENTS_QOS, stream_qos
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from tests.conftest import RosRun
from tests.ros.conftest import spin_for, spin_until, start_replay

LATCHED = QoSProfile(
    depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


@pytest.mark.ros
def test_replayed_reference_run_yields_the_eccentricity_finding(ros: RosRun, client: Node) -> None:
    detections: list[Detection] = []
    causes: list[dict[str, str]] = []
    client.create_subscription(Detection, '/analysis/detections', detections.append, LATCHED)

    def on_diag(msg: DiagnosticArray) -> None:
        causes.extend(
            {kv.key: kv.value for kv in s.values}
            for s in msg.status
            if s.name == 'analysis_node: root cause measured'
        )

    client.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
    ros.start('railtwin_analysis', 'analysis_node', use_sim_time=True, sources=['measured'])
    replay = start_replay(ros, rate=8.0)
    spin_until(client, lambda: replay.poll() is not None, 60.0)
    spin_for(client, 1.0)
    assert replay.returncode == 0
    ecc = [d for d in detections if d.kind == Detection.KIND_WHEEL_ECCENTRICITY and d.source == 'measured']
    assert ecc, [d.summary for d in detections]
    best = max(ecc, key=lambda d: (d.header.stamp.sec, d.header.stamp.nanosec))
    # The generator's line is v / (2 pi 0.263 m): order 1, wavelength about 1.65 m.
    assert best.order == pytest.approx(1.0, abs=0.05)
    assert best.wavelength == pytest.approx(1.652, rel=0.02)
    # The finding is republished as its evidence reaches new speeds: the last message spans the
    # run's plateaus (10 to 30 km/h), not only the speeds where it was first seen.
    assert mps_to_kmh(best.speed_min) < 11.0
    assert mps_to_kmh(best.speed_max) > 29.5
    resonance = [d for d in detections if d.kind == Detection.KIND_RESONANCE and d.source == 'measured']
    assert any(d.mode_kind == 'carbody_bounce' for d in resonance), [d.summary for d in resonance]
    assert causes
    assert causes[-1]['verdict'] == 'wheel_eccentricity'


@pytest.mark.ros
def test_a_stream_that_stops_turns_stale(ros: RosRun, client: Node) -> None:
    # STALE exactly when the node's clock is more than stale_timeout (1.5 s) past the newest
    # block of the stream: checked on every status after the twin is killed, in the node's own
    # (sim) time, from the stamps of the status and of the last block; no wall-clock bound.
    name = 'analysis_node: stream /sim/floor/mid'
    measured = 'analysis_node: stream /measured/floor/mid'
    levels: dict[str, bytes] = {}
    after_kill: list[tuple[int, bytes]] = []
    last_block = [0]
    killed = [False]

    def on_diag(msg: DiagnosticArray) -> None:
        for s in msg.status:
            levels[s.name] = s.level
            if s.name == name and killed[0]:
                after_kill.append((stamp_to_ns(msg.header.stamp), s.level))

    def on_block(msg: AccelBlock) -> None:
        last_block[0] = max(last_block[0], stamp_to_ns(msg.header.stamp))

    client.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
    client.create_subscription(AccelBlock, '/sim/floor/mid/accel', on_block, stream_qos('reliable'))
    ros.start('railtwin_analysis', 'analysis_node', use_sim_time=True)
    sim = ros.start('railtwin_sim', 'sim_node', use_sim_time=True)
    start_replay(ros, rate=1.0, start_offset=40.0)
    # The test needs the twin's stamps too: under load its match with this client has come
    # seconds after the analysis's (a client with no block yet failed the check below).
    spin_until(
        client,
        lambda: levels.get(name) == levels.get(measured) == DiagnosticStatus.OK and last_block[0] > 0,
        60.0,
    )
    assert levels.get(name) == DiagnosticStatus.OK, levels
    assert levels.get(measured) == DiagnosticStatus.OK, levels
    assert last_block[0] > 0, 'no twin block reached the test client'
    sim.send_signal(signal.SIGKILL)
    sim.wait(timeout=30)
    killed[0] = True  # blocks still in flight count: last_block is read at the end
    spin_until(client, lambda: any(level == DiagnosticStatus.STALE for _, level in after_kill), 30.0)
    assert any(level == DiagnosticStatus.STALE for _, level in after_kill), after_kill
    for stamp, level in after_kill:
        assert (level == DiagnosticStatus.STALE) == (stamp - last_block[0] > 1.5e9), (stamp, last_block)
    assert levels.get(measured) == DiagnosticStatus.OK  # the recording's stream is still fine


@pytest.mark.ros
def test_split_spectra_put_each_channel_and_band_on_its_own_topic(ros: RosRun, client: Node) -> None:
    floor = spectrum_topic('measured', 'floor/mid', 'z', 'low')
    axle = spectrum_topic('measured', 'bogie1/axle1', 'z', 'high')
    got: dict[str, list[Spectrum]] = {SPECTRUM_TOPIC: [], floor: [], axle: []}
    for topic, seen in got.items():
        client.create_subscription(Spectrum, topic, seen.append, 100)
    ros.start(
        'railtwin_analysis', 'analysis_node', use_sim_time=True, sources=['measured'], split_spectra=True
    )
    start_replay(ros, rate=1.0, start_offset=20.0)
    assert spin_until(client, lambda: len(got[floor]) >= 2 and len(got[axle]) >= 2, 120.0), {
        t: len(m) for t, m in got.items()
    }
    assert {(m.channel, m.band, m.header.frame_id, m.axis) for m in got[floor]} == {
        (33, 'low', 'floor/mid', 'z')
    }
    assert {(m.band, m.header.frame_id, m.axis) for m in got[axle]} == {('high', 'bogie1/axle1', 'z')}
    # The aggregated topic still carries every channel and both bands, each message naming its band.
    assert {m.band for m in got[SPECTRUM_TOPIC]} == {'low', 'high'}
    assert len({m.channel for m in got[SPECTRUM_TOPIC]}) > 2
    # Advertised for every channel the band covers (viewers list them), not where it does not.
    names = {name for name, _ in client.get_topic_names_and_types()}
    assert spectrum_topic('measured', 'floor/front', 'x', 'low') in names
    assert spectrum_topic('measured', 'floor/mid', 'z', 'high') not in names
    assert spectrum_topic('sim', 'floor/mid', 'z', 'low') not in names  # a source not analysed


#: The curve of the test run: it starts 0.5 m in, then 3 m of transition, 12 m of arc and 3 m
#: of transition (the preset's R 12 m curve); the car reaches 1.8 m either side of its centre.
CURVE_M = (0.5, 0.5 + 3.0 + 12.0 + 3.0)


@pytest.mark.ros
def test_the_blows_of_a_tight_curve_are_published_where_they_happened(
    ros: RosRun, client: Node, tmp_path: Path
) -> None:
    """The micro-suspended twin (SYNTHETIC, nonlinear: guide and stable wheels across their
    clearance) at 15 km/h through R 12 m, replayed into analysis_node as the twin's streams."""
    bag = tmp_path / 'curve'
    argv = ['simulate', 'micro_suspended_monorail', '--set', 'route.start=0.5', '--speed-kmh', '15']
    assert railtwin_cli([*argv, '--duration', '10', '--out', str(bag)]) == 0
    blows: list[Impulse] = []
    client.create_subscription(Impulse, IMPULSE_TOPIC, blows.append, EVENTS_QOS)
    statuses: list[DiagnosticStatus] = []

    def on_diag(msg: DiagnosticArray) -> None:
        statuses.extend(s for s in msg.status if s.name == 'analysis_node: impulses sim')

    client.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
    ros.start('railtwin_analysis', 'analysis_node', use_sim_time=True, sources=['sim'])
    replay = start_replay(ros, bag, rate=4.0, wait_for_subscribers=['/sim/odom'])
    spin_until(client, lambda: replay.poll() is not None, 60.0)

    def counted() -> int:
        last = {kv.key: kv.value for kv in statuses[-1].values} if statuses else {}
        return int(last.get('count', -1))

    # The last blows and the status that counts them arrive after the replay ends: wait for both.
    spin_until(client, lambda: bool(blows) and counted() == len(blows), 20.0)
    assert replay.returncode == 0
    assert blows, 'no blow published'
    for b in blows:
        assert b.header.frame_id.startswith(('bogie1/', 'bogie2/')), b.summary
        assert b.seen_at[0] == b.header.frame_id
        assert b.crest > 6.0
        assert math.isfinite(b.distance), b.summary
        # Where a wheel of the car is in the curve, or just after it while the bogies settle.
        assert CURVE_M[0] - 1.8 <= b.distance <= CURVE_M[1] + 5.0, b.summary
        assert b.speed == pytest.approx(15 / 3.6, rel=0.01)
    assert any(b.axis == 'y' for b in blows)  # guide and stable wheels strike sideways
    warned = [s for s in statuses if s.level == DiagnosticStatus.WARN]
    assert warned, 'the impulse status never warned'
    assert counted() == len(blows)


@pytest.mark.ros
def test_a_crosswind_on_straight_track_warns_with_its_place_on_the_route(
    ros: RosRun, client: Node, tmp_path: Path
) -> None:
    """The micro-suspended twin (SYNTHETIC) on straight track in seed 003's strongest crosswind
    (15 m/s), replayed into analysis_node: the steady lateral load is a WARN status on
    /diagnostics, placed from the start of the run."""
    sets = ['route.radius=0', 'wind.speed=15']
    bag = tmp_path / 'wind'
    argv = ['simulate', 'micro_suspended_monorail', *(a for s in sets for a in ('--set', s))]
    assert railtwin_cli([*argv, '--speed-kmh', '15', '--duration', '8', '--out', str(bag)]) == 0
    statuses: list[DiagnosticStatus] = []

    def on_diag(msg: DiagnosticArray) -> None:
        statuses.extend(s for s in msg.status if s.name == 'analysis_node: straight track sim')

    client.create_subscription(DiagnosticArray, '/diagnostics', on_diag, 10)
    ros.start(
        'railtwin_analysis',
        'analysis_node',
        use_sim_time=True,
        sources=['sim'],
        preset='micro_suspended_monorail',
        set=sets,
    )
    replay = start_replay(ros, bag, rate=2.0, wait_for_subscribers=['/sim/odom'])
    spin_until(client, lambda: replay.poll() is not None, 60.0)
    assert replay.returncode == 0
    assert spin_until(client, lambda: any(s.level == DiagnosticStatus.WARN for s in statuses), 20.0), [
        s.message for s in statuses[-3:]
    ]
    warned = next(s for s in statuses if s.level == DiagnosticStatus.WARN)
    values = {kv.key: float(kv.value) for kv in warned.values}
    assert abs(values['mean_mps2']) > STEADY_LIMIT
    assert values['start_m'] == pytest.approx(0.2, abs=0.1)  # from the run's start, on the route
    assert values['end_m'] > values['start_m'] + 5.0 * 15 / 3.6 * 0.9  # a 5 s window at 15 km/h
    # Before the first 5 s window the status said there was none.
    assert statuses[0].level == DiagnosticStatus.OK
