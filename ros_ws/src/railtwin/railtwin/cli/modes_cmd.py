"""``railtwin modes PRESET [--set k=v ...]``: natural modes (undamped f_n, damped f_d, damping, kind)."""

from __future__ import annotations

import argparse

from railtwin.cli.common import add_json_flag, print_json, print_table
from railtwin.cli.dynamics_args import add_preset_args, preset_from_args
from railtwin.dynamics import build_model, modal_analysis

ORDER = 42


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('modes', help='natural modes of a preset (frequency, damping ratio, kind)')
    add_preset_args(p)
    p.add_argument(
        '--shapes',
        action='store_true',
        help='include the mode shapes in the JSON output (per DOF, and as the vertical sensors see them)',
    )
    add_json_flag(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the modes as a table or JSON."""
    preset = preset_from_args(args)
    model = build_model(preset)
    modes = modal_analysis(model)
    if args.json:
        records = []
        for m in modes:
            rec: dict[str, object] = {
                'frequency_hz': m.frequency_hz,
                'damped_frequency_hz': m.damped_frequency_hz,
                'damping_ratio': m.damping_ratio,
                'kind': m.kind,
                'label': m.label,
            }
            if args.shapes:
                rec['shape'] = m.shape
                rec['at_sensors'] = m.at_sensors  # vertical, per modelled sensor location
            records.append(rec)
        print_json({'preset': preset.name, 'rolling_radius_m': model.rolling_radius, 'modes': records})
        return 0
    rows: list[list[object]] = [
        [f'{m.frequency_hz:.3f}', f'{m.damped_frequency_hz:.3f}', f'{m.damping_ratio:.3f}', m.kind, m.label]
        for m in modes
    ]
    print_table(['f_n (Hz)', 'f_d (Hz)', 'zeta', 'kind', 'label'], rows)
    return 0
