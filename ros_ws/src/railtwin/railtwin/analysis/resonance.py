"""Resonance: an excitation line crossing a natural frequency of the twin, amplified.

For a speed line (f = v / lambda, seen at several speeds) and a mode of frequency f_m, the
run-long amplitude along the line is read from each location's speed-frequency map (one
value per speed bin: the largest mean amplitude on the line in that bin), so the evidence
of low speeds is not lost when the record history rolls over. With rho = f / f_m:

- the line crosses the mode when the map has it below (rho <= 1 - far), near
  (|rho - 1| <= near) and above (rho >= 1 + far) the mode; a line seen below and near but
  not (yet) above counts as reaching it, with a lower support (``ONE_SIDED``): the top speed
  of a run brings the excitation onto the mode (seed 001: axle-box vibration strongest at
  the top speed, 400 km/h);
- the gain at a location is the largest amplitude near the mode over the median amplitude
  away from it (for a one-sided line at an axle box or bogie frame, over the (2 pi f)^2
  trend from below);
  it must reach ``resonance_gain``;
- the profile must peak near the mode: its largest value for 1 - far < rho < 1 + 2 far lies
  within ``near`` of rho = 1 (plus half a speed bin); a peak near two modes belongs to the
  closer one.

The crossing speed is v* = lambda f_m with f_m the mode's undamped natural frequency
(``frequency_hz``); the summary says so and gives the damped frequency where the mode has one.

Which modes: only those that move the line's sensors along their axes (``Mode.at_sensors`` for
z, ``Mode.at_lateral`` for y; a mode of the lateral plane leaves a vertical floor sensor on the
centre line at rest, so it cannot be what a vertical floor line passes through); a mode without
those views (or a channel of an axis the model has none for) is not filtered.

Which mode: a car-body mode whose predicted shape at the floor sensors (``Mode.at_sensors``) the
floor's operating deflection shape at the line, over the near-resonance speeds, rules out
(``ods``: MAC below 0.5) is not attributed: the peak goes to the nearest mode the shape does not
rule out (in-phase floor: bounce, not pitch, even where pitch is the nearer frequency), and the
summary names the mode ruled out. Without the floor's shape (fewer than two floor sensors, too
few windows, no shape dominant) the nearest mode is taken, as before, and the summary says the
shape was not checked.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from railtwin.analysis.config import DetectorConfig, place_of
from railtwin.analysis.detectors import Context, LineProfile, ModeLike, is_confirmed, support
from railtwin.analysis.findings import Candidate, Finding
from railtwin.analysis.lines import Line, column
from railtwin.analysis.ods import DeflectionShape, Verdict
from railtwin.units import mps_to_kmh

#: (gain, two-sided, windows near, v_min near (m/s), v_max near (m/s), peak frequency (Hz),
#: peak speed bin) of a profile at one mode.
_Gain = tuple[float, bool, int, float, float, float, int]

#: Support factor of a line that reached the mode without being seen above it.
ONE_SIDED = 0.8
#: Modes of one kind closer than this (relative) are one resonance (degenerate pairs).
_SAME_MODE = 0.02
#: A mode moves a sensor when the sensor's view of its shape (largest DOF amplitude 1) exceeds
#: this: the shapes are rounded to 1e-4, a decoupled plane reads exactly 0.
_MOVES = 1e-3


class ResonanceDetector:
    """Excitation lines crossing a mode with amplification."""

    def __init__(
        self,
        cfg: DetectorConfig,
        modes: Sequence[ModeLike],
        rolling_radius: float | None,
        trend_locations: frozenset[int] = frozenset(),
        channel_views: Mapping[int, tuple[int, str, str]] | None = None,
    ) -> None:
        self.cfg = cfg
        self.modes = _distinct_modes(modes)
        self.rolling_radius = rolling_radius
        self.trend_locations = trend_locations
        #: Channel number -> (location index, location, axis): which sensor view of a mode the
        #: channel reads.
        self.channel_views = dict(channel_views or {})

    @property
    def enabled(self) -> bool:
        """False without modes."""
        return bool(self.modes)

    def propose(self, ctx: Context) -> list[Candidate]:
        """One candidate per (line, mode) crossing with amplification."""
        if ctx.profiles is None:
            return []
        now_s = ctx.now_ns / 1e9
        return [
            cand
            for line in ctx.live_speed
            if is_confirmed(line, self.cfg) and support(line, ctx.min_windows, self.cfg, now_s) > 0
            for cand in self._line_candidates(ctx, line)
        ]

    def _line_candidates(self, ctx: Context, line: Line) -> list[Candidate]:
        hits = self._hits(ctx, line)
        shapes = {k: _shape_check(ctx, line, self.modes[k], found) for k, found in hits.items()}
        claimed, ruled_out = self._claims(hits, {k: v[1] for k, v in shapes.items()})
        out: list[Candidate] = []
        for k, found in hits.items():
            mine = [(loc, g) for loc, g in found if claimed.get((loc, g[6])) == k]
            if not mine:
                continue
            instead = sorted({j for loc, g in mine for j in ruled_out.get((loc, g[6]), [])})
            shape = (*shapes[k], [(self.modes[j], shapes[j][2]) for j in instead])
            cand = self._crossing(ctx, line, self.modes[k], mine, shape)
            if cand is not None:
                out.append(cand)
        return out

    def _hits(self, ctx: Context, line: Line) -> dict[int, list[tuple[int, _Gain]]]:
        """Mode index -> (location, gain) of every location whose profile peaks at that mode."""
        assert ctx.profiles is not None
        hits: dict[int, list[tuple[int, _Gain]]] = {}
        views = [self.channel_views[c] for c in line.channels if c in self.channel_views]
        for loc in line.locations:
            prof = ctx.profiles(loc, line.wavelength)
            if prof is None:
                continue
            sensors = [(name, axis) for i, name, axis in views if i == loc]
            for k, mode in enumerate(self.modes):
                if sensors and not any(_moves(mode, name, axis) for name, axis in sensors):
                    continue
                fm = float(mode.frequency_hz)
                got = self._gain(prof, line, fm, loc in self.trend_locations) if fm > 0 else None
                if got is not None and got[0] >= self.cfg.resonance_gain:
                    hits.setdefault(k, []).append((loc, got))
        return hits

    def _claims(
        self,
        hits: dict[int, list[tuple[int, _Gain]]],
        verdicts: Mapping[int, Verdict],
    ) -> tuple[dict[tuple[int, int], int], dict[tuple[int, int], list[int]]]:
        """Which mode each (location, peak bin) belongs to, and the modes the shape ruled out there.

        A peak near two modes belongs to the closer one of those the floor's shape does not rule out.
        """
        best: dict[tuple[int, int], tuple[float, int]] = {}  # (loc, peak bin) -> (distance, mode)
        ruled_out: dict[tuple[int, int], list[int]] = {}
        for k, found in hits.items():
            fm = float(self.modes[k].frequency_hz)
            for loc, got in found:
                if verdicts[k] == 'rules out':
                    ruled_out.setdefault((loc, got[6]), []).append(k)
                    continue
                dist = abs(got[5] / fm - 1.0)
                if (loc, got[6]) not in best or dist < best[(loc, got[6])][0]:
                    best[(loc, got[6])] = (dist, k)
        return {key: k for key, (_, k) in best.items()}, ruled_out

    def _crossing(
        self, ctx: Context, line: Line, mode: ModeLike, hits: list[tuple[int, _Gain]], shape: _ShapeNote
    ) -> Candidate | None:
        cfg = self.cfg
        fm = float(mode.frequency_hz)
        best_gain, two_sided, near_windows, v_lo, v_hi, f_peak, _ = max(
            (g for _, g in hits), key=lambda g: g[0]
        )
        if near_windows < ctx.min_windows:
            return None
        hit_locs = {loc for loc, _ in hits}
        loc_of = dict(
            zip(
                column(ctx.records, 'channel').astype(int),
                column(ctx.records, 'loc').astype(int),
                strict=True,
            )
        )
        channels = tuple(c for c in line.channels if loc_of.get(c) in hit_locs)
        strength = min(1.0, math.log(best_gain) / math.log(2.0 * cfg.resonance_gain))
        evidence = 0.5 + 0.5 * min(1.0, near_windows / (2.0 * ctx.min_windows))
        sup = min(1.0, 0.5 + 0.5 * strength) * evidence * (1.0 if two_sided else ONE_SIDED)
        v_star = line.wavelength * fm
        order = 2.0 * math.pi * self.rolling_radius / line.wavelength if self.rolling_radius else math.nan
        verb = 'crosses' if two_sided else 'reaches (not seen above it yet)'
        fd = float(getattr(mode, 'damped_frequency_hz', math.nan))
        damped = f', damped {fd:.2f} Hz' if math.isfinite(fd) and fd > 0 else ''
        summary = (
            f'resonance: the line f = v / {line.wavelength:.3f} m {verb} {mode.label} '
            f'({mode.kind}, undamped {fm:.2f} Hz{damped}) at {mps_to_kmh(v_star):.1f} km/h '
            f'(undamped crossing) with gain {best_gain:.1f} on {len(channels)} channel(s); '
            f'{_shape_clause(shape)}'
        )
        finding = Finding(
            kind='resonance',
            state='active',
            source=ctx.source,
            stamp_ns=ctx.now_ns,
            frequency=f_peak,
            wavelength=line.wavelength,
            order=order,
            speed_min=v_lo,
            speed_max=v_hi,
            channels=channels,
            confidence=sup,
            evidence_windows=near_windows,
            mode_kind=str(mode.kind),
            mode_frequency=fm,
            label=str(mode.label),
            summary=summary,
        )
        return Candidate(
            key=f'resonance:{mode.kind}:{fm:.3g}', finding=finding, support=sup, match_value=line.wavelength
        )

    def _gain(self, prof: LineProfile, line: Line, fm: float, f2_trend: bool) -> _Gain | None:
        """Gain of the profile at one mode, or None when the line does not peak there.

        At an axle box or a bogie frame a displacement excitation (out-of-round wheel, track
        geometry) gives an acceleration growing as (2 pi f)^2 without any resonance (the
        frame follows the wheel below its own modes); a line seen only below and at the mode
        (one-sided) is judged there on its gain over that trend (``f2_trend``).
        """
        cfg = self.cfg
        speeds, amp, counts, freqs = prof
        ok = np.isfinite(amp)
        if not ok.any():
            return None
        rho = freqs / fm  # the map cell's frequency: finer than the speed bin's v / lambda
        half_bin = (speeds[1] - speeds[0]) / 2 / line.wavelength / fm if speeds.size > 1 else 0.0
        near = ok & (np.abs(rho - 1.0) <= cfg.resonance_near + half_bin)
        below = ok & (rho <= 1.0 - cfg.resonance_far)
        above = ok & (rho >= 1.0 + cfg.resonance_far)
        if not (near.any() and below.any()):
            return None
        # The peak is looked for from the lower far limit up to twice as far above: a profile
        # still rising there (an axle box's (2 pi f)^2 growth) has no peak at the mode.
        local = ok & (rho > 1.0 - cfg.resonance_far) & (rho < 1.0 + 2.0 * cfg.resonance_far)
        peak = int(np.argmax(np.where(local, amp, -np.inf)))
        if not near[peak]:
            return None
        if f2_trend and not above.any():
            far = float(np.median(amp[below] * (freqs[peak] / freqs[below]) ** 2))
        else:
            far = float(np.median(amp[below | above]))
        if not far > 0:
            return None
        v_near = speeds[near]
        return (
            float(amp[peak]) / far,
            bool(above.any()),
            int(counts[near].sum()),
            float(v_near.min()),
            float(v_near.max()),
            float(freqs[peak]),
            peak,
        )


#: (the floor's deflection shape or None, its verdict on the mode, the MAC or None, the modes it
#: ruled out at the same peak with their MAC).
_ShapeNote = tuple[DeflectionShape | None, Verdict, float | None, list[tuple[ModeLike, float | None]]]


def _shape_check(
    ctx: Context, line: Line, mode: ModeLike, hits: list[tuple[int, _Gain]]
) -> tuple[DeflectionShape | None, Verdict, float | None]:
    """The floor's deflection shape over the mode's near speeds, and what it says of a car-body mode."""
    predicted: dict[str, float] = dict(getattr(mode, 'at_sensors', None) or {})
    floor = {loc: v for loc, v in predicted.items() if place_of(loc) == 'floor'}  # as the engine pools them
    if ctx.shapes is None or not str(mode.kind).startswith('carbody') or len(floor) < 2:  # noqa: PLR2004
        return None, 'not decisive', None
    v_lo = min(g[3] for _, g in hits)
    v_hi = max(g[4] for _, g in hits)
    shape = ctx.shapes.at(line.wavelength, v_lo, v_hi)
    if shape is None:
        return None, 'not decisive', None
    verdict, mac = shape.judge(floor)
    return shape, verdict, mac


def _shape_clause(note: _ShapeNote) -> str:
    shape, verdict, mac, instead = note
    if shape is None:
        return 'floor deflection shape not checked'
    described = f'floor deflection shape {shape.described}'
    said = f'{described} (MAC {mac:.2f}: {verdict})' if mac is not None else f'{described} (no MAC)'
    if instead:
        others = ', '.join(f'{m.label} (MAC {v:.2f})' for m, v in instead if v is not None)
        said += f'; it rules out {others}'
    return said


def _moves(mode: ModeLike, location: str, axis: str) -> bool:
    """Whether the mode moves the sensor at ``location`` along ``axis`` (True where it cannot tell)."""
    views = {'z': getattr(mode, 'at_sensors', None), 'y': getattr(mode, 'at_lateral', None)}
    view = views.get(axis)
    if not view or location not in view:
        return True
    return abs(float(view[location])) > _MOVES


def _distinct_modes(modes: Sequence[ModeLike]) -> tuple[ModeLike, ...]:
    """One mode per kind and frequency: degenerate pairs (one per bogie, ...) count once."""
    out: list[ModeLike] = []
    for m in sorted(modes, key=lambda m: float(m.frequency_hz)):
        same = any(
            o.kind == m.kind and abs(float(o.frequency_hz) / float(m.frequency_hz) - 1) <= _SAME_MODE
            for o in out
        )
        if not same:
            out.append(m)
    return tuple(out)
