"""``railtwin mitigate BAG --preset CALIBRATED.toml``: ranked fixes along the recorded speed history."""

from __future__ import annotations

import argparse
from pathlib import Path

from railtwin.calibration.mitigate import Ranking, rank_fixes, speed_history
from railtwin.campaign.studies import mapper
from railtwin.cli.common import (
    add_cluster_flags,
    add_command,
    add_record_flags,
    print_record,
    print_table,
    write_json_file,
)
from railtwin.dynamics.params import load_preset

ORDER = 48
#: The line of the command in ``railtwin --help``.
SUMMARY = 'what would fix it: candidate fixes ranked on the (calibrated) twin along the recorded speeds'


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = add_command(sub, 'mitigate', __doc__, SUMMARY)
    p.add_argument('bag', metavar='BAG', help='recorded run whose speed history is used (/measured/odom)')
    p.add_argument('--preset', required=True, help='calibrated preset TOML (or a bundled preset name)')
    p.add_argument('--location', default='floor/mid', help='sensor location judged (default floor/mid)')
    add_cluster_flags(p, 'the fixes')
    add_record_flags(p, 'mitigation.json (the ranking: every fix with its RMS and Wz along the run)')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Rank the fixes and print them."""
    preset = load_preset(args.preset)
    history = speed_history(args.bag)
    with mapper(args.scheduler, args.workers) as map_fn:  # one task per fix, or in this process
        ranking = rank_fixes(preset, history, location=args.location, map_fn=map_fn)
    record = ranking.as_dict()
    if args.report:
        write_json_file(Path(args.report), 'mitigation.json', record)
    return print_record(args, record, lambda: _print(ranking))


def _print(ranking: Ranking) -> None:
    b = ranking.baseline
    print(
        f'{ranking.preset}, {ranking.location}: worst {b.rms_worst:.3g} m/s^2 RMS (Wz {b.wz_worst:.2f}) at '
        f'{b.worst_speed_kmh:.1f} km/h; over the run {b.rms_run:.3g} m/s^2 (Wz {b.wz_run:.2f})'
    )
    print(f'offending mode: {ranking.offending_mode}')
    rows: list[list[object]] = [
        [
            f.rank,
            f.name,
            f'{f.rms_worst:.3g} @ {f.worst_speed_kmh:.1f}',
            f'{f.wz_worst:.2f}',
            f'{f.rms_run:.3g}',
            f'{f.wz_run:.2f}',
            f'{f.reduction_rms_worst_pct:+.0f}',
            f'{f.reduction_wz_worst_pct:+.0f}',
            f'{f.reduction_rms_run_pct:+.0f}',
            f'{f.reduction_wz_run_pct:+.0f}',
        ]
        for f in ranking.fixes
    ]
    print_table(
        [
            '#',
            'fix',
            'worst RMS @ km/h',
            'Wz',
            'run RMS',
            'run Wz',
            '-RMS %',
            '-Wz %',
            '-run RMS %',
            '-run Wz %',
        ],
        rows,
    )
    for f in ranking.fixes:
        print(f'{f.rank}. {f.name}: {f.description}; changes {f.changes}')
    for text in ranking.not_evaluated:
        print(f'not evaluated: {text}')
