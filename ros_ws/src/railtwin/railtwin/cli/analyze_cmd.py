"""``railtwin analyze BAG``: detections, root cause and measured-vs-twin comparison of a bag.

The bag's ``/measured/<location>/accel`` blocks and ``/measured/odom`` go through the same
:class:`~railtwin.analysis.engine.Analyzer` a node uses. The twin comes from ``/sim/...``
topics of the same bag, or of ``--against SIMBAG``; ``--twin PRESET`` takes the natural modes,
the rolling radius and the track spacings from the dynamics core.
"""

from __future__ import annotations

import argparse
import heapq
import math
from collections.abc import Iterator
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

from railtwin.analysis.config import (
    DEFAULT_TRACK_SPACINGS,
    HIGH_BAND,
    LOW_BAND,
    WINDOW_TYPES,
    AnalysisConfig,
    BandConfig,
    DetectorConfig,
)
from railtwin.analysis.detectors import ModeLike
from railtwin.analysis.engine import Analyzer
from railtwin.analysis.history import TimeHistory
from railtwin.analysis.psdpeak import PeakCollector
from railtwin.analysis.verdict import build_verdict
from railtwin.bag.reader import BagReader
from railtwin.blocks import NS_PER_S, AccelBlock
from railtwin.cli.common import add_json_flag, print_json, print_table
from railtwin.cli.progress import progress
from railtwin.errors import BagError, RailtwinError
from railtwin.fielddata.importer import RATE_OVERRIDE_KEY
from railtwin.layout import load_layout
from railtwin.odometry import OdomSample
from railtwin.report.outcome import Outcome, is_synthetic, verdict_lines
from railtwin.report.plots import PlotInput
from railtwin.text import printable
from railtwin.topics import ACCEL_BLOCK_TYPE, ODOMETRY_TYPE, odom_topic, parse_accel_topic

if TYPE_CHECKING:
    from railtwin.dynamics.nonlinear.route import Route
    from railtwin.report.fixes import Fix

ORDER = 60
IMU_TYPE = 'sensor_msgs/msg/Imu'
#: The detectors are evaluated every this much data time (s).
POLL_S = 1.0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('analyze', help='find what excites the vibration in a bag and compare with the twin')
    p.add_argument('bag', metavar='BAG', help='rosbag2 bag folder with /measured/<location>/accel blocks')
    p.add_argument(
        '--twin', metavar='PRESET', help='take modes, rolling radius and track spacings from a preset'
    )
    p.add_argument(
        '--set', dest='overrides', metavar='KEY=VALUE', action='append', default=[], help='preset override'
    )
    p.add_argument('--against', metavar='SIMBAG', help='bag with the twin streams (/sim/<location>/accel)')
    p.add_argument('--report', metavar='DIR', help='write PNG plots and index.html into DIR')
    p.add_argument('--location', action='append', default=[], metavar='L', help='analyse only this location')
    p.add_argument(
        '--rolling-radius', type=float, metavar='M', help='rolling radius (m); overrides the preset'
    )
    p.add_argument(
        '--spacing',
        action='append',
        default=[],
        metavar='NAME=M',
        help='periodic track spacing (m); repeatable; default: the preset or ribs/beams/sleepers/joints',
    )
    p.add_argument(
        '--wavelength-uncertainty',
        type=float,
        default=DetectorConfig().wavelength_systematic,
        metavar='FRACTION',
        help='relative systematic uncertainty of a wavelength (speed calibration, radius); default 0.01',
    )
    p.add_argument(
        '--max-harmonic',
        type=int,
        default=DetectorConfig().max_track_harmonic,
        metavar='K',
        help='highest harmonic k of a track spacing (lambda = spacing / k); default 3',
    )
    p.add_argument(
        '--route',
        metavar='FILE',
        type=Path,
        help='route file (CSV distance_m,curvature_per_m,cant_rad along the odometry distance) for the '
        "curve check; default: the --twin preset's route, if it has one",
    )
    p.add_argument('--window', choices=WINDOW_TYPES, default='hann', help='window function of the spectra')
    p.add_argument(
        '--overlap', type=float, default=LOW_BAND.overlap, metavar='FRACTION', help='Welch segment overlap'
    )
    p.add_argument(
        '--psd-peak',
        action='append',
        default=[],
        metavar='L',
        help='main frequency and half-power bandwidth of the response PSD at location L, measured and '
        'twin (seed 002 compares the bogie centre: bogie1/frame); repeatable',
    )
    p.add_argument(
        '--psd-band',
        type=float,
        nargs=2,
        default=(0.5, 15.0),
        metavar=('LO', 'HI'),
        help='band of the --psd-peak search (Hz); default 0.5 15',
    )
    p.add_argument(
        '--psd-segment-s',
        type=float,
        default=16.384,
        metavar='S',
        help='Welch segment of the --psd-peak PSD (s): its inverse is the resolution; default 16.384',
    )
    _add_band_options(p, LOW_BAND, '', 'low band')
    _add_band_options(p, HIGH_BAND, 'high-', 'high (P2) band')
    p.add_argument(
        '--no-high-band', action='store_true', help='analyse the low band only (no P2 band at the axle boxes)'
    )
    add_json_flag(p)
    p.set_defaults(func=run)


