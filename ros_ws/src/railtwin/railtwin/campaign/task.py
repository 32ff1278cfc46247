"""One campaign task: the analysis of ``railtwin analyze`` on one bag, as result rows.

The task runs on a Dask worker. It parses the campaign's analysis options with the parser of
``railtwin analyze`` itself and calls :func:`railtwin.cli.analyze_cmd.analyze`, so that a
campaign and a single-process ``railtwin analyze`` of the same bag with the same options are
the same computation. It returns plain records (no file is written on the worker: the
client writes the dataset, so a remote cluster needs to read the bags, not to share the output
folder).

A bag that cannot be analysed (unreadable, corrupt, no accelerometer topic) is a result too:
status ``error`` and the one-line message the command line would print.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import socket
import sys
import time
from collections.abc import Sequence
from typing import Any, NoReturn

import numpy as np

from railtwin.analysis.compare import ComparisonRow
from railtwin.analysis.results import agreement
from railtwin.analysis.spectra import dominant
from railtwin.bag.reader import BagReader
from railtwin.blocks import NS_PER_S
from railtwin.cli import analyze_cmd
from railtwin.comfort import Direction, sperling_lines
from railtwin.errors import RailtwinError
from railtwin.text import printable
from railtwin.units import KMH_PER_MPS

#: Wheel orders whose amplitude every band row carries (order_1_amplitude ... ).
WHEEL_ORDERS = (1, 2, 3)
#: Longest error text kept in the results (characters).
ERROR_LIMIT = 600

Record = dict[str, Any]


class _Parser(argparse.ArgumentParser):
    """An argument parser that raises instead of printing the usage and exiting."""

    def error(self, message: str) -> NoReturn:
        raise RailtwinError(message)


def analyze_parser() -> argparse.ArgumentParser:
    """The parser of ``railtwin analyze`` alone (its options, defaults and checks)."""
    parser: argparse.ArgumentParser = _Parser(prog='railtwin')
    sub = parser.add_subparsers(dest='command', required=True)
    analyze_cmd.register(sub)
    return parser


def analysis_options(bag: str, options: Sequence[str]) -> argparse.Namespace:
    """``railtwin analyze BAG OPTIONS`` as parsed, for a worker (no report, no terminal output).

    Raises:
        RailtwinError: An option ``railtwin analyze`` does not accept, in one line.
    """
    parser = analyze_parser()
    try:
        args, extra = parser.parse_known_args(['analyze', bag, *options])
    except RailtwinError as err:
        msg = f'analysis options {" ".join(options)!r}: {err}'
        raise RailtwinError(msg) from None
    if extra:
        msg = f'analysis options: railtwin analyze does not accept {" ".join(extra)}'
        raise RailtwinError(msg)
    if args.report:
        msg = (
            'analysis options: --report is per bag; the campaign writes its own report (--report of campaign)'
        )
        raise RailtwinError(msg)
    args.json = True  # no progress bar on a worker
    return args


def settings(options: Sequence[str]) -> dict[str, object]:
    """Every analysis setting of the options, defaults included (what the settings digest covers)."""
    args = analysis_options('BAG', options)
    skip = {'bag', 'json', 'report', 'func', 'command'}
    return {k: v for k, v in sorted(vars(args).items()) if k not in skip}


def analyze_run(bag: str, options: Sequence[str]) -> Record:
    """Analyse one bag; the run's result record (``status`` ``ok`` or ``error``)."""
    started = time.perf_counter()
    cpu0 = time.process_time()
    out: Record = {'status': 'ok', 'error': '', 'tables': {}}
    try:
        args = analysis_options(bag, options)
        done = analyze_cmd.analyze(args)
        with BagReader(bag) as reader:
            span = (reader.end_ns - reader.start_ns) / NS_PER_S
        out['data_s'] = span
        out['tables'] = result_tables(done)
        out['verdict'] = done.outcome.verdict.cause
        out['verdict_text'] = done.outcome.verdict.cause_text
        out['synthetic'] = done.outcome.synthetic
    except RailtwinError as err:
        out.update(status='error', error=printable(str(err), ERROR_LIMIT), tables={})
    except Exception as err:  # noqa: BLE001  # a campaign never stops on one bag: the error is its row
        text = f'{bag}: {type(err).__name__}: {err}'
        out.update(status='error', error=printable(text, ERROR_LIMIT), tables={})
    out['wall_s'] = time.perf_counter() - started
    out['cpu_s'] = time.process_time() - cpu0
    out['worker'] = f'{socket.gethostname()}:{os.getpid()}'
    out['peak_rss_bytes'] = _peak_rss()
    return out


