"""``railtwin presets``: list the bundled vehicle presets."""

from __future__ import annotations

import argparse

from railtwin.cli.common import add_json_flag, print_json, print_table
from railtwin.dynamics import list_presets, load_preset

ORDER = 40


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('presets', help='list the bundled vehicle presets')
    add_json_flag(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the presets as a table or JSON."""
    infos = list_presets()
    if args.json:
        records = []
        for info in infos:
            preset = load_preset(info.name)
            records.append(
                {
                    'name': info.name,
                    'description': info.description,
                    'source': info.source,
                    'model': preset.model,
                    'track_spacings_m': preset.track_spacings(),
                }
            )
        print_json({'presets': records})
        return 0
    print_table(['name', 'description', 'source'], [[i.name, i.description, i.source] for i in infos])
    return 0
