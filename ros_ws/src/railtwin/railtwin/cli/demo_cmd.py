"""``railtwin demo``: the main job of the README, on the bundled recording.

The bundled (SYNTHETIC) suspended-monorail run is replayed with ``/clock``; ``sim_node`` follows
its odometry under sim time; ``analysis_node`` analyses both streams; ``record`` writes the twin's
output to a bag; ``run_status`` prints one status line per second. All are real ROS 2 processes
under the supervisor, in their own domain with loopback-only discovery. When the replay ends the
others are stopped, the findings active at the end are printed, and the offline analysis of the
recording against the twin's bag writes the report (plots and index.html) and the comparison.
While the run plays, analysis_node calibrates the twin from the measured stream (``calibrate``:
its fits run in a worker process beside the node) and sim_node adopts the settled values at its
next block (``adopt_calibration``), so the status line's twin/measured amplitude moves as the twin
converges and the findings at the end are the calibrated twin's (``--no-live-calibration``: the
preset as it is). At the end ``railtwin calibrate`` fits the twin to the whole recording and
``railtwin mitigate`` ranks the fixes on that calibrated twin along the recorded speeds.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

from railtwin.cli.main import main as railtwin_main
from railtwin.errors import RailtwinError
from railtwin.layout import load_layout
from railtwin.processes import NodeSpec, find_share
from railtwin.supervisor import RunConfig, SupervisedNode, Supervisor
from railtwin.topics import COMPARISON_TOPIC, DETECTION_TOPIC, DIAGNOSTICS_TOPIC, accel_topic, odom_topic

ORDER = 1

#: The project environment script, relative to the repository root.
ENV_SCRIPT = Path('scripts') / 'env.sh'
#: The bundled recording, relative to the repository root.
BUNDLED_BAG = Path('bags') / 'suspended_monorail_reference'


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser(
        'demo',
        help='replay the bundled run against the twin over ROS 2, then report (needs make setup)',
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument('--bag', type=Path, default=None, help='recording to replay (default: the bundled run)')
    p.add_argument('--preset', default='suspended_monorail', help='twin preset (default suspended_monorail)')
    p.add_argument('--rate', type=float, default=5.0, help='replay rate, a multiple of real time (default 5)')
    p.add_argument('--out', type=Path, default=Path('out') / 'demo', help='output folder (default out/demo)')
    p.add_argument('--domain-id', type=int, default=42, help='ROS_DOMAIN_ID of the demo (default 42)')
    p.add_argument('--verbose', action='store_true', help='show every node log line, not only the status')
    p.add_argument(
        '--no-live-calibration',
        dest='live_calibration',
        action='store_false',
        help='run the twin with the preset as it is (default: calibrate it while the run plays)',
    )
    p.add_argument(
        '--view',
        action='store_true',
        help='also run live_view: the page on http://127.0.0.1:8642/ and Foxglove on ws://127.0.0.1:8765',
    )
    p.set_defaults(func=run)


def _bundled_bag() -> Path:
    root = Path(os.environ.get('RAILTWIN_ROOT', '.'))
    return root / BUNDLED_BAG


def _repository_root() -> Path | None:
    """The checkout this core runs from (the folder with ``scripts/env.sh``), or None."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / ENV_SCRIPT).is_file():
            return parent
    return None


def ensure_ros_environment() -> None:
    """Take the project environment from ``scripts/env.sh`` when the shell did not source it.

    ``railtwin demo`` run straight from ``.venv/bin`` has no ament prefix of the colcon install
    tree: the nodes and their parameter files would not be found. The environment that
    ``. scripts/env.sh`` gives is read once (``env -0``) and applied to this process, whose
    children inherit it.
    """
    if os.environ.get('RAILTWIN_ROOT') and 'install' in os.environ.get('AMENT_PREFIX_PATH', ''):
        return
    root = _repository_root()
    if root is None or not (root / 'ros_ws' / 'install' / 'setup.bash').is_file():
        msg = 'the colcon install tree is missing: run make setup (or source scripts/env.sh)'
        raise RailtwinError(msg)
    done = subprocess.run(
        ['bash', '-c', f'. "{root / ENV_SCRIPT}" >/dev/null && env -0'],
        capture_output=True,
        check=False,
        cwd=root,
    )
    if done.returncode != 0:
        msg = f'{root / ENV_SCRIPT}: cannot source it: {done.stderr.decode(errors="replace").strip()}'
        raise RailtwinError(msg)
    for item in done.stdout.split(b'\0'):
        key, sep, value = item.decode(errors='replace').partition('=')
        if sep and key:
            os.environ[key] = value


#: Recorded with the twin's streams: the online findings, comparison and diagnostics.
RECORDED_ANALYSIS = (DETECTION_TOPIC, COMPARISON_TOPIC, DIAGNOSTICS_TOPIC)