def _peak_rss() -> int:
    """Peak resident memory of this process so far (bytes)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak) * (1 if sys.platform == 'darwin' else 1024)


def result_tables(done: analyze_cmd.Analysis) -> dict[str, list[Record]]:
    """The band, detection and root-cause rows of one analysis."""
    an = done.plots.analyzer
    radius = done.outcome.rolling_radius
    bands = [_band_row(an.comparison, row, radius) for row in an.comparison.rows()]
    detections = [_plain(f.as_dict()) for f in done.outcome.findings]
    roots = []
    for source, rc in done.outcome.root_causes.items():
        rec = rc.as_dict()
        best = rc.ranked[0] if rc.ranked else None
        roots.append(
            {
                'source': source,
                'verdict': rc.verdict,
                'best_label': best.label if best is not None else '',
                'wavelength_m': rc.wavelength,
                'wavelength_sigma_m': rc.wavelength_sigma,
                'speed_min_kmh': rc.speed_min * KMH_PER_MPS,
                'speed_max_kmh': rc.speed_max * KMH_PER_MPS,
                'windows': rc.windows,
                'channels': list(rc.channels),
                'summary': rc.summary,
                'ranked': str(rec['ranked']),
            }
        )
    return {'bands': bands, 'detections': detections, 'root_causes': roots}


def _plain(rec: dict[str, object]) -> Record:
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in rec.items()}


def _band_row(comparison: Any, row: ComparisonRow, radius: float | None) -> Record:
    """One channel in one speed band: the measured numbers, the order amplitudes, Sperling."""
    spectra = comparison.mean_spectra(row.channel, row.speed_high)
    rec: Record = {
        'channel': row.channel,
        'location': row.location,
        'axis': row.axis,
        'speed_low_kmh': row.speed_low * KMH_PER_MPS,
        'speed_high_kmh': row.speed_high * KMH_PER_MPS,
        'dominant_frequency_hz': row.measured_dominant_frequency,
        'rms_mps2': row.measured_rms,
        'windows': row.windows,
    }
    for n in WHEEL_ORDERS:
        rec[f'order_{n}_amplitude_mps2'] = _order_amplitude(spectra, row, radius, n)
    low = next(iter(spectra.values()), None)  # the first analysis band is the low (ride) band
    direction: Direction = 'vertical' if row.axis == 'z' else 'lateral'
    rec['sperling_wz'] = sperling_lines(low[1], low[0], direction) if low is not None else math.nan
    rec['twin_modelled'] = row.modelled
    rec['twin_dominant_frequency_hz'] = row.twin_dominant_frequency
    rec['twin_rms_mps2'] = row.twin_rms
    rec['amplitude_ratio'] = row.amplitude_ratio
    rec['coherence'] = row.coherence
    rec['agreement'] = agreement(row) if row.modelled else 'not modelled'
    return rec


def _order_amplitude(
    spectra: dict[str, tuple[Any, Any]], row: ComparisonRow, radius: float | None, order: int
) -> float:
    """Amplitude of wheel order ``order`` over the speed band (m/s^2); NaN when it cannot be read.

    Over the band the order's line runs from ``n v_low / (2 pi r)`` to ``n v_high / (2 pi r)``.
    The order's amplitude is the largest line of the band's mean amplitude spectrum in that span
    (and one line either side), refined by the same peak interpolation as the dominant
    frequency. The finest analysis band whose lines reach the span's top is used.
    """
    if not radius or not (math.isfinite(row.speed_low) and row.speed_high > 0):
        return math.nan
    f_lo = order * row.speed_low / (2 * math.pi * radius)
    f_hi = order * row.speed_high / (2 * math.pi * radius)
    usable = [(float(f[1] - f[0]), f, a) for f, a in spectra.values() if f.size > 2 and f[-1] >= f_hi]  # noqa: PLR2004
    if not usable:
        return math.nan
    df, freqs, amp = min(usable, key=lambda u: u[0])
    lo = max(1, int(np.searchsorted(freqs, f_lo - df)))
    hi = min(freqs.size, int(np.searchsorted(freqs, f_hi + df, side='right')))
    if hi <= lo:
        return math.nan
    return float(dominant(np.asarray(amp, dtype=np.float32), df, slice(lo, hi))[1])
