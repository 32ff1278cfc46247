"""Benchmark of ``railtwin campaign`` (not a test): throughput on 1 and 2 local workers.

The runs are SYNTHETIC bags made here: ``RUNS`` bags of ``SECONDS`` s, every location of the
13-location layout at 2 kHz (39 channels), a speed ramp 10 -> 30 km/h with an order-1 wheel
line on the vertical channels, in white noise. Figures:

- the named baseline: the same bags analysed one after the other in this process by
  ``railtwin analyze``'s own function (``analyze_cmd.analyze``);
- the campaign on a LocalCluster of 1 and of 2 single-threaded worker processes: runs per
  minute, real-time factor (recorded seconds / wall seconds), the scaling efficiency
  (rate on 2 workers / (2 x rate on 1)), and the peak resident memory of each worker.

Each campaign starts on an empty results folder (nothing resumed); the cluster start-up is not
timed. On a machine shared with other work the scaling efficiency says more about the load
than about the engine: the load average is recorded beside it.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from railtwin.bag import BagWriter
from railtwin.blocks import AccelBlock, columns_of, sample_stamp_ns
from railtwin.campaign.cluster import connect
from railtwin.campaign.engine import run_campaign
from railtwin.campaign.manifest import Run
from railtwin.campaign.task import analysis_options
from railtwin.cli import analyze_cmd
from railtwin.layout import load_layout
from railtwin.odometry import OdomSample
from railtwin.topics import accel_topic, odom_topic
from railtwin.units import kmh_to_mps

RUNS = 6
SECONDS = 40.0
FS = 2000.0
BLOCK = 200
T0 = 1_767_225_600_000_000_000
R = 0.263
OPTIONS = ['--rolling-radius', str(R)]
#: Target: two workers on two cores at least 80 % as efficient as one.
TARGET_EFFICIENCY = 0.8


def write_bag(path: Path, seed: int, seconds: float = SECONDS) -> None:
    """One SYNTHETIC run of every location."""
    layout = load_layout()
    rng = np.random.default_rng(seed)
    cols = {loc: columns_of(layout, loc) for loc in layout.locations}
    n = round(seconds * FS)
    t = np.arange(n) / FS
    v = kmh_to_mps(10.0 + 20.0 * t / seconds)
    x = np.concatenate([[0.0], np.cumsum(v[:-1]) / FS])
    wheel = (0.2 + 0.01 * seed) * np.sin(x / R)
    with BagWriter(path) as w:
        w.custom_data['synthetic'] = 'true'
        for first in range(0, n - BLOCK + 1, BLOCK):
            for i in range(first, first + BLOCK, round(FS / 50)):
                w.write_odom(
                    odom_topic('measured'), OdomSample(sample_stamp_ns(T0, i, FS), float(x[i]), float(v[i]))
                )
            for loc, (chans, axes) in cols.items():
                samples = 0.05 * rng.standard_normal((BLOCK, len(chans)))
                z = [j for j, a in enumerate(axes) if a == 'z']
                samples[:, z] += wheel[first : first + BLOCK, None]
                block = AccelBlock.in_stream(T0, FS, first, loc, (chans, axes), samples=samples)
                w.write_block(accel_topic('measured', loc), block)


def _serial(runs: list[Run]) -> dict[str, Any]:
    started = time.perf_counter()
    for r in runs:
        analyze_cmd.analyze(analysis_options(str(r.bag), OPTIONS))
    wall = time.perf_counter() - started
    return _rates(len(runs), wall)


def _rates(n: int, wall: float) -> dict[str, Any]:
    return {
        'runs': n,
        'wall_s': round(wall, 2),
        'runs_per_minute': round(n / wall * 60, 2),
        'real_time_factor': round(n * SECONDS / wall, 1),
    }


def _campaign(runs: list[Run], workers: int, root: Path) -> dict[str, Any]:
    out = root / f'results-{workers}'
    shutil.rmtree(out, ignore_errors=True)
    with connect(None, workers=workers, memory_limit='4GiB') as client:
        client.wait_for_workers(workers, timeout=300)
        summary = run_campaign(client, runs, OPTIONS, out)
    if summary.analysed != len(runs) or summary.errors:
        msg = f'campaign benchmark: {summary.analysed} of {len(runs)} runs analysed, errors {summary.errors}'
        raise RuntimeError(msg)
    return {
        **_rates(len(runs), summary.wall_s),
        'workers': workers,
        'peak_rss_mb_per_worker': sorted(round(v / 2**20, 1) for v in summary.peak_rss_bytes.values()),
        'load_average_1min_after': round(os.getloadavg()[0], 2),
    }


def run_campaign_benchmark() -> dict[str, Any]:
    """The figures of the module docstring."""
    root = Path(tempfile.mkdtemp(prefix='railtwin-bench-campaign-'))
    try:
        runs = []
        for i in range(RUNS):
            write_bag(root / f'run{i}', i)
            runs.append(Run(f'run{i}', root / f'run{i}'))
        baseline = _serial(runs)
        one = _campaign(runs, 1, root)
        two = _campaign(runs, 2, root)
        efficiency = two['runs_per_minute'] / (2 * one['runs_per_minute'])
        return {
            'inputs': f'{RUNS} SYNTHETIC bags of {SECONDS:g} s, 13 locations (39 channels) at 2 kHz',
            'baseline_serial_in_process': baseline,
            'workers_1': one,
            'workers_2': two,
            'scaling_efficiency': {
                'value': round(efficiency, 3),
                'target': TARGET_EFFICIENCY,
                'meets_target': bool(math.isfinite(efficiency) and efficiency >= TARGET_EFFICIENCY),
            },
        }
    finally:
        shutil.rmtree(root, ignore_errors=True)
