"""Node benchmarks over DDS, in the demo's configuration (``railtwin demo``'s own node list).

Every trial starts the demo's nodes from ``railtwin.cli.demo_cmd.run_config`` (analysis_node,
sim_node following the replay's odometry under ``/clock``, the recorder of the twin, run_status
and the replay of every topic of the recording with ``/clock``), plus two monitors in their own
processes: one on the replayed ``/measured`` topics and one on the twin's 13 ``/sim`` topics.
The recording is a SYNTHETIC bag made by ``railtwin simulate`` (the twin's model output at
20 km/h, 13 locations, blocks of 0.1 s) played as the measured stream (remapped ``/sim`` ->
``/measured``): longer than the bundled 149 s run, so that fast rungs last 10 s of wall time,
and with 13 locations instead of the bundled run's 9, a heavier load than the demo's.

- ``demo_ladder``: the fastest rate (bench/ladder.py: doublings, then finer rungs, each rung 10 s
  of wall time) at which both the replay and the twin deliver every block to their monitors and
  the replay keeps its rate; target >= 20x. The twin stops where the replay's last ``/clock`` tick
  left it: those samples at the end (``_tail``) are not a loss, nothing else may be missing.
- ``at_1x``: one trial at 1x in the same configuration, with the CPU of sim_node and of
  analysis_node sampled when the recording's clock passes ``WARM_S`` (after the first analysis
  windows exist: 4 s of data) and again near the end: sim_node's share of one core (target
  <= 10 %) and analysis_node's CPU seconds per second of data over DDS (deserialisation,
  analysis and publishing of everything the demo's analysis does; compare the in-process
  figure of the analysis section, which has no DDS).

The baseline named in the same run is the transport limit of bench/transport.py. Each trial
leases its own ROS domain from railtwin.domains. Not a test.
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import psutil
from ladder import SUSTAIN_S, climb
from railtwin.bag import BagReader
from railtwin.bag.peek import peek_block
from railtwin.bag.player import DEFAULT_CLOCK_HZ
from railtwin.cli.demo_cmd import run_config
from railtwin.domains import leased_domain
from railtwin.layout import load_layout
from railtwin.processes import ISOLATION_ENV, NodeSpec, ros_env, start, stop
from railtwin.topics import ACCEL_BLOCK_TYPE, accel_topic

#: Shortest recording made (s); longer ones are made when a rung needs more data.
BAG_SECONDS = 200.0
#: Highest rung tried (x real time): 10 s at 160x is 1600 s of recording.
CEILING = 160.0
START_NS = 1_767_225_600_000_000_000
RATE = 2000.0
#: Data time (s) from which the CPU is counted: the first 4 s windows exist, plus a margin.
WARM_S = 6.0
AT_1X_DATA_S = 40.0
RATE_SHARE = 0.95


def _monitor(env: dict[str, str], source: str) -> subprocess.Popen[bytes]:
    return start(
        NodeSpec('railtwin_ros', 'topic_monitor', params={'source': source, 'quiet': True, 'timeout': 5.0}),
        env,
        stderr=subprocess.DEVNULL,
    )


def _summary(monitor: subprocess.Popen[bytes]) -> dict[str, Any]:
    out, _ = monitor.communicate(timeout=120)
    stop(monitor)
    return dict(json.loads(out.decode()))


def _demo_nodes(bag: Path, twin_bag: Path, rate: float, offset: float) -> dict[str, NodeSpec]:
    """The demo's nodes, with the replay remapped and the gates counting the two monitors."""
    config = run_config(bag, twin_bag, 'suspended_monorail', rate, 0)
    specs = {n.label: n.spec for n in config.nodes}
    remap = [f'{accel_topic("sim", loc)}:={accel_topic("measured", loc)}' for loc in load_layout().locations]
    replay = specs['replay']
    specs['replay'] = replace(
        replay,
        params={
            **replay.params,
            'start_offset': offset,
            'remap': [*remap, '/sim/odom:=/measured/odom'],
            # analysis_node and the measured monitor on every accel topic (the demo gates one:
            # a rung must not fail on discovery), sim_node, analysis_node, run_status on odometry.
            'wait_for_subscribers': [
                '/measured/odom:3',
                *(f'{accel_topic("measured", loc)}:2' for loc in load_layout().locations),
            ],
        },
    )
    sim = specs['sim_node']
    specs['sim_node'] = replace(sim, params={**sim.params, 'min_subscribers': 3})  # + the monitor
    return specs


def _replayed_samples(bag: Path, offset: float) -> int:
    """Samples per accel topic that a replay from ``offset`` plays (the fewest over topics)."""
    counts: dict[str, int] = {}
    with BagReader(bag) as reader:
        first = reader.start_ns + round(offset * 1e9)
        for topic, msgtype, log_ns, data in reader.raw_messages():
            if msgtype == ACCEL_BLOCK_TYPE and log_ns >= first:
                counts[topic] = counts.get(topic, 0) + peek_block(data).n_samples
    return min(counts.values())


def _tail(rate: float) -> int:
    # The twin stops where the replay's last /clock tick (DEFAULT_CLOCK_HZ of wall time) left it,
    # plus the block in progress: that many samples at the end are not a loss.
    return round(rate / DEFAULT_CLOCK_HZ * RATE) + 200


