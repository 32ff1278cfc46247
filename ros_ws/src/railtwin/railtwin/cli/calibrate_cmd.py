"""``railtwin calibrate BAG --preset PRESET --out CALIBRATED.toml``: a twin fitted to a recording.

Order-tracks the recording, identifies the effective rolling radius and the preset's
identifiable parameters with their uncertainties, writes the calibrated preset (a file every
command and node accepts where a preset name goes) and prints the comparison before and after.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from railtwin.calibration import Calibration, calibrate, calibration_record, write_calibrated
from railtwin.cli.common import add_command, add_record_flags, print_record, print_table, write_json_file
from railtwin.cli.progress import progress
from railtwin.dynamics.params import load_preset
from railtwin.errors import RailtwinError

ORDER = 47
#: The line of the command in ``railtwin --help``.
SUMMARY = 'fit a preset to a recording (order tracking, identified parameters with uncertainties)'


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = add_command(sub, 'calibrate', __doc__, SUMMARY)
    p.add_argument(
        'bag', metavar='BAG', help='recorded run (rosbag2 folder with /measured/... and /measured/odom)'
    )
    p.add_argument('--preset', required=True, help='bundled preset name or preset TOML file')
    p.add_argument(
        '--out', required=True, metavar='CALIBRATED.toml', help='where to write the calibrated preset'
    )
    p.add_argument(
        '--params',
        metavar='KEY,...',
        help="preset parameters to fit (default: the preset model's identifiable set)",
    )
    p.add_argument(
        '--match',
        choices=['magnitude', 'complex'],
        default='magnitude',
        help='fit order amplitudes (default) or complex amplitudes (phases against the distance too)',
    )
    add_record_flags(p, 'plots (measured vs twin over speed) and calibration.json')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Calibrate, write the preset, print the evidence."""
    prior = load_preset(args.preset)
    keys = None
    if args.params is not None:
        keys = [k.strip() for k in args.params.split(',') if k.strip()]
        if not keys:
            msg = f'--params {args.params!r}: no keys'
            raise RailtwinError(msg)
    out = Path(args.out)
    if out.suffix != '.toml':
        msg = f'--out {out}: the calibrated preset must be a .toml file'
        raise RailtwinError(msg)
    with progress(4, desc='calibrate', unit='step', enabled=None if not args.json else False) as bar:

        def step(_text: str) -> None:
            bar.update(1)

        calib = calibrate(args.bag, prior, params=keys, match=args.match, progress=step)
    written = write_calibrated(calib, out)
    record = calibration_record(calib)
    record['preset_file'] = str(written)
    if args.report:
        from railtwin.calibration.plots import write_plots  # noqa: PLC0415  # matplotlib only here

        directory = Path(args.report)
        record['plots'] = [str(p) for p in write_plots(directory, calib)]
        write_json_file(directory, 'calibration.json', record)
    return print_record(args, record, lambda: _print(calib, written))


def _print(calib: Calibration, written: Path) -> None:
    r = calib.radius
    print(
        f'{calib.bag}: effective rolling radius {r.radius * 1e3:.2f} +- {r.sigma * 1e3:.3f} mm from the '
        f'order-1 line (preset {r.nominal * 1e3:.2f} mm; a speed-signal scale error is not separable from it)'
    )
    print(
        f'fit: excitation per {calib.result.grouping}, {calib.result.evaluations} model evaluations, '
        f'reduced chi-square {calib.result.chi2:.3g}'
    )
    rows: list[list[object]] = []
    for e in calib.result.estimates:
        value = f'{e.value:.4g} +- {e.sigma:.2g}' if e.identified else f'{e.value:.4g} (kept)'
        rows.append([e.key, value, e.unit, f'{e.prior:.4g}', 'yes' if e.identified else f'no: {e.reason}'])
    print_table(['parameter', 'value', 'unit', 'preset', 'identified'], rows)
    if calib.result.correlated:
        print('correlations of the identified parameters:')
        names = calib.result.correlated
        corr = calib.result.correlation
        print_table(
            ['', *names],
            [[n, *[f'{corr[i, j]:+.2f}' for j in range(len(names))]] for i, n in enumerate(names)],
        )
    for res in calib.resonance:
        print(
            f'{res.location}: resonance speed measured {res.measured:.1f} km/h, twin before '
            f'{res.before:.1f}, after {res.after:.1f} (nearest mode {res.mode_kind} {res.mode_hz:.2f} Hz '
            f'undamped, zeta {res.damping_ratio:.2f})'
        )
    table: list[list[object]] = [
        [
            row.location,
            f'{row.speed_kmh:.1f}',
            row.status,
            f'{row.measured:.3g}',
            _num(row.ratio_before),
            _num(row.ratio_after),
            _num(row.after_time_domain / row.measured if row.measured > 0 else math.nan),
            _num(row.frequency_error_before, '+.3f'),
            _num(row.frequency_error_after, '+.3f'),
            f'{row.coherence:.2f}',
        ]
        for row in calib.plateau_rows()
    ]
    print('order 1 at the plateaus (amplitude ratio twin / measured; frequency error twin - measured, Hz):')
    print_table(
        [
            'location',
            'km/h',
            'status',
            'measured',
            'before',
            'after',
            'after (time)',
            'df before',
            'df after',
            'coh',
        ],
        table,
    )
    for note in calib.notes:
        print(f'note: {note}')
    print(f'wrote {written}')


def _num(value: float, fmt: str = '.2f') -> str:
    return format(value, fmt) if math.isfinite(value) else '-'