def run_config(
    bag: Path,
    twin_bag: Path,
    preset: str,
    rate: float,
    domain_id: int,
    *,
    view: bool = False,
    live_calibration: bool = True,
) -> RunConfig:
    """The nodes of the demo, with the packages' own parameter files."""
    sim_params = find_share('railtwin_sim', 'config/sim_node.yaml')
    analysis_params = find_share('railtwin_analysis', 'config/analysis_node.yaml')
    nodes: tuple[SupervisedNode, ...] = (
        SupervisedNode(
            'analysis_node',
            NodeSpec(
                'railtwin_analysis',
                'analysis_node',
                params={'preset': preset, 'calibrate': live_calibration},
                param_files=(analysis_params,),
            ),
        ),
        SupervisedNode(
            'sim_node',
            NodeSpec(
                'railtwin_sim',
                'sim_node',
                # The twin waits for analysis_node and the recorder on every stream before it
                # follows the odometry, so the twin's bag and analysis hold its first block.
                params={'preset': preset, 'min_subscribers': 2, 'adopt_calibration': live_calibration},
                param_files=(sim_params,),
            ),
        ),
        SupervisedNode(
            'record',
            NodeSpec(
                'railtwin_ros',
                'record',
                # On the recording's clock (/clock from the replay), so that the twin's bag and
                # the recording line up when opened together.
                params={'output': str(twin_bag), 'topics': _recorded_topics(), 'use_sim_time': True},
            ),
        ),
        SupervisedNode('run_status', NodeSpec('railtwin_ros', 'run_status', params={'use_sim_time': True})),
        SupervisedNode(
            'replay',
            NodeSpec(
                'railtwin_ros',
                'replay',
                params={
                    'bag': str(bag),
                    'rate': rate,
                    'delay': 1.0,
                    # sim_node, analysis_node and run_status all follow the odometry: start
                    # when the three are up, so that the twin runs the whole recording.
                    'wait_for_subscribers': ['/measured/odom:3', '/measured/floor/mid/accel'],
                },
            ),
            ends_run=True,
        ),
    )
    if view:
        nodes = (*nodes[:-1], SupervisedNode('live_view', NodeSpec('railtwin_ros', 'live_view')), nodes[-1])
    return RunConfig(domain_id=domain_id, nodes=nodes)


def _recorded_topics() -> list[str]:
    topics = [accel_topic('sim', loc) for loc in load_layout().locations]
    return [*topics, odom_topic('sim'), *RECORDED_ANALYSIS]


class _Sink:
    """Shows the status lines (and warnings); keeps every line for the log file."""

    def __init__(self, *, verbose: bool) -> None:
        self.verbose = verbose
        self.lines: list[str] = []

    def __call__(self, line: str) -> None:
        self.lines.append(line)
        status = line.startswith('[run_status] v=')
        loud = any(w in line for w in ('[WARN]', '[ERROR]', 'Traceback', '[supervisor]'))
        if self.verbose or status or loud:
            print(line.removeprefix('[run_status] '), flush=True)

    def final_findings(self) -> list[dict[str, Any]]:
        for line in reversed(self.lines):
            text = line.removeprefix('[run_status] ')
            if text.startswith('{"findings"'):
                return list(json.loads(text)['findings'])
        return []


def run(args: argparse.Namespace) -> int:
    """Replay against the twin, print the findings, write the report."""
    if not args.rate > 0:
        msg = f'--rate {args.rate} must be > 0'
        raise RailtwinError(msg)
    ensure_ros_environment()
    bag = args.bag or _bundled_bag()
    if not (bag / 'metadata.yaml').is_file():
        msg = f'{bag}: no bag here (expected a rosbag2 folder with metadata.yaml)'
        raise RailtwinError(msg)
    out: Path = args.out
    if out.exists():
        shutil.rmtree(out)  # the demo owns its output folder: every run starts clean
    out.mkdir(parents=True)
    twin_bag = out / 'twin'
    sink = _Sink(verbose=args.verbose)
    print(
        f'railtwin demo: replaying {bag} at {args.rate:g}x against the {args.preset} twin '
        f'(domain {args.domain_id})'
    )
    if args.view:
        print('live view: http://127.0.0.1:8642/ (Foxglove: ws://127.0.0.1:8765)', flush=True)
    config = run_config(
        bag,
        twin_bag,
        args.preset,
        args.rate,
        args.domain_id,
        view=args.view,
        live_calibration=args.live_calibration,
    )
    reason = Supervisor(config, sink=sink).run()
    (out / 'nodes.log').write_text('\n'.join(sink.lines) + '\n', encoding='utf-8')
    if reason != 'finished':
        print(f'railtwin demo: {reason}', file=sys.stderr)
        return 1
    _print_findings(sink.final_findings())
    print(f'\noffline analysis of the recording against the twin ({twin_bag}):', flush=True)
    code = railtwin_main(
        [
            'analyze',
            str(bag),
            '--twin',
            args.preset,
            '--against',
            str(twin_bag),
            '--report',
            str(out / 'report'),
        ]
    )
    calibrated = out / 'calibrated.toml'
    print(f'\ncalibration of the {args.preset} twin from the recording ({calibrated}):', flush=True)
    code = code or railtwin_main(
        [
            'calibrate',
            str(bag),
            '--preset',
            args.preset,
            '--out',
            str(calibrated),
            '--report',
            str(out / 'calibration'),
        ]
    )
    if code == 0:
        print('\nwhat would fix it, on the calibrated twin along the recorded speeds:', flush=True)
        code = railtwin_main(
            ['mitigate', str(bag), '--preset', str(calibrated), '--report', str(out / 'calibration')]
        )
    print(
        f'\nwritten: {twin_bag} (twin output), {out / "report" / "index.html"}, {calibrated} '
        f'(calibrated preset), {out / "calibration"} (plots, calibration.json, mitigation.json), '
        f'{out / "nodes.log"}'
    )
    return code


def _print_findings(findings: list[dict[str, Any]]) -> None:
    print('\nfindings active at the end of the run (online, analysis_node):')
    if not findings:
        print('  none')
    for f in findings:
        print(f'  [{f["source"]}] {f["kind"]} ({f["confidence"]:.2f}): {f["summary"]}')