#: The options of one analysis band: (field of BandConfig, option, metavar, what it sets).
_BAND_OPTIONS = (
    ('f_low', 'f-low', 'HZ', 'lower edge (Hz)'),
    ('f_high', 'f-high', 'HZ', 'upper edge (Hz)'),
    ('window_s', 'window-s', 'S', 'window length (s)'),
    ('segment_s', 'segment-s', 'S', 'Welch segment (s)'),
    ('update_s', 'update-s', 'S', 'update interval (s)'),
)


def _add_band_options(p: argparse.ArgumentParser, band: BandConfig, prefix: str, name: str) -> None:
    """``--{prefix}f-low`` and the other options of one band, its defaults the band's own."""
    for attr, option, metavar, what in _BAND_OPTIONS:
        default = getattr(band, attr)
        p.add_argument(
            f'--{prefix}{option}', type=float, default=default, metavar=metavar, help=f'{name}: {what}'
        )


def _band(args: argparse.Namespace, band: BandConfig, prefix: str) -> BandConfig:
    """The band as the options of :func:`_add_band_options` set it (``--overlap`` for all bands)."""
    given = {attr: getattr(args, f'{prefix}{option}'.replace('-', '_')) for attr, option, *_ in _BAND_OPTIONS}
    return replace(band, overlap=args.overlap, **given)


@dataclass
class _Twin:
    modes: tuple[ModeLike, ...] = ()
    rolling_radius: float | None = None
    spacings: dict[str, float] = field(default_factory=dict)
    axle_positions: dict[str, float] = field(default_factory=dict)
    description: str = 'none'
    route: Route | None = None


def _from_preset(name: str, overrides: list[str]) -> _Twin:
    """Modes, rolling radius and spacings of a preset (the dynamics core imported only here)."""
    try:
        from railtwin.dynamics import (  # noqa: PLC0415  # optional: only for --twin
            attributable_modes,
            axle_positions,
            load_preset,
            rolling_radius,
        )

        preset = load_preset(name, overrides)
        # Only modes the twin's excitation drives and its sensors see (input/output matrices).
        modes = tuple(attributable_modes(preset))
        radius = float(rolling_radius(preset))
        spacings = dict(preset.track_spacings())
        axles = axle_positions(preset)
        route = None
        if preset.has('route.radius'):
            from railtwin.dynamics.nonlinear.route import Route  # noqa: PLC0415  # loads numba

            route = Route.of_preset(preset)
    except (ImportError, AttributeError) as err:
        msg = f'--twin {name}: the dynamics core is not available ({err})'
        raise RailtwinError(msg) from err
    return _Twin(modes, radius, spacings, axles, f'preset {name}', route)