def _run(bag: Path, bag_s: float, rate: float, data_s: float, *, sample_cpu: bool = False) -> dict[str, Any]:
    """One trial of the demo configuration over the last ``data_s`` seconds of the bag."""
    offset = max(0.0, bag_s - data_s)
    expected = _replayed_samples(bag, offset)
    with leased_domain() as domain, tempfile.TemporaryDirectory() as tmp:
        env = ros_env(domain)
        specs = _demo_nodes(bag, Path(tmp) / 'twin', rate, offset)
        monitors = {'measured': _monitor(env, 'measured'), 'sim': _monitor(env, 'sim')}
        procs = {
            label: start(spec, env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for label, spec in specs.items()
            if label != 'replay'
        }
        replay = start(specs['replay'], env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        cpu = _sample_cpu(domain, procs, offset, data_s) if sample_cpu else {}
        replay.wait(timeout=data_s / rate + 180)
        summaries = {k: _summary(m) for k, m in monitors.items()}
        for proc in procs.values():
            stop(proc)
    out: dict[str, Any] = {'rate': rate, 'data_s': data_s, 'expected_samples_per_topic': expected}
    passed = True
    for source, s in summaries.items():
        topics = s['topics']
        least = min((t['samples'] for t in topics.values()), default=0)
        slack = _tail(rate) if source == 'sim' else 0
        receive = float(s['receive_wall_s'])
        achieved = data_s / receive if receive > 0 else 0.0
        complete = len(topics) == len(load_layout().locations) and least >= expected - slack
        ok = complete and s['lost_samples'] == 0 and achieved >= RATE_SHARE * rate
        out[source] = {
            'topics': len(topics),
            'min_received_per_topic': least,
            'lost_samples': s['lost_samples'],
            'receive_wall_s': round(receive, 2),
            'achieved_rate': round(achieved, 3),
            'passed': bool(ok),
        }
        passed = passed and ok
    out['passed'] = passed
    out.update(cpu)
    return out


def _sample_cpu(
    domain: int, procs: dict[str, subprocess.Popen[bytes]], offset: float, data_s: float
) -> dict[str, Any]:
    """CPU of sim_node and analysis_node between two points of the replayed clock."""
    import rclpy  # noqa: PLC0415  # only this trial needs a ROS client in the bench process
    from rclpy.context import Context  # noqa: PLC0415
    from rclpy.executors import SingleThreadedExecutor  # noqa: PLC0415
    from rclpy.utilities import try_shutdown  # noqa: PLC0415
    from rosgraph_msgs.msg import Clock  # noqa: PLC0415

    os.environ.update(ISOLATION_ENV)
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('bench_clock', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    now = [0.0]
    t0 = START_NS / 1e9 + offset

    def on_clock(m: Any) -> None:
        now[0] = m.clock.sec + m.clock.nanosec * 1e-9 - t0

    node.create_subscription(Clock, '/clock', on_clock, 10)
    watched = {k: psutil.Process(procs[k].pid) for k in ('sim_node', 'analysis_node')}
    marks: list[tuple[float, float, dict[str, float]]] = []
    deadline = time.monotonic() + data_s * 3 + 180  # only catches a hang
    try:
        for at in (WARM_S, data_s - 2.0):
            while now[0] < at and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.05)
            marks.append((now[0], time.monotonic(), {k: sum(p.cpu_times()[:2]) for k, p in watched.items()}))
    finally:
        executor.shutdown()
        node.destroy_node()  # type: ignore[no-untyped-call]  # rclpy's annotations are partial
        try_shutdown(context=context)
    (d0, w0, c0), (d1, w1, c1) = marks
    data, wall = d1 - d0, w1 - w0
    sim_share = (c1['sim_node'] - c0['sim_node']) / wall
    analysis = (c1['analysis_node'] - c0['analysis_node']) / data
    return {
        'cpu_window': {'data_s': round(data, 2), 'wall_s': round(wall, 2), 'from_data_s': WARM_S},
        'sim_node_cpu_share_of_one_core': round(sim_share, 4),
        'sim_node_target': 0.10,
        'sim_node_meets_target': sim_share <= 0.10,  # noqa: PLR2004
        'analysis_node_cpu_s_per_data_s': round(analysis, 4),
    }


class _Recording:
    """The SYNTHETIC recording, made by ``railtwin simulate`` and lengthened when a rung needs it."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.seconds = 0.0
        self.path = folder / 'none'

    def at_least(self, seconds: float) -> Path:
        if seconds > self.seconds:
            self.seconds = max(seconds, BAG_SECONDS)
            self.path = self.folder / f'sim13_{self.seconds:g}s'
            subprocess.run(
                [
                    'railtwin', 'simulate', 'suspended_monorail', '--speed-kmh', '20',
                    '--duration', f'{self.seconds:g}', '--out', str(self.path), '--start-ns', str(START_NS),
                ],
                check=True,
                capture_output=True,
            )  # fmt: skip
        return self.path


def run_node_benchmark() -> dict[str, Any]:
    """The demo configuration's ladder, and its CPU figures at 1x."""
    with tempfile.TemporaryDirectory() as tmp:
        recording = _Recording(Path(tmp))

        def rung(rate: float) -> dict[str, Any]:
            data_s = SUSTAIN_S * rate
            return _run(recording.at_least(data_s), recording.seconds, rate, data_s)

        ladder = climb(rung, 5.0, CEILING, target=20.0)
        at_1x = _run(recording.at_least(AT_1X_DATA_S), recording.seconds, 1.0, AT_1X_DATA_S, sample_cpu=True)
    return {
        'what': "railtwin demo's nodes (run_config) + a monitor per stream, 13 locations x 2 kHz "
        'replayed (SYNTHETIC model output as the recording) with /clock, blocks of 0.1 s',
        'baseline': 'transport section (SYNTHETIC source -> monitor, same machine, same run of make bench)',
        'demo_ladder': ladder,
        'at_1x': at_1x,
        'meets_target': bool(ladder['meets_target'] and at_1x.get('sim_node_meets_target')),
    }
