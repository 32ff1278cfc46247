"""The signature detectors, each a small class that turns lines into candidates.

Every detector gets a :class:`Context` (the evidence records of one source and band, the
lines found in them) and proposes :class:`~railtwin.analysis.findings.Candidate` records;
the :class:`~railtwin.analysis.detector_bank.DetectorBank` runs them and applies the hysteresis.

Only *live* lines are explained (``Context.live_speed`` / ``live_fixed``): a line that is a
by-product of another one is dropped first, namely a speed line made of a fixed line's
records (a fixed band seen at speed steps), a fixed line made of a speed line's records (a
speed line seen at steady speeds), a small scatter fragment beside a larger speed line, and,
while seen at one speed only, a speed line in the P2 band at the axle boxes (reported as a
fixed band until the speed changes).

Support of a candidate (what the hysteresis compares with the thresholds):
coverage x evidence, coverage 1 for a line seen at several speeds (v_max / v_min >=
min_speed_ratio) and ``single_speed_factor`` otherwise, evidence
0.5 + 0.5 min(1, windows / (2 min_windows)). The published confidence is the support times
the candidate's probability among the plausible explanations of the line.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import numpy.typing as npt

from railtwin.analysis.axlephase import AxlePhases, PhaseEvidence, weigh
from railtwin.analysis.candidates import Match, WavelengthCandidate, match_line, plausible, total_sigma
from railtwin.analysis.config import DetectorConfig
from railtwin.analysis.findings import Candidate, Finding, FindingKind
from railtwin.analysis.lines import Line, column, labels, shared_fraction
from railtwin.analysis.ods import DeflectionShapes
from railtwin.units import mps_to_kmh

#: Share of a line's records also in a confirmed line of the other kind above which the
#: line is taken as a by-product of that one (a fixed band seen at speed steps forms short
#: wavelength lines, a speed line seen at steady speeds forms short fixed lines).
_SHADOW = 0.5
#: Lines within this many line tolerances of each other may be fragments of one another.
_FRAGMENT = 3.0
#: ... when fewer than this share of the smaller line's (window, channel) pairs coexist.
_FRAGMENT_SHARE = 0.2


#: Per speed bin along a line: centre speed (m/s), amplitude (m/s^2, NaN: no data), windows,
#: centre frequency of the map cell used (Hz).
LineProfile = tuple[
    npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.int64], npt.NDArray[np.float64]
]
#: (location index, wavelength m) -> the run-long profile along f = v / wavelength, or None.
Profiles = Callable[[int, float], LineProfile | None]


class ModeLike(Protocol):
    """A natural mode of the twin, as the modal analysis gives it."""

    @property
    def frequency_hz(self) -> float:
        """Natural frequency (Hz)."""

    @property
    def kind(self) -> str:
        """Modal vocabulary, e.g. ``carbody_bounce``."""

    @property
    def label(self) -> str:
        """Human-readable name."""


@dataclass(frozen=True)
class Context:
    """What the detectors see at one evaluation of one source and band.

    Attributes:
        source: ``measured`` or ``sim``.
        band: Name of the analysis band.
        now_ns: Time of the newest evidence (ns).
        records: Evidence records (see ``lines.FIELDS``).
        speed_lines: Lines of constant wavelength.
        fixed_lines: Lines of constant frequency.
        min_windows: Windows a finding needs (the band's ``min_evidence_windows``).
        rolling_radius: Rolling radius (m), or None.
        speed_labels: Per record, the index of its speed line or -1.
        fixed_labels: Per record, the index of its fixed line or -1.
        live_speed: Speed lines that are not by-products of other lines.
        live_fixed: Fixed lines that are not by-products of other lines.
        profiles: The run-long amplitude along a speed line per location, or None.
        phases: The pooled axle-box phases of the source and band, or None.
        shapes: The pooled floor spectral matrices of the source and band (the operating
            deflection shape of a resonance), or None.
    """

    source: str
    band: str
    now_ns: int
    records: npt.NDArray[np.float64]
    speed_lines: list[Line]
    fixed_lines: list[Line]
    min_windows: int
    rolling_radius: float | None
    speed_labels: npt.NDArray[np.intp] = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    fixed_labels: npt.NDArray[np.intp] = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    live_speed: list[Line] = field(default_factory=list)
    live_fixed: list[Line] = field(default_factory=list)
    profiles: Profiles | None = None
    phases: AxlePhases | None = None
    shapes: DeflectionShapes | None = None

    def options(
        self, line: Line, candidates: list[WavelengthCandidate], cfg: DetectorConfig
    ) -> tuple[list[Match], PhaseEvidence | None]:
        """The plausible candidates of a speed line, and the axle-box phase evidence used.

        Where a wheel order and a track spacing both fit the wavelength, the axle-box phases
        (``axlephase``) weigh the track candidates; otherwise the wavelength decides alone.
        """
        matches = match_line(line, candidates, cfg)
        kinds = {m.candidate.kind for m in matches}
        evidence = None
        if self.phases is not None and 'periodic_track' in kinds and len(kinds) > 1:
            evidence = self.phases.evidence(line.wavelength, total_sigma(line, cfg))
        return plausible(weigh(matches, evidence), cfg), evidence

    @classmethod
    def build(
        cls,
        *,
        source: str,
        band: str,
        now_ns: int,
        records: npt.NDArray[np.float64],
        speed_lines: list[Line],
        fixed_lines: list[Line],
        min_windows: int,
        rolling_radius: float | None,
        cfg: DetectorConfig,
        profiles: Profiles | None = None,
        phases: AxlePhases | None = None,
        shapes: DeflectionShapes | None = None,
    ) -> Context:
        """A context with the line labels and the live lines worked out once."""
        n = records.shape[0]
        ctx = cls(
            source=source,
            band=band,
            now_ns=now_ns,
            records=records,
            speed_lines=speed_lines,
            fixed_lines=fixed_lines,
            min_windows=min_windows,
            rolling_radius=rolling_radius,
            speed_labels=labels(speed_lines, n),
            fixed_labels=labels(fixed_lines, n),
            profiles=profiles,
            phases=phases,
            shapes=shapes,
        )
        ctx.live_speed.extend(_live_speed_lines(ctx, cfg))
        ctx.live_fixed.extend(_live_fixed_lines(ctx, cfg))
        return ctx


def is_confirmed(line: Line, cfg: DetectorConfig) -> bool:
    """True when the line was seen at several speeds."""
    return line.speed_ratio >= cfg.min_speed_ratio


def support(line: Line, min_windows: int, cfg: DetectorConfig, now_s: float) -> float:
    """Support of a line (0..1); 0 when it has had no evidence for ``stale_s``."""
    if now_s - line.last_t > cfg.stale_s:
        return 0.0
    coverage = 1.0 if is_confirmed(line, cfg) else cfg.single_speed_factor
    evidence = 0.5 + 0.5 * min(1.0, line.windows / (2.0 * min_windows))
    return coverage * evidence


def in_fixed_band(line: Line, cfg: DetectorConfig, min_windows: int) -> bool:
    """True for a line inside the P2 band with axle-box evidence."""
    lo, hi = cfg.fixed_band
    return lo <= line.frequency <= hi and line.axle_windows >= min_windows


def _live_speed_lines(ctx: Context, cfg: DetectorConfig) -> list[Line]:
    """Speed lines that are not by-products of another line.

    A speed line is dropped when most of its records belong to a fixed line seen at several
    speeds; when it is a fragment of a neighbouring speed line (:func:`_fragment_of`); and,
    while it is seen at one speed only, when it lies in the P2 band with axle-box evidence
    (at one speed a speed line and a fixed line cannot be told apart, and there the
    speed-independent P2 band is the usual cause; the fixed-band detector reports it, saying
    that speed-independence is not yet shown).
    """
    fixed = [j for j, f in enumerate(ctx.fixed_lines) if is_confirmed(f, cfg)]
    out = []
    for s in ctx.speed_lines:
        if any(shared_fraction(s, ctx.fixed_labels, j) > _SHADOW for j in fixed):
            continue
        if not is_confirmed(s, cfg) and in_fixed_band(s, cfg, ctx.min_windows):
            continue
        if any(_fragment_of(s, other, ctx.records, cfg) for other in ctx.speed_lines if other is not s):
            continue
        out.append(s)
    return out


def _fragment_of(line: Line, other: Line, records: npt.NDArray[np.float64], cfg: DetectorConfig) -> bool:
    """True when ``line`` is a fragment of the larger, nearby line ``other``.

    Low-SNR estimates of one peak scatter by a few per cent and can form a small line of
    their own next to the main one. Two true lines that close are never resolved as two
    peaks of one channel in one window; so when the smaller line's (window, channel) pairs
    almost never also hold a record of the other, its records are other estimates of the
    same peak.
    """
    if other.windows <= line.windows:
        return False
    if abs(math.log(line.wavelength / other.wavelength)) > _FRAGMENT * cfg.line_tolerance:
        return False
    mine = _window_channel_keys(records[line.members])
    theirs = _window_channel_keys(records[other.members])
    return float(np.isin(mine, theirs).mean()) < _FRAGMENT_SHARE


def _window_channel_keys(sub: npt.NDArray[np.float64]) -> npt.NDArray[np.int64]:
    """One integer per (window end time to 0.1 ms, channel) of the records."""
    t = np.round(column(sub, 't') * 1e4).astype(np.int64)
    return t * 1000 + column(sub, 'channel').astype(np.int64)


def _live_fixed_lines(ctx: Context, cfg: DetectorConfig) -> list[Line]:
    """Fixed lines that are not by-products of a confirmed speed line."""
    moving = [j for j, s in enumerate(ctx.speed_lines) if is_confirmed(s, cfg)]
    return [
        f
        for f in ctx.fixed_lines
        if not any(shared_fraction(f, ctx.speed_labels, j) > _SHADOW for j in moving)
    ]


def _kmh(v: float) -> str:
    return f'{mps_to_kmh(v):.0f}' if math.isfinite(v) else '?'


class WavelengthDetector:
    """Wheel-order or track-spacing lines: the frequency moves with speed at constant lambda.

    One class serves wheel_eccentricity, wheel_polygon and periodic_track: they differ only
    in the candidates they accept; all three see the competing candidates, so a line that
    fits both a wheel order and a track spacing is reported undecided by both.
    """

    def __init__(
        self, kinds: Sequence[FindingKind], candidates: list[WavelengthCandidate], cfg: DetectorConfig
    ) -> None:
        self.kinds = tuple(kinds)
        self.candidates = candidates
        self.cfg = cfg

    @property
    def enabled(self) -> bool:
        """False when no candidate of the detector's kinds exists (no radius or no spacing)."""
        return any(c.kind in self.kinds for c in self.candidates)

    def propose(self, ctx: Context) -> list[Candidate]:
        """Candidates of this detector's kinds."""
        out: dict[str, Candidate] = {}
        now_s = ctx.now_ns / 1e9
        for line in ctx.live_speed:
            sup = support(line, ctx.min_windows, self.cfg, now_s)
            if sup <= 0 or line.windows < ctx.min_windows:
                continue
            options, evidence = ctx.options(line, self.candidates, self.cfg)
            total = sum(m.probability for m in options)
            for m in options:
                if m.candidate.kind not in self.kinds:
                    continue
                cand = self._candidate(ctx, line, m, options, sup, m.probability / total, evidence)
                key = f'{m.candidate.kind}:{m.candidate.label}'
                if key not in out or out[key].support < cand.support:
                    out[key] = cand
        return list(out.values())

    def _candidate(  # noqa: PLR0917  # private helper, all seven are needed
        self,
        ctx: Context,
        line: Line,
        m: Match,
        options: list[Match],
        sup: float,
        share: float,
        evidence: PhaseEvidence | None,
    ) -> Candidate:
        c = m.candidate
        rivals = [o for o in options if o.candidate != c]
        order = c.order
        if ctx.rolling_radius and not math.isfinite(order):
            order = 2.0 * math.pi * ctx.rolling_radius / line.wavelength
        verdict = (
            'undecided against ' + ', '.join(f'{o.candidate.kind} {o.candidate.label}' for o in rivals)
            if rivals
            else 'the wavelength and the axle-box phases rule out the rest'
            if evidence is not None
            else 'no other candidate fits'
        )
        what = {
            'wheel_eccentricity': 'first wheel order dominant',
            'wheel_polygon': f'wheel polygon of order {c.order:g}',
            'periodic_track': f'periodic track excitation, {c.label}',
        }[c.kind]
        speeds = 'at several speeds' if is_confirmed(line, self.cfg) else 'at one speed so far'
        summary = (
            f'{what}: f = v / {line.wavelength:.3f} m (expected {c.wavelength:.3f} m, z = {m.z:.1f}) '
            f'{speeds}, {line.freq_min:.2f}-{line.freq_max:.2f} Hz at {_kmh(line.speed_min)}-'
            f'{_kmh(line.speed_max)} km/h on {len(line.channels)} channel(s); {verdict}'
        )
        if evidence is not None:
            summary += f'; {evidence.summary}'
        finding = Finding(
            kind=c.kind,
            state='active',
            source=ctx.source,
            stamp_ns=ctx.now_ns,
            frequency=line.frequency,
            wavelength=line.wavelength,
            order=order if c.kind != 'periodic_track' else math.nan,
            speed_min=line.speed_min,
            speed_max=line.speed_max,
            channels=line.channels,
            confidence=sup * share,
            evidence_windows=line.windows,
            label=c.label,
            summary=summary,
        )
        return Candidate(key=f'{c.kind}:{c.label}', finding=finding, support=sup)


class FixedBandDetector:
    """A speed-independent peak at the axle boxes in the P2 band (frequency stays put)."""

    kind: FindingKind = 'fixed_band'

    def __init__(self, cfg: DetectorConfig, axle_channels: frozenset[int]) -> None:
        self.cfg = cfg
        self.axle_channels = axle_channels

    def propose(self, ctx: Context) -> list[Candidate]:
        """One candidate per band of fixed lines inside the P2 band with axle-box evidence.

        Fixed lines closer than ``fixed_merge`` (relative) to their neighbour form one band: a
        broad, damped resonance hump driven by random excitation shows its peak at wandering
        frequencies inside it (the P2 mode of seed 001's preset has a damping ratio of 0.24,
        a half-power bandwidth of half its frequency).
        """
        lo, hi = self.cfg.fixed_band
        now_s = ctx.now_ns / 1e9
        found: list[tuple[float, float, Line]] = []
        for line in ctx.live_fixed:
            f = float(np.median(column(ctx.records[line.members], 'freq')))
            if not lo <= f <= hi or line.axle_windows < ctx.min_windows:
                continue
            sup = support(line, ctx.min_windows, self.cfg, now_s)
            if sup > 0:
                found.append((f, sup, line))
        found.sort(key=lambda item: item[0])
        groups: list[list[tuple[float, float, Line]]] = []
        for item in found:
            if groups and item[0] <= groups[-1][-1][0] * (1.0 + self.cfg.fixed_merge):  # chained
                groups[-1].append(item)
            else:
                groups.append([item])
        return [self._candidate(ctx, group) for group in groups]

    def _candidate(self, ctx: Context, group: list[tuple[float, float, Line]]) -> Candidate:
        f = max(group, key=lambda item: (item[2].axle_windows, item[2].amp_max))[0]
        sup = max(item[1] for item in group)
        chans = tuple(sorted({c for _, _, ln in group for c in ln.channels if c in self.axle_channels}))
        v_lo = min(ln.speed_min for _, _, ln in group)
        v_hi = max(ln.speed_max for _, _, ln in group)
        f_lo, f_hi = group[0][0], group[-1][0]
        confirmed = any(is_confirmed(ln, self.cfg) for _, _, ln in group)
        if confirmed:
            state = f'stays put from {_kmh(v_lo)} to {_kmh(v_hi)} km/h'
        elif math.isfinite(v_lo):
            state = 'speed constant so far: not yet shown speed-independent'
        else:
            state = 'no odometry: speed-independence cannot be shown'

        spread = f' (peaks {f_lo:.1f}-{f_hi:.1f} Hz)' if f_hi > f_lo else ''
        finding = Finding(
            kind='fixed_band',
            state='active',
            source=ctx.source,
            stamp_ns=ctx.now_ns,
            frequency=f,
            wavelength=math.nan,
            order=math.nan,
            speed_min=v_lo,
            speed_max=v_hi,
            channels=chans,
            confidence=sup,
            evidence_windows=max(ln.axle_windows for _, _, ln in group),
            label=f'{f:.1f} Hz',
            summary=(
                f'fixed band at {f:.2f} Hz{spread} on {len(chans)} axle-box channel(s) (P2 band): {state}'
            ),
        )
        return Candidate(key='band', finding=finding, support=sup, match_value=f)
