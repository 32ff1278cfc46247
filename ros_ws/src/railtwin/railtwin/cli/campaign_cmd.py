"""``railtwin campaign INPUT... --out DIR``: the analysis of many runs on a Dask cluster.

INPUT is a bag, a glob of bags (quoted) or a manifest CSV with per-run metadata (date, vehicle,
direction, load, notes; railtwin.campaign.manifest). Every run gets the analysis of
``railtwin analyze`` (its options through ``--twin``, ``--rolling-radius`` and ``--analyze``),
one task per bag; the results go into a Parquet dataset (railtwin.campaign.store). A run whose
bag and settings are unchanged since it was analysed into the same folder is not recomputed.
Exit 0 when every run was analysed, 1 when some runs are in error (each has its row and one
line), 2 on bad input.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from railtwin.campaign.manifest import Run, read_runs
from railtwin.cli.common import add_command, add_json_flag, print_json
from railtwin.cli.progress import progress
from railtwin.errors import RailtwinError
from railtwin.text import printable

ORDER = 62
#: The line of the command in ``railtwin --help``.
SUMMARY = 'analyse many runs (bags, globs, a manifest CSV) on a Dask cluster into a Parquet dataset'
EXIT_RUN_ERRORS = 1


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = add_command(sub, 'campaign', __doc__, SUMMARY)
    p.add_argument('inputs', nargs='+', metavar='INPUT', help='bag, quoted glob of bags, or manifest .csv')
    p.add_argument(
        '--out', required=True, metavar='DIR', help='Parquet dataset folder (resumed when it exists)'
    )
    p.add_argument(
        '--scheduler',
        metavar='tcp://HOST:PORT',
        help='run on this existing Dask scheduler (default: a local cluster, one worker process per core)',
    )
    p.add_argument(
        '--workers', type=int, metavar='N', help='workers of the local cluster (default: one per core)'
    )
    p.add_argument(
        '--memory-limit',
        metavar='SIZE',
        help="memory limit per local worker, e.g. 2GiB (default: the machine's memory shared out)",
    )
    p.add_argument(
        '--twin', metavar='PRESET', help='as railtwin analyze --twin (modes, rolling radius, spacings)'
    )
    p.add_argument('--rolling-radius', type=float, metavar='M', help='as railtwin analyze --rolling-radius')
    p.add_argument(
        '--analyze',
        default='',
        metavar='OPTIONS',
        help="further railtwin analyze options for every run, quoted, e.g. '--no-high-band --location L'",
    )
    p.add_argument('--report', metavar='DIR', help='write the campaign report (index.html) into DIR')
    p.add_argument(
        '--before',
        metavar='CONDITION',
        help="the 'before' group of the report's comparison, e.g. 'date<2026-06-01' or 'notes=old wheels' "
        '(the other runs are after)',
    )
    add_json_flag(p)
    p.set_defaults(func=run)


def analysis_argv(args: argparse.Namespace) -> list[str]:
    """The ``railtwin analyze`` options of every run."""
    try:
        extra = shlex.split(args.analyze)
    except ValueError as err:
        msg = f'--analyze {args.analyze!r}: {err}'
        raise RailtwinError(msg) from err
    out = []
    if args.twin:
        out += ['--twin', args.twin]
    if args.rolling_radius is not None:
        out += ['--rolling-radius', repr(args.rolling_radius)]
    return out + extra


def run(args: argparse.Namespace) -> int:
    """Run the campaign, print the summary, write the report."""
    from railtwin.campaign.cluster import connect, quiet  # noqa: PLC0415  # dask only here
    from railtwin.campaign.engine import run_campaign  # noqa: PLC0415
    from railtwin.campaign.groups import parse_condition  # noqa: PLC0415
    from railtwin.campaign.task import settings  # noqa: PLC0415

    runs = read_runs(args.inputs)
    options = analysis_argv(args)
    settings(options)  # options railtwin analyze rejects: one line before a cluster starts
    before = parse_condition(args.before) if args.before else None
    out = Path(args.out)
    with (
        connect(args.scheduler, workers=args.workers, memory_limit=args.memory_limit) as client,
        progress(len(runs), desc='campaign', unit='run', enabled=None if not args.json else False) as bar,
    ):

        def done(_run: Run, _result: dict[str, Any] | None) -> None:
            bar.update(1)

        try:
            summary = run_campaign(client, runs, options, out, on_done=done)
        except KeyboardInterrupt:
            quiet()  # the client's shutdown on Ctrl-C logs the cancelled tasks' tracebacks
            raise
    report = None
    if args.report:
        from railtwin.report.campaign import write_campaign_report  # noqa: PLC0415  # plotly only here

        report = write_campaign_report(Path(args.report), out, [r.run_id for r in runs], before=before)
    if args.json:
        print_json({**summary.as_json(), 'runs': len(runs), 'report': str(report) if report else None})
    else:
        _print(summary.as_json(), len(runs), report)
    return EXIT_RUN_ERRORS if summary.errors else 0


def _print(s: dict[str, Any], total: int, report: Path | None) -> None:
    errors = s['errors']
    rate = f'{s["runs_per_minute"]:.1f} runs/min' if s['runs_per_minute'] else 'no run analysed'
    rtf = f', {s["real_time_factor"]:.1f}x real time' if s['real_time_factor'] else ''
    print(
        f'campaign: {total} runs; {s["analysed"]} analysed, {s["skipped"]} unchanged since analysed '
        f'(not recomputed), {len(errors)} in error; {rate}{rtf} on {s["workers"]} worker(s)'
    )
    for e in errors:
        sys.stdout.write(f'error: {printable(e["run_id"], 80)}: {printable(e["error"], 400)}\n')
    print(f'results: {s["out"]}')
    if report is not None:
        print(f'report: {report}')
