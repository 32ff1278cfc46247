"""``railtwin layout``: print the sensor layout."""

from __future__ import annotations

import argparse

from railtwin.cli.common import add_json_flag, print_json, print_table
from railtwin.layout import load_layout
from railtwin.topics import accel_topic

ORDER = 10


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('layout', help='print the sensor layout (channels, locations, topics)')
    p.add_argument(
        '--layout', metavar='FILE', help='layout CSV file (default: the bundled 39-channel layout)'
    )
    add_json_flag(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the layout as a table or JSON."""
    layout = load_layout(args.layout)
    if args.json:
        print_json(
            {
                'source': layout.source,
                'channels': layout.to_records(),
                'locations': [
                    {
                        'location': loc,
                        'measured_topic': accel_topic('measured', loc),
                        'sim_topic': accel_topic('sim', loc),
                        'channels': [c.number for c in layout.at(loc)],
                    }
                    for loc in layout.locations
                ],
            }
        )
        return 0
    rows: list[list[object]] = [
        [
            c.number,
            c.location,
            c.axis,
            c.direction,
            f'{c.sensitivity_mv_per_g:+g}',
            'inferred' if c.inferred else '',
        ]
        for c in layout.channels
    ]
    print_table(['ch', 'location', 'axis', 'direction', 'mV/g', 'note'], rows)
    return 0
