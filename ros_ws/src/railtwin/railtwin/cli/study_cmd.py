"""``railtwin study PRESET --grid KEY=V1,V2,... --speeds START:STOP:STEP``: a parameter study.

Every point of the grid (the Cartesian product of the ``--grid`` axes) is the steady-state sweep
of ``railtwin sweep`` with that point's preset overrides: one task per point, on a Dask cluster
with ``--scheduler`` or ``--workers``, else in this process (the same numbers either way).
"""

from __future__ import annotations

import argparse

from railtwin.campaign.studies import grid_points, mapper, parse_axis, run_study
from railtwin.cli.common import add_cluster_flags, add_command, add_json_flag, print_json, print_table
from railtwin.cli.dynamics_args import add_preset_args, parse_speeds_kmh, preset_from_args

ORDER = 44
#: The line of the command in ``railtwin --help``.
SUMMARY = 'sweep the twin over a grid of preset parameters (one task per point, optionally on Dask)'


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = add_command(sub, 'study', __doc__, SUMMARY)
    add_preset_args(p)
    p.add_argument(
        '--grid',
        action='append',
        required=True,
        metavar='KEY=V1,V2,...',
        help='an axis of the grid (preset key, SI values); repeatable: the grid is every combination',
    )
    p.add_argument(
        '--speeds', required=True, metavar='START:STOP:STEP', help='speeds in km/h, e.g. 10:60:2.5'
    )
    p.add_argument('--location', default='floor/mid', help='layout location (default floor/mid)')
    p.add_argument('--axis', default='z', choices=['x', 'y', 'z'], help='vehicle axis (default z)')
    p.add_argument('--seed', type=int, default=0, help='seed of the random irregularity (default 0)')
    add_cluster_flags(p, 'the grid points')
    add_json_flag(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Evaluate the grid and print one row per point."""
    preset = preset_from_args(args)  # a bad preset or override: one line before any task
    axes = [parse_axis(text) for text in args.grid]
    speeds = parse_speeds_kmh(args.speeds)
    for point in grid_points(axes):  # unknown keys and bad values: one line before any task
        preset.with_overrides(point)
    with mapper(args.scheduler, args.workers) as map_fn:
        results = run_study(
            map_fn,
            args.preset,
            args.overrides,
            axes,
            speeds,
            location=args.location,
            axis=args.axis,
            seed=args.seed,
        )
    if args.json:
        print_json({'preset': preset.name, 'location': args.location, 'axis': args.axis, 'points': results})
        return 0
    keys = [a.key for a in axes]
    best = min(range(len(results)), key=lambda i: results[i]['worst_rms_mps2'])
    rows: list[list[object]] = [
        [
            *(r['point'][k] for k in keys),
            f'{r["worst_rms_mps2"]:.4g}',
            f'{r["worst_speed_kmh"]:.4g}',
            f'{r["worst_sperling_wz"]:.3f}',
            'lowest' if i == best else '',
        ]
        for i, r in enumerate(results)
    ]
    print(f'{preset.name}: {args.location} {args.axis}; {len(results)} grid points over {len(speeds)} speeds')
    print_table([*keys, 'worst RMS (m/s^2)', 'at km/h', 'worst Wz', ''], rows)
    return 0
