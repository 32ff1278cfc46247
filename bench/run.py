"""``make bench``: every performance figure of railtwin as one JSON document on stdout.

Each section measures a target and, in the same run, the named baseline it is compared with.
``make bench SECTIONS=dynamics`` (or ``--sections dynamics,bags``) runs only the named sections.

A section that raises, or whose module is missing, is reported with its traceback and makes the
run exit with status 1 after the other sections have run (one failure must not hide the other
figures). A target that is missed is not a failure of the benchmark: it is a figure, listed under
``targets_missed`` of the document, since a loaded machine misses targets that an idle one meets.
The document also records the machine, its 1-minute load average before and after each section
and the wall time of every section.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import platform
import sys
import time
import traceback
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

#: Section name -> (module in bench/, function returning a JSON-able dict).
SECTIONS: dict[str, tuple[str, str]] = {
    'transport': ('transport', 'run_transport_benchmark'),
    'dynamics': ('dynamics', 'run_dynamics_benchmark'),
    'straddle': ('straddle', 'run_straddle_benchmark'),
    'nonlinear': ('nonlinear', 'run_nonlinear_benchmark'),
    'bags': ('bags', 'run_bag_benchmark'),
    'import_formats': ('import_formats', 'run_import_formats_benchmark'),
    'analysis': ('analysis', 'run_analysis_benchmark'),
    'analyze': ('analyze', 'run_analyze_benchmark'),
    'nodes': ('ros_nodes', 'run_node_benchmark'),
    'calibration': ('calibration', 'run_calibration_benchmark'),
    'campaign': ('campaign', 'run_campaign_benchmark'),
    'live_view': ('live_view', 'run_live_view_benchmark'),
}


def _load() -> float:
    return round(os.getloadavg()[0], 2)


def _section(module: str, function: str) -> tuple[bool, dict[str, Any]]:
    """(ok, figures) of one section."""
    before = _load()
    started = time.perf_counter()
    try:
        fn: Callable[[], dict[str, Any]] = getattr(importlib.import_module(module), function)
        result = fn()
    except Exception as err:  # noqa: BLE001  # reported, and the run fails after the others
        return False, {
            'status': 'error',
            'reason': f'{type(err).__name__}: {err}',
            'traceback': traceback.format_exc(),
            'load_average_1min': {'before': before, 'after': _load()},
        }
    return True, {
        'status': 'ok',
        'seconds': round(time.perf_counter() - started, 1),
        'load_average_1min': {'before': before, 'after': _load()},
        **result,
    }


def _missed(tree: object, path: str = '') -> Iterator[str]:
    """Paths of every ``meets_target: false`` in a section's figures."""
    if isinstance(tree, dict):
        if tree.get('meets_target') is False:
            yield path or '.'
        for key, value in tree.items():
            yield from _missed(value, f'{path}.{key}' if path else str(key))
    elif isinstance(tree, list):
        for i, value in enumerate(tree):
            yield from _missed(value, f'{path}[{i}]')


def _names(text: str | None) -> list[str]:
    names = [n.strip() for n in (text or '').replace(' ', ',').split(',') if n.strip()]
    unknown = [n for n in names if n not in SECTIONS]
    if unknown:
        msg = f'unknown section(s) {", ".join(unknown)} (known: {", ".join(SECTIONS)})'
        raise SystemExit(f'bench: error: {msg}')
    return names or list(SECTIONS)


def main() -> int:
    """Run the sections and print the JSON document; 1 when a section failed."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        '--sections', help=f'comma-separated sections to run (default: all of {", ".join(SECTIONS)})'
    )
    parser.add_argument('--only', action='append', default=[], help='one section (repeatable; as --sections)')
    args = parser.parse_args()
    names = _names(','.join([args.sections or '', *args.only]))
    report: dict[str, Any] = {
        'machine': {
            'python': platform.python_version(),
            'processor': platform.processor() or platform.machine(),
            'cpus': os.cpu_count() or 0,
            'node': platform.node(),
            # The benchmark's scheduling priority: a load average counts niced background work
            # that took little CPU from a benchmark run at a higher priority.
            'nice': os.nice(0),
        },
        'started': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
        'load_average_1min_at_start': _load(),
    }
    started = time.perf_counter()
    failed = []
    for name in names:
        print(f'bench: {name} ...', file=sys.stderr, flush=True)
        ok, report[name] = _section(*SECTIONS[name])
        if not ok:
            failed.append(name)
            print(f'bench: {name} failed: {report[name]["reason"]}', file=sys.stderr, flush=True)
    report['load_average_1min_at_end'] = _load()
    report['total_seconds'] = round(time.perf_counter() - started, 1)
    report['failed_sections'] = failed
    report['targets_missed'] = [n if p == '.' else f'{n}.{p}' for n in names for p in _missed(report[n])]
    json.dump(report, sys.stdout, indent=2)
    sys.stdout.write('\n')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
