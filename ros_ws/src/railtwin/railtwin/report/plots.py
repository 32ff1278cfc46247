"""The report's plots, described once (``figures.py``) from the run-long views of the analysis.

- Campbell (speed-frequency map) per location in dB re 1 um/s^2 (ISO 1683), measured and twin
  side by side on one colour scale, with the wheel-order lines n v / (2 pi r) (labelled ``1x``,
  ``2x``, ...) and the twin's natural frequencies;
- order cuts: the amplitude along the first wheel orders against speed (``SpeedFrequencyMap.profile``);
- a waterfall of the spectra per speed bin at the location of the verdict;
- spectra at chosen speeds (the resonance speed, the lowest and the highest of the run): a
  speed bin of the map, not a run mean that smears the order lines;
- RMS against speed per location group, and the Sperling index Wz of the floor against speed
  (vertical weighting, from the map's lines: only where the location carries z channels only);
- the time history: speed, and the acceleration envelope of the verdict's location.

Speeds are shown in km/h, frequencies in Hz, accelerations in m/s^2.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from railtwin.analysis.detectors import ModeLike
from railtwin.analysis.engine import Analyzer
from railtwin.analysis.history import TimeHistory
from railtwin.analysis.speed import SpeedFrequencyMap
from railtwin.analysis.verdict import Verdict
from railtwin.comfort import sperling_lines
from railtwin.layout import Layout
from railtwin.report.figures import F64, PALETTE, Figure, Guide, Heatmap, Line, Panel, Waterfall
from railtwin.units import KMH_PER_MPS

#: dB reference for acceleration: 1e-6 m/s^2 (ISO 1683).
DB_REF = 1e-6
#: Dynamic range of the maps' colour scale (dB).
DB_RANGE = 60.0
#: Wheel orders drawn on the maps and cut.
MAP_ORDERS = (1, 2, 3, 4)
CUT_ORDERS = (1, 2, 3)
SOURCES = (('measured', 'measured', False), ('sim', 'twin', True))
#: Chosen speeds at least this far apart (km/h); a map row within this of a chosen speed (km/h).
_SPEEDS_APART_KMH = 3.0
_SPEED_MATCH_KMH = 2.0
_GROUPS = (
    ('axle', 'axle boxes'),
    ('frame', 'bogie frames'),
    ('air_spring', 'air-spring seats'),
    ('floor', 'car floor'),
)


@dataclass(frozen=True)
class PlotInput:
    """What the plots need besides the analyzer."""

    analyzer: Analyzer
    layout: Layout
    history: TimeHistory | None
    verdict: Verdict
    modes: Sequence[ModeLike]
    rolling_radius: float | None


def db(amp: F64) -> F64:
    """20 log10(amp / 1 um/s^2); NaN where amp <= 0 or missing."""
    with np.errstate(divide='ignore', invalid='ignore'):
        out = 20.0 * np.log10(np.asarray(amp, dtype=np.float64) / DB_REF)
    return np.where(np.isfinite(out), out, np.nan)


def _colors(locations: Sequence[str]) -> dict[str, str]:
    return {loc: PALETTE[i % len(PALETTE)] for i, loc in enumerate(locations)}


def _speed_range(an: Analyzer) -> tuple[float, float]:
    """Lowest and highest speed bin with data of any stream (km/h)."""
    lo, hi = math.inf, 0.0
    for src, loc in an.streams():
        got = an.views.rms_by_speed(src, loc)
        if got is None:
            continue
        centres, rms, _ = got
        seen = np.isfinite(rms).any(axis=1)
        if seen.any():
            lo = min(lo, float(centres[seen].min()) * KMH_PER_MPS)
            hi = max(hi, float(centres[seen].max()) * KMH_PER_MPS)
    return (lo, hi) if hi > 0 else (0.0, 1.0)


def focus_locations(inp: PlotInput) -> list[str]:
    """Measured locations, those of the verdict first (the strongest RMS first)."""
    measured = sorted({loc for src, loc in inp.analyzer.streams() if src == 'measured'})

    def peak(loc: str) -> float:
        got = inp.analyzer.views.rms_by_speed('measured', loc)
        return float(np.nanmax(got[1])) if got is not None and np.isfinite(got[1]).any() else 0.0

    first = sorted((loc for loc in inp.verdict.where if loc in measured), key=lambda loc: -peak(loc))
    return first + [loc for loc in measured if loc not in first]


def build_figures(inp: PlotInput) -> list[Figure]:
    """Every figure of the report, in reading order."""
    locs = focus_locations(inp)
    if not locs:
        return []
    figs = [_campbell(inp, loc) for loc in locs]
    figs.append(_order_cuts(inp, locs))
    focus = locs[0]
    fall = _waterfall(inp, focus)
    if fall is not None:
        figs.append(fall)
    figs.append(_spectra_at_speeds(inp, focus))
    figs.append(_rms_and_comfort(inp, locs))
    if inp.history is not None:
        hist = _time_history(inp, focus)
        if hist is not None:
            figs.append(hist)
    return [f for f in figs if f.panels]


def _guides(inp: PlotInput, x_end: float, f_top: float) -> tuple[Guide, ...]:
    out: list[Guide] = []
    r = inp.rolling_radius
    if r:
        slope = 1 / KMH_PER_MPS / (2 * math.pi * r)  # Hz per km/h of order 1
        out += [Guide(0.0, 0.0, x_end, n * x_end * slope, f'{n}x', '#ffffff') for n in MAP_ORDERS]
    # Modes of one kind closer than 2 % share one line label (e.g. bogie bounce in and out of phase).
    merged: list[tuple[str, list[float]]] = []
    for m in sorted(inp.modes, key=lambda m: m.frequency_hz):
        if not 0 < m.frequency_hz < f_top:
            continue
        kind = str(m.kind).replace('_', ' ')
        if merged and merged[-1][0] == kind and m.frequency_hz < 1.02 * merged[-1][1][0]:
            merged[-1][1].append(m.frequency_hz)
        else:
            merged.append((kind, [m.frequency_hz]))
    for kind, freqs in merged:
        label = f'{kind} {" / ".join(f"{f:.2f}" for f in freqs)} Hz'
        out += [Guide(0.0, f, x_end, f, label if f == freqs[0] else '', '#ff5050') for f in freqs]
    return tuple(out)


def _campbell(inp: PlotInput, loc: str) -> Figure:
    an = inp.analyzer
    band = an.config.bands[0]
    maps = [(label, m) for src, label, _ in SOURCES if (m := an.views.speed_map(src, loc)) is not None]
    _, v_hi = _speed_range(an)
    x_end = max(5.0, v_hi * 1.1)
    panels = []
    levels = [db(m.mean()) for _, m in maps]
    top = max((float(np.nanmax(z)) for z in levels if np.isfinite(z).any()), default=0.0)
    for (label, smap), z in zip(maps, levels, strict=True):
        v_edges = smap.speed_edges * KMH_PER_MPS
        cols = int(np.searchsorted(v_edges, x_end, side='right'))
        panels.append(
            Panel(
                f'{loc}, {label}',
                'speed (km/h)',
                'frequency (Hz)',
                heatmap=Heatmap(
                    v_edges[: cols + 1], smap.freq_edges, z[:cols].T, 'dB re 1 um/s^2', top - DB_RANGE, top
                ),
                guides=_guides(inp, x_end, band.f_high),
                xrange=(0.0, x_end),
                yrange=(float(smap.freq_edges[0]), float(band.f_high)),
            )
        )
    return Figure(
        f'campbell-{loc.replace("/", "-")}',
        f'Speed-frequency map (Campbell), {loc}',
        f'Amplitude per speed bin and frequency bin in dB (60 dB range, one scale for measured and twin); '
        f'white: wheel orders n v / (2 pi r), r = {inp.rolling_radius or math.nan:.3f} m; red: twin '
        'natural frequencies.',
        tuple(panels),
        columns=2,
        section='campbell',
    )


def _order_cuts(inp: PlotInput, locs: list[str]) -> Figure:
    an, r = inp.analyzer, inp.rolling_radius
    if not r:
        return Figure('order-cuts', 'Order cuts', 'no rolling radius: no wheel orders', ())
    colors = _colors(locs)
    lo, hi = _speed_range(an)
    panels = []
    for n in CUT_ORDERS:
        lines = []
        for loc in locs:
            for src, label, dash in SOURCES:
                smap = an.views.speed_map(src, loc)
                if smap is None:
                    continue
                v, amp, _, _ = smap.profile(2 * math.pi * r / n)
                ok = np.isfinite(amp)
                if ok.any():
                    lines.append(
                        Line(
                            v[ok] * KMH_PER_MPS,
                            amp[ok],
                            f'{loc} {label}',
                            colors[loc],
                            dash,
                            markers=True,
                            legend_group=f'{loc} {label}',
                        )
                    )
        panels.append(
            Panel(
                f'order {n} (f = {n} v / 2 pi r)',
                'speed (km/h)',
                'amplitude (m/s^2)',
                tuple(lines),
                xrange=(max(0.0, lo - 2), hi + 2),
                ylog=True,
            )
        )
    return Figure(
        'order-cuts',
        'Order cuts: amplitude along the wheel orders against speed',
        'Largest map amplitude along f = n v / (2 pi r) per speed bin; measured solid, twin dashed; '
        'click a legend entry to hide it.',
        tuple(panels),
        columns=3,
        section='orders',
        height=380,
    )


def _map_rows(smap: SpeedFrequencyMap) -> tuple[F64, F64, F64]:
    """(speed centres (km/h), frequency centres (Hz), mean (speed, freq)) of the rows with data."""
    mean = smap.mean()
    rows = np.isfinite(mean).any(axis=1)
    v = (smap.speed_edges[:-1] + smap.speed_edges[1:]) / 2 * KMH_PER_MPS
    f = (smap.freq_edges[:-1] + smap.freq_edges[1:]) / 2
    return v[rows], f, mean[rows]


def _waterfall(inp: PlotInput, loc: str) -> Figure | None:
    smap = inp.analyzer.views.speed_map('measured', loc)
    if smap is None:
        return None
    v, f, mean = _map_rows(smap)
    if v.size == 0:
        return None
    z = db(mean)
    panel = Panel(
        f'{loc}, measured', '', '',
        waterfall=Waterfall(f, v, z, 'frequency (Hz)', 'speed (km/h)', 'dB re 1 um/s^2'),
    )  # fmt: skip
    return Figure(
        f'waterfall-{loc.replace("/", "-")}',
        f'Waterfall, {loc}',
        f'One spectrum per {inp.analyzer.config.speed_map_step * KMH_PER_MPS:.1f} km/h speed bin '
        '(mean of its '
        'windows), in dB; drag to turn, scroll to zoom.',
        (panel,),
        section='waterfall',
        height=460,
    )


def chosen_speeds(inp: PlotInput) -> list[float]:
    """The resonance speed (when there is one), then the lowest and the highest of the run (km/h)."""
    lo, hi = _speed_range(inp.analyzer)
    out = []
    if inp.verdict.resonance is not None:
        out.append(inp.verdict.resonance.speed_kmh)
    for v in (lo, hi, (lo + hi) / 2):
        if all(abs(v - w) > _SPEEDS_APART_KMH for w in out):
            out.append(v)
    return out[:4]


def _spectra_at_speeds(inp: PlotInput, loc: str) -> Figure:
    an = inp.analyzer
    panels = []
    for kmh in chosen_speeds(inp):
        lines = []
        for src, label, dash in SOURCES:
            smap = an.views.speed_map(src, loc)
            if smap is None:
                continue
            v, f, mean = _map_rows(smap)
            if v.size == 0:
                continue
            i = int(np.argmin(np.abs(v - kmh)))
            if abs(v[i] - kmh) > _SPEED_MATCH_KMH:
                continue
            color = PALETTE[0] if src == 'measured' else PALETTE[1]
            lines.append(
                Line(f, np.where(mean[i] > 0, mean[i], np.nan), f'{label} ({v[i]:.1f} km/h)', color, dash)
            )
        res = inp.verdict.resonance
        tag = ' (resonance)' if res is not None and abs(kmh - res.speed_kmh) < _SPEED_MATCH_KMH / 4 else ''
        panels.append(
            Panel(f'{kmh:.1f} km/h{tag}', 'frequency (Hz)', 'amplitude (m/s^2)', tuple(lines), ylog=True)
        )
    return Figure(
        f'spectra-{loc.replace("/", "-")}',
        f'Spectra at chosen speeds, {loc}',
        'The map row (mean of the windows in one speed bin) at the resonance speed and at the lowest '
        'and highest speeds of the run.',
        tuple(panels),
        columns=2,
        section='spectra',
        height=340,
    )


def _group(loc: str) -> str:
    for key, name in _GROUPS:
        if key in loc:
            return name
    return 'other'


def _rms_and_comfort(inp: PlotInput, locs: list[str]) -> Figure:
    an = inp.analyzer
    colors = _colors(locs)
    by_group: dict[str, list[Line]] = {}
    for loc in locs:
        for src, label, dash in SOURCES:
            got = an.views.rms_by_speed(src, loc)
            if got is None:
                continue
            centres, rms, chans = got
            for j, ch in enumerate(chans):
                ok = np.isfinite(rms[:, j])
                if ok.any():
                    axis = inp.layout.channel(ch).axis
                    by_group.setdefault(_group(loc), []).append(
                        Line(
                            centres[ok] * KMH_PER_MPS,
                            rms[ok, j],
                            f'{loc} {axis} {label}',
                            colors[loc],
                            dash,
                            markers=True,
                            legend_group=f'{loc} {label}',
                        )
                    )
    panels = [
        Panel(f'RMS, {name}', 'speed (km/h)', 'RMS (m/s^2)', tuple(by_group[name]))
        for _, name in _GROUPS
        if name in by_group
    ]
    comfort = _sperling_lines(inp, [loc for loc in locs if 'floor' in loc], colors)
    if comfort:
        panels.append(Panel('Sperling Wz, car floor (vertical)', 'speed (km/h)', 'Wz', tuple(comfort)))
    return Figure(
        'rms-comfort',
        'RMS and ride comfort against speed',
        'Window RMS averaged per speed bin, per channel; Sperling Wz (vertical weighting, 0.5-40 Hz) '
        'from the spectra of each speed bin. Wz: 2.5 pronounced, 3 strong but tolerable, 3.5 unpleasant.',
        tuple(panels),
        columns=2,
        section='rms',
        height=360,
    )


def _sperling_lines(inp: PlotInput, floors: list[str], colors: dict[str, str]) -> list[Line]:
    out = []
    for loc in floors:
        for src, label, dash in SOURCES:
            got = inp.analyzer.views.rms_by_speed(src, loc)
            smap = inp.analyzer.views.speed_map(src, loc)
            if got is None or smap is None:
                continue
            if any(inp.layout.channel(c).axis != 'z' for c in got[2]):
                continue  # the map level mixes axes: the vertical weighting would not apply
            v, f, mean = _map_rows(smap)
            wz = np.array([sperling_lines(np.nan_to_num(row), f, 'vertical') for row in mean])
            if v.size:
                out.append(
                    Line(
                        v,
                        wz,
                        f'{loc} {label}',
                        colors[loc],
                        dash,
                        markers=True,
                        legend_group=f'{loc} {label}',
                    )
                )
    return out


def _time_history(inp: PlotInput, loc: str) -> Figure | None:
    hist = inp.history
    assert hist is not None
    speed_lines, accel_lines = [], []
    for src, label, dash in SOURCES:
        color = PALETTE[0] if src == 'measured' else PALETTE[1]
        sp = hist.speed(src)
        if sp is not None:
            speed_lines.append(Line(sp[0], sp[1] * KMH_PER_MPS, f'speed, {label}', color, dash))
        env = hist.envelope(src, loc)
        if env is not None:
            j = 0
            ch = env.channels[j]
            name = f'{loc} ch {ch} {label}'
            accel_lines.append(
                Line(
                    env.t,
                    env.hi[:, j],
                    f'{name} min-max',
                    color,
                    dash,
                    fill_to=env.lo[:, j],
                    legend_group=name,
                )
            )
            accel_lines.append(
                Line(env.t, env.rms[:, j], f'{name} RMS', color, dash=True, legend_group=f'{name} RMS')
            )
    if not accel_lines and not speed_lines:
        return None
    panels = (
        Panel('speed', 'time (s)', 'speed (km/h)', tuple(speed_lines)),
        Panel(f'acceleration, {loc}', 'time (s)', 'acceleration (m/s^2)', tuple(accel_lines)),
    )
    return Figure(
        'time-history',
        f'Time history: speed and acceleration ({loc})',
        'Envelope (minimum to maximum) and RMS per time bucket (0.25 s, doubled on long runs); '
        'time from the first message.',
        panels,
        shared_x=True,
        section='time',
        height=300,
    )
