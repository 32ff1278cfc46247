"""The soak (``make soak``): replay, sim_node, analysis_node and the recorder for an hour.

The bundled SYNTHETIC reference run is replayed at 10x in a loop through the twin and the
analysis while the recorder writes the twin's streams and a topic monitor accounts for every
measured sample. Every 10 s the resident memory (RSS) and CPU time of every node are sampled.
At the end every node is stopped with SIGINT (the graceful shutdown under load) and the soak
passes only when:

- every node ran to the end and exited 0 with no traceback in its output;
- nothing was lost: the recorder and the topic monitor count 0 lost blocks (a loop of the
  replay is a restart at sample 0, not a loss);
- memory is flat: the largest RSS after the warm-up is within ``--max-growth`` (10 %) of the
  RSS at the end of the warm-up, for every node.

Figures go to ``<out>/summary.json`` (and stdout), samples to ``<out>/samples.jsonl``, node
output to ``<out>/<node>.log``. The recorded bag is deleted at the end (about 3 MB/s at 10x)
unless ``--keep-bag``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import psutil
from railtwin.bag import BagReader
from railtwin.domains import lease_domain
from railtwin.processes import NodeSpec, ros_env, start

ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / 'bags' / 'suspended_monorail_reference'


@dataclass
class Node:
    """One soaked node: its process, its log and its samples."""

    name: str
    proc: subprocess.Popen[bytes]
    log: Path
    samples: list[tuple[float, int, float]] = field(default_factory=list)  # (t, rss, cpu s)

    def sample(self, t: float) -> None:
        """Record RSS and CPU time now (nothing once the process is gone)."""
        try:
            p = psutil.Process(self.proc.pid)
            times = p.cpu_times()
            self.samples.append((t, p.memory_info().rss, times.user + times.system))
        except psutil.NoSuchProcess:
            pass


def _specs(out: Path, rate: float) -> dict[str, NodeSpec]:
    return {
        'analysis_node': NodeSpec('railtwin_analysis', 'analysis_node', params={'use_sim_time': True}),
        'sim_node': NodeSpec('railtwin_sim', 'sim_node', params={'use_sim_time': True}),
        'record': NodeSpec('railtwin_ros', 'record', params={'output': str(out / 'bag'), 'sources': ['sim']}),
        'monitor': NodeSpec(
            'railtwin_ros',
            'topic_monitor',
            params={'source': 'measured', 'quiet': True, 'summary_path': str(out / 'monitor.json')},
        ),
        'replay': NodeSpec(
            'railtwin_ros',
            'replay',
            params={
                'bag': str(BAG),
                'rate': rate,
                'loop': True,
                'delay': 1.0,
                'wait_for_subscribers': ['/measured/odom:2', '/measured/floor/mid/accel:2'],
            },
        ),
    }


def _stop(node: Node, timeout: float) -> int | None:
    if node.proc.poll() is None:
        node.proc.send_signal(signal.SIGINT)
    try:
        return node.proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(node.proc.pid, signal.SIGKILL)
        node.proc.wait()
        return None


#: The replay's log line at each return to the start of the bag, with its ROS log stamp (s).
_LOOP = re.compile(r'\[INFO\] \[(\d+\.\d+)\] \[replay\]: loop (\d+):')


def _replay_rate(text: str, rate: float) -> dict[str, object]:
    """Loops of the replay and the rate they achieved against the one asked for.

    The streams are reliable with back-pressure: a consumer that falls behind holds the replay,
    so the achieved rate (bag span per wall second between the first and the last loop) is the
    chain's rate, which can be lower than ``rate``.
    """
    stamps = [float(m.group(1)) for m in _LOOP.finditer(text)]
    with BagReader(BAG) as bag:
        span_s = (bag.end_ns - bag.start_ns) / 1e9
    out: dict[str, object] = {'loops': len(stamps), 'bag_span_s': round(span_s, 2), 'asked_rate': rate}
    if len(stamps) >= 2:  # noqa: PLR2004  # one interval at least
        walls = [b - a for a, b in itertools.pairwise(stamps)]
        out['loop_wall_s'] = {
            'min': round(min(walls), 2),
            'mean': round(sum(walls) / len(walls), 2),
            'max': round(max(walls), 2),
            'nominal': round(span_s / rate, 2),
        }
        out['achieved_rate'] = round(span_s * len(walls) / (stamps[-1] - stamps[0]), 2)
    return out


def _last_json(text: str) -> dict[str, object]:
    for line in reversed(text.splitlines()):
        if line.startswith('{'):
            try:
                return dict(json.loads(line))
            except json.JSONDecodeError:
                continue
    return {}


def _figures(node: Node, warm_up_s: float) -> dict[str, object]:
    after = [s for s in node.samples if s[0] >= warm_up_s]
    if len(after) < 2:  # noqa: PLR2004
        return {'samples': len(after)}
    rss0, rss_max, rss_end = after[0][1], max(s[1] for s in after), after[-1][1]
    cpu = (after[-1][2] - after[0][2]) / (after[-1][0] - after[0][0])
    return {
        'samples': len(after),
        'rss_after_warm_up_mb': round(rss0 / 2**20, 1),
        'rss_max_mb': round(rss_max / 2**20, 1),
        'rss_end_mb': round(rss_end / 2**20, 1),
        'rss_growth': round(rss_max / rss0 - 1, 4),
        'cpu_share_of_one_core': round(cpu, 3),
    }


def run(args: argparse.Namespace) -> int:  # noqa: C901, PLR0912, PLR0915  # one linear procedure
    """Run the soak; returns the exit code (0: passed)."""
    out = Path(args.out) / time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())
    out.mkdir(parents=True)
    lease = lease_domain(start_at=os.getpid() % 97)
    env = ros_env(lease.domain_id)
    nodes: dict[str, Node] = {}
    samples = (out / 'samples.jsonl').open('w', encoding='utf-8')
    t0 = time.monotonic()
    died: list[str] = []
    try:
        for name, spec in _specs(out, args.rate).items():
            log = out / f'{name}.log'
            with log.open('wb') as f:
                nodes[name] = Node(name, start(spec, env, stdout=f.fileno(), stderr=subprocess.STDOUT), log)
        next_report = 60.0
        while (t := time.monotonic() - t0) < args.duration:
            time.sleep(args.period)
            t = time.monotonic() - t0
            for node in nodes.values():
                if node.proc.poll() is not None:
                    died.append(f'{node.name} exited {node.proc.returncode} at {t:.0f} s')
                node.sample(t)
                if node.samples and node.samples[-1][0] == t:
                    _, rss, cpu = node.samples[-1]
                    samples.write(json.dumps({'t': round(t, 1), 'node': node.name, 'rss': rss, 'cpu_s': cpu}))
                    samples.write('\n')
            samples.flush()
            if died:
                break
            if t >= next_report:
                rss_text = ', '.join(
                    f'{n.name} {n.samples[-1][1] / 2**20:.0f}' for n in nodes.values() if n.samples
                )
                print(f'soak: {t / 60:.0f} of {args.duration / 60:.0f} min; RSS MB: {rss_text}', flush=True)
                next_report += 60.0
    finally:
        codes: dict[str, int | None] = {}
        # The replay first, so that the streams stop; then the consumers.
        for name in ('replay', 'sim_node', 'analysis_node', 'monitor', 'record'):
            if name in nodes:
                codes[name] = _stop(nodes[name], timeout=60.0)
        samples.close()
        lease.release()
    elapsed = time.monotonic() - t0
    texts = {name: n.log.read_text(encoding='utf-8', errors='replace') for name, n in nodes.items()}
    recorder = _last_json(texts.get('record', ''))
    monitor = (
        json.loads((out / 'monitor.json').read_text(encoding='utf-8'))
        if (out / 'monitor.json').exists()
        else {}
    )
    figures = {name: _figures(n, args.warm_up) for name, n in nodes.items()}
    problems = list(died)
    for name, code in codes.items():
        if code != 0:
            problems.append(f'{name} exit code {code} after SIGINT')
        if 'Traceback' in texts[name]:
            problems.append(f'{name} printed a traceback')
    for name, fig in figures.items():
        growth = fig.get('rss_growth')
        if not isinstance(growth, float) or growth > args.max_growth:
            problems.append(f'{name} RSS growth {growth} (limit {args.max_growth})')
    lost_recorded = recorder.get('lost_blocks')
    lost_measured = sum(int(t.get('lost_samples', 0)) for t in dict(monitor.get('topics', {})).values())
    if lost_recorded != 0:
        problems.append(f'recorder lost blocks: {lost_recorded}')
    if lost_measured != 0 or not monitor:
        problems.append(
            f'measured samples lost (topic monitor): {lost_measured if monitor else "no summary"}'
        )
    summary = {
        'duration_s': round(elapsed, 1),
        'rate': args.rate,
        'warm_up_s': args.warm_up,
        'load_average_at_end': os.getloadavg(),
        'cpu_count': os.cpu_count(),
        'nodes': figures,
        'replay': _replay_rate(texts.get('replay', ''), args.rate),
        'exit_codes': codes,
        'recorder': {
            k: recorder.get(k) for k in ('messages', 'bytes', 'duration_s', 'lost_blocks', 'flushes')
        },
        'measured_monitor': {
            'topics': len(dict(monitor.get('topics', {}))),
            'lost_samples': lost_measured,
        },
        'problems': problems,
        'passed': not problems,
    }
    (out / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n', encoding='utf-8')
    print(json.dumps(summary, indent=2))
    if not args.keep_bag:
        shutil.rmtree(out / 'bag', ignore_errors=True)
    return 0 if not problems else 1


def main() -> None:
    """Command line of the soak."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=3600.0, help='soak length (s of wall time)')
    parser.add_argument('--rate', type=float, default=10.0, help='replay rate (multiple of real time)')
    parser.add_argument('--warm-up', type=float, default=120.0, help='time before the memory baseline (s)')
    parser.add_argument('--period', type=float, default=10.0, help='sampling period of RSS and CPU (s)')
    parser.add_argument('--max-growth', type=float, default=0.10, help='largest RSS growth after warm-up')
    parser.add_argument('--out', default=str(ROOT / 'out' / 'soak'), help='folder for the run folders')
    parser.add_argument('--keep-bag', action='store_true', help='keep the recorded bag')
    sys.exit(run(parser.parse_args()))


if __name__ == '__main__':
    main()