def _route(args: argparse.Namespace, twin: _Twin) -> Route | None:
    """The route of the curve check: ``--route`` or the twin preset's."""
    if args.route is None:
        return twin.route
    from railtwin.dynamics.nonlinear.route import Route  # noqa: PLC0415  # loads numba

    return Route.from_csv(args.route)


def _parse_spacings(items: list[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition('=')
        try:
            spacing = float(value)
        except ValueError:
            spacing = math.nan
        if not sep or not name or not spacing > 0:
            msg = f'--spacing {item!r}: expected NAME=METRES with METRES > 0, e.g. ribs=1.6'
            raise RailtwinError(msg)
        out[name] = spacing
    return out


def _block_topics(reader: BagReader, source: str, locations: list[str]) -> list[str]:
    topics = []
    for topic, msgtype in reader.topics.items():
        parsed = parse_accel_topic(topic)
        wanted = parsed is not None and parsed[0] == source and (not locations or parsed[1] in locations)
        if msgtype == ACCEL_BLOCK_TYPE and wanted:
            topics.append(topic)
    return sorted(topics)


def _measured_topics(reader: BagReader, args: argparse.Namespace) -> list[str]:
    """The measured block topics to analyse; every ``--location`` asked for must have one."""
    measured = _block_topics(reader, 'measured', args.location)
    if not measured:
        where = f' for location(s) {", ".join(args.location)}' if args.location else ''
        types = sorted(set(reader.topics.values()))
        held = f'it holds {printable(", ".join(types), 120)}' if types else 'it holds no topic'
        hint = '; railtwin import --map TOPIC=LOCATION converts IMU bags' if IMU_TYPE in types else ''
        msg = f'{args.bag}: no /measured/<location>/accel block topics{where} ({held}{hint})'
        raise BagError(msg)
    if args.location:
        have = {parse_accel_topic(t)[1] for t in measured}  # type: ignore[index]
        missing = [loc for loc in args.location if loc not in have]
        if missing:
            msg = f'{args.bag}: no block topic for location(s) {", ".join(missing)}'
            raise BagError(msg)
    return measured


def _events(
    reader: BagReader, topics: list[str], *, reference: bool
) -> Iterator[tuple[int, str, str, AccelBlock | OdomSample]]:
    for topic, msgtype, t, record in reader.records(topics, reference=reference):
        yield t, topic, msgtype, record


def _config(args: argparse.Namespace) -> AnalysisConfig:
    """The analysis options of the command line (every band edge and window)."""
    low, high = _band(args, LOW_BAND, ''), _band(args, HIGH_BAND, 'high-')
    return AnalysisConfig(
        bands=(low,) if args.no_high_band else (low, high),
        window=args.window,
        detector=replace(
            DetectorConfig(),
            wavelength_systematic=args.wavelength_uncertainty,
            max_track_harmonic=args.max_harmonic,
        ),
    )


@dataclass(frozen=True)
class Analysis:
    """What one analysis of a bag gives: the outcome (PSD peaks included) and the plot input."""

    outcome: Outcome
    plots: PlotInput


def run(args: argparse.Namespace) -> int:
    """Analyse the bag; print detections, root cause, comparison and data quality."""
    done = analyze(args)
    return _print(args, done.outcome, done.plots)


def analyze(args: argparse.Namespace, *, reference: bool = False) -> Analysis:  # noqa: C901  # one flow
    """The analysis of ``railtwin analyze`` (options as parsed), without printing anything.

    ``railtwin campaign`` runs this same function on its workers, one bag per task. With
    ``reference`` every message is decoded by rosbags instead of railtwin's CDR decoder (the
    benchmark's baseline and the tests' reference; the results are the same).
    """
    layout = load_layout()
    for loc in [*args.location, *args.psd_peak]:
        layout.at(loc)  # unknown location: one-line LayoutError
    if not 0 <= args.wavelength_uncertainty < 0.5:  # noqa: PLR2004
        msg = f'--wavelength-uncertainty {args.wavelength_uncertainty}: must be in [0, 0.5)'
        raise RailtwinError(msg)
    twin = _from_preset(args.twin, args.overrides) if args.twin else _Twin()
    if args.overrides and not args.twin:
        msg = '--set needs --twin PRESET'
        raise RailtwinError(msg)
    radius = args.rolling_radius if args.rolling_radius is not None else twin.rolling_radius
    spacings = _parse_spacings(args.spacing) or twin.spacings or dict(DEFAULT_TRACK_SPACINGS)
    config = _config(args)
    analyzer = Analyzer(
        config,
        layout,
        modes=twin.modes,
        rolling_radius=radius,
        track_spacings=spacings,
        axle_positions=twin.axle_positions,
        route=_route(args, twin),
    )
    with ExitStack() as stack:
        main = stack.enter_context(BagReader(args.bag))
        override = main.custom_data.get(RATE_OVERRIDE_KEY)
        if override:  # every analysis of a relabelled bag says so
            analyzer.notes.append(f'{args.bag}: sample rate overridden at import: {override}')
        measured = _measured_topics(main, args)
        odom = odom_topic('measured')
        main_topics = measured + ([odom] if main.topics.get(odom) == ODOMETRY_TYPE else [])
        streams = [_events(main, main_topics, reference=reference)]
        sim_reader = main
        if args.against:
            sim_reader = stack.enter_context(BagReader(args.against))
        sim_topics = _block_topics(sim_reader, 'sim', args.location)
        if args.against and not sim_topics:
            msg = f'{args.against}: no /sim/<location>/accel block topics'
            raise BagError(msg)
        sim_odom = odom_topic('sim')
        if sim_reader.topics.get(sim_odom) == ODOMETRY_TYPE:
            sim_topics = [*sim_topics, sim_odom]
        if sim_topics:
            streams.append(_events(sim_reader, sim_topics, reference=reference))
        if args.against:
            twin.description = f'{twin.description}; streams from {args.against}'
        elif sim_topics:
            twin.description = f'{twin.description}; streams from the /sim topics of the bag'
        counts = main.message_counts
        total = sum(counts.get(t, 0) for t in main_topics) + sum(
            sim_reader.message_counts.get(t, 0) for t in sim_topics
        )
        history = TimeHistory()
        peaks = PeakCollector(args.psd_peak, args.psd_segment_s)
        events = streams[0] if len(streams) == 1 else heapq.merge(*streams, key=lambda e: e[0])
        _feed(analyzer, history, events, total, args, peaks=peaks)
        custom_data = main.custom_data
    out = _outcome(args, analyzer, twin, radius, spacings, custom_data=custom_data, peaks=peaks)
    plots = PlotInput(analyzer, layout, history, out.verdict, twin.modes, radius)
    return Analysis(out, plots)


def _feed(
    analyzer: Analyzer,
    history: TimeHistory,
    events: Iterator[tuple[int, str, str, AccelBlock | OdomSample]],
    total: int,
    args: argparse.Namespace,
    *,
    peaks: PeakCollector,
) -> None:
    next_poll: int | None = None
    sources: dict[str, str] = {}  # topic -> its source (measured, sim), parsed once per topic
    with progress(total, desc='analyze', unit='msg', enabled=None if not args.json else False) as bar:
        for t, topic, _, record in events:
            bar.update(1)
            source = sources.get(topic)
            if source is None:
                source = sources[topic] = topic.strip('/').split('/')[0]
            if isinstance(record, OdomSample):
                analyzer.feed_odom(source, record)
                history.add_odom(source, record)
                continue
            analyzer.feed_block(source, record)
            history.add_block(source, record)
            peaks.add(source, record)
            if next_poll is None:
                next_poll = t + round(POLL_S * NS_PER_S)
            if t >= next_poll:
                analyzer.poll(t, with_spectra=False)  # the findings are read at the end
                next_poll += round(POLL_S * NS_PER_S)
    analyzer.poll(with_spectra=False, final=True)


def _outcome(
    args: argparse.Namespace,
    an: Analyzer,
    twin: _Twin,
    radius: float | None,
    spacings: dict[str, float],
    *,
    custom_data: dict[str, str],
    peaks: PeakCollector,
) -> Outcome:
    findings = an.all_findings()
    roots = an.root_causes()
    has_twin = any(s == 'sim' for s, _ in an.streams())
    rows = an.comparison.rows() if has_twin else []
    places = {ch.number: ch.location for ch in an.layout.channels}
    verdict = build_verdict(findings, roots, rows, places, has_twin=has_twin)
    fixes: list[Fix] = []
    source = 'no twin preset given (--twin): no what-if to predict'
    if args.twin:
        from railtwin.report.fixes import ranked_fixes  # noqa: PLC0415  # the dynamics core: only with --twin

        where = verdict.where[0] if verdict.where else 'floor/mid'
        fixes, source = ranked_fixes(args.twin, args.overrides, args.bag, where)
    synthetic, note = is_synthetic(custom_data)
    return Outcome(
        bag=str(args.bag),
        twin=twin.description,
        rolling_radius=radius,
        spacings=spacings,
        modes=twin.modes,
        findings=findings,
        root_causes=roots,
        comparison=rows,
        quality=an.quality(),
        resets=an.resets,
        verdict=verdict,
        fixes=fixes,
        fixes_source=source,
        synthetic=synthetic,
        synthetic_note=note,
        notes=tuple(an.notes),
        psd_peaks=peaks.results(*args.psd_band),
        psd_band=(float(args.psd_band[0]), float(args.psd_band[1])),
        impulses=sorted((e for log in an.impulses.values() for e in log.largest), key=lambda e: e.stamp_ns),
        impulse_counts={s: log.summary() for s, log in an.impulses.items() if log.count},
        ride=an.ride.rows(),
        curve_passes=list(an.curving.passes) if an.curving is not None else [],
        lateral_loads=list(an.curving.loads) if an.curving is not None else [],
    )


def _print(args: argparse.Namespace, out: Outcome, plots: PlotInput) -> int:
    if args.report:
        from railtwin.report.writer import write_report  # noqa: PLC0415  # plotly and matplotlib only here

        write_report(Path(args.report), out, plots, f'railtwin analyze {Path(args.bag).name}')
    if args.json:
        print_json({**out.as_json(), 'report': args.report})
        return 0
    if out.synthetic:
        print(f'SYNTHETIC DATA: {out.synthetic_note}')
    print(out.header())
    for line in out.notes:
        print(f'note: {printable(line, None)}')
    print('\nAnswer')
    for line in verdict_lines(out.verdict):
        print(f'  {line}')
    _print_fixes(out)
    print('\nRoot cause')
    for line in out.root_lines():
        print(f'  {line}')
    for table in out.tables():
        print(f'\n{table.title}')
        print_table(table.headers, table.text_rows())
        if table.note:
            print(table.note)
    if args.report:
        print(f'\nreport: {Path(args.report) / "index.html"}')
    return 0


def _print_fixes(out: Outcome) -> None:
    """The ranked fixes with their predicted effect (nothing when none can be predicted)."""
    if not out.fixes:
        return
    print(f'\nWhat would fix it ({out.fixes_source})')
    print_table(
        [
            'rank',
            'fix',
            'what-if',
            'worst RMS now (m/s^2)',
            'with fix',
            'change',
            'Wz now',
            'Wz with fix',
        ],
        [
            [
                i,
                f.label,
                f.what_if,
                f'{f.rms_before:.3f}',
                f'{f.rms_after:.3f}',
                f.change,
                f'{f.wz_before:.2f}',
                f'{f.wz_after:.2f}',
            ]
            for i, f in enumerate(out.fixes, 1)
        ],
    )
