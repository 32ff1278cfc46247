"""Benchmark of ``railtwin analyze`` (not a test): real-time factor of a 13-location run, one core.

The run is a SYNTHETIC bag made here (``campaign.write_bag``): every location of the 13-location
layout at 2 kHz (39 channels) in 200-sample blocks, odometry at 50 Hz, a speed ramp 10 -> 30 km/h
with an order-1 wheel line on the vertical channels, in white noise. Every figure is process
CPU time with every OpenBLAS limited to one thread (the analysis is single-threaded otherwise),
the best and the median of ``REPEATS`` runs (the best is the least disturbed by other work on a
shared machine; the load average is recorded beside it):

- ``in_process``: ``railtwin analyze``'s own function (``analyze_cmd.analyze``) on the bag, the
  interpreter and its imports already loaded: recorded seconds / CPU seconds;
- the named baseline ``baseline_reference_path``, in the same run: the same function on the
  reference path kept beside the fast one, rosbags' deserializer for every message and every
  window analysed as soon as it is cut (``engine.MAX_QUEUED = 1``); it must give the same
  findings and numbers, which the section checks (``same_outcome``);
- ``command``: ``railtwin analyze BAG --json`` as a child process (start-up and imports
  included, ``OPENBLAS_NUM_THREADS=1``): recorded seconds / child CPU seconds; ``startup_cpu_s``
  is the CPU time of ``railtwin analyze --help`` (the interpreter and the analyze command's
  imports; no other subcommand's module is loaded), which a longer run spreads over more data;
- ``command_long_run``: the same command once on a SYNTHETIC run of ``LONG_SECONDS`` (the
  20-minute run of issue 18, 357 MB of MCAP): start-up weighs less there, the detectors more
  (their evidence ring is full), so it is the figure a day's recording gets.

Target (issue 18): 200x real time on one core, on both runs.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from campaign import write_bag
from dynamics import one_blas_thread
from railtwin.analysis import engine
from railtwin.campaign.task import analysis_options
from railtwin.cli import analyze_cmd

SECONDS = 120.0
#: The long run (s): the 20-minute recording of issue 18.
LONG_SECONDS = 1200.0
REPEATS = 3
OPTIONS = ['--rolling-radius', '0.263']
TARGET_X_REALTIME = 200.0


def _cpu(fn: Callable[[], Any]) -> tuple[float, Any]:
    started = time.process_time()
    out = fn()
    return time.process_time() - started, out


def _child_cpu(args: list[str]) -> float:
    """User + system CPU seconds of one child process (one BLAS thread)."""
    env = {**os.environ, 'OPENBLAS_NUM_THREADS': '1', 'OMP_NUM_THREADS': '1', 'MKL_NUM_THREADS': '1'}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _figures(cpus: list[float]) -> dict[str, Any]:
    best = min(cpus)
    return {
        'cpu_s': [round(c, 3) for c in cpus],
        'x_realtime_best': round(SECONDS / best, 1),
        'x_realtime_median': round(SECONDS / statistics.median(cpus), 1),
    }


def _reference(bag: Path) -> Any:
    """The analysis on the reference path: rosbags for every message, windows one at a time."""
    queued = engine.MAX_QUEUED
    engine.MAX_QUEUED = 1
    try:
        return analyze_cmd.analyze(analysis_options(str(bag), OPTIONS), reference=True)
    finally:
        engine.MAX_QUEUED = queued


def run_analyze_benchmark() -> dict[str, Any]:
    """The figures of the module docstring."""
    load = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix='railtwin-bench-analyze-') as tmp:
        bag = Path(tmp) / 'run'
        write_bag(bag, 0, SECONDS)
        fast_cpu: list[float] = []
        ref_cpu: list[float] = []
        with one_blas_thread() as limited:
            analyze_cmd.analyze(analysis_options(str(bag), OPTIONS))  # warm: caches, first imports
            for _ in range(REPEATS):
                cpu, fast = _cpu(lambda: analyze_cmd.analyze(analysis_options(str(bag), OPTIONS)))
                fast_cpu.append(cpu)
                cpu, ref = _cpu(lambda: _reference(bag))
                ref_cpu.append(cpu)
        same = json.dumps(fast.outcome.as_json(), sort_keys=True) == json.dumps(
            ref.outcome.as_json(), sort_keys=True
        )
        command = [sys.executable, '-m', 'railtwin.cli.main']
        startup = [_child_cpu([*command, 'analyze', '--help']) for _ in range(REPEATS)]
        whole = [_child_cpu([*command, 'analyze', str(bag), *OPTIONS, '--json']) for _ in range(REPEATS)]
        shutil.rmtree(bag)  # the disk holds one run at a time
        long_bag = Path(tmp) / 'long'
        write_bag(long_bag, 1, LONG_SECONDS)
        long_cpu = _child_cpu([*command, 'analyze', str(long_bag), *OPTIONS, '--json'])
    in_process = _figures(fast_cpu)
    cmd = _figures(whole)
    return {
        'inputs': f'SYNTHETIC bag of {SECONDS:g} s, 13 locations (39 channels) at 2 kHz, 200-sample blocks',
        'load_average_1_5_15_before': [round(x, 2) for x in load],
        'load_average_1_5_15_after': [round(x, 2) for x in os.getloadavg()],
        'blas_libraries_limited_to_one_thread': limited,
        'repeats': REPEATS,
        'in_process': in_process,
        'baseline_reference_path': _figures(ref_cpu),
        'speedup_over_baseline': round(min(ref_cpu) / min(fast_cpu), 2),
        'same_outcome': same,
        'command': {
            **cmd,
            'startup_cpu_s': round(min(startup), 3),
            'target_x_realtime': TARGET_X_REALTIME,
            'meets_target': cmd['x_realtime_best'] >= TARGET_X_REALTIME,
        },
        'command_long_run': {
            'seconds_of_data': LONG_SECONDS,
            'cpu_s': round(long_cpu, 3),
            'x_realtime': round(LONG_SECONDS / long_cpu, 1),
            'target_x_realtime': TARGET_X_REALTIME,
            'meets_target': LONG_SECONDS / long_cpu >= TARGET_X_REALTIME,
        },
    }


if __name__ == '__main__':
    print(json.dumps(run_analyze_benchmark(), indent=2))
