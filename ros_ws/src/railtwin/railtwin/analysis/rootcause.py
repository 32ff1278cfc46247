"""The ranked root cause of the dominant speed line: wheel or track, or undecided.

What separates the candidates, in order of weight:

1. how the peak moves with speed: a wheel order and a track spacing both give f = v / lambda;
   a fixed band does not (it is not a root-cause candidate here);
2. whether lambda stays constant across speeds, and its value: the slope of f over v gives
   lambda with a standard error; compared with 2 pi r / n and with S / k (``candidates.py``);
3. where a wheel order and a track spacing both fit the wavelength: the phases between the
   axle boxes at the line (``axlephase``: a track feature reaches the axles with the wheelbase
   and bogie-distance delays, a wheel's eccentricity has its own phase);
4. which channels carry it: reported (axle boxes, bogie, floor), but not used to decide,
   because a wheel defect and a track feature both enter at the wheel-rail contact.

When two candidates cannot be separated (the likelihood of the second is at least
``undecided_ratio`` times the first's) the verdict is ``undecided`` with both named.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from railtwin.analysis.axlephase import PhaseEvidence
from railtwin.analysis.candidates import WavelengthCandidate, total_sigma
from railtwin.analysis.config import DetectorConfig
from railtwin.analysis.detectors import Context, is_confirmed, support


@dataclass(frozen=True)
class RankedCause:
    """One candidate of the root cause.

    Attributes:
        kind: Finding kind of the candidate.
        label: Candidate label, e.g. ``order 1``.
        expected_wavelength: Its wavelength (m).
        z: Normalised distance from the measured wavelength (1).
        confidence: Support of the line times the candidate's probability (0..1).
    """

    kind: str
    label: str
    expected_wavelength: float
    z: float
    confidence: float


@dataclass(frozen=True)
class RootCause:
    """Verdict on the dominant speed line of one source.

    Attributes:
        source: ``measured`` or ``sim``.
        verdict: The winning kind, ``undecided`` or ``unexplained``.
        ranked: Plausible candidates, most probable first.
        wavelength: Measured wavelength (m).
        wavelength_sigma: Its total standard uncertainty (m), systematic included.
        speed_min: Lowest speed of the line (m/s).
        speed_max: Highest speed of the line (m/s).
        several_speeds: True when the line was seen at several speeds.
        windows: Analysis windows of the line.
        channels: Channels carrying it.
        summary: One sentence.
        axle_phase: The axle-box phase evidence weighed in, or None.
    """

    source: str
    verdict: str
    ranked: tuple[RankedCause, ...]
    wavelength: float
    wavelength_sigma: float
    speed_min: float
    speed_max: float
    several_speeds: bool
    windows: int
    channels: tuple[int, ...]
    summary: str
    axle_phase: PhaseEvidence | None = None

    def as_dict(self) -> dict[str, object]:
        """Plain record for JSON."""
        return {
            'source': self.source,
            'verdict': self.verdict,
            'ranked': [vars(r) for r in self.ranked],
            'wavelength_m': self.wavelength,
            'wavelength_sigma_m': self.wavelength_sigma,
            'speed_min_mps': self.speed_min,
            'speed_max_mps': self.speed_max,
            'several_speeds': self.several_speeds,
            'windows': self.windows,
            'channels': list(self.channels),
            'summary': self.summary,
            'axle_phase': None if self.axle_phase is None else self.axle_phase.as_dict(),
        }


def rank_root_cause(
    ctx: Context,
    candidates: list[WavelengthCandidate],
    cfg: DetectorConfig,
    channel_places: Mapping[int, str],
) -> RootCause | None:
    """Root cause of the dominant live speed line of ``ctx``; None without such a line.

    Args:
        ctx: Lines of one source and band.
        candidates: Wheel and track candidates.
        cfg: Detector thresholds.
        channel_places: Channel -> ``axle box``, ``bogie`` or ``floor`` (for the summary).
    """
    now_s = ctx.now_ns / 1e9
    lines = [
        s
        for s in ctx.live_speed
        if s.windows >= ctx.min_windows and support(s, ctx.min_windows, cfg, now_s) > 0
    ]
    if not lines:
        return None
    line = max(lines, key=lambda s: (is_confirmed(s, cfg), s.windows, s.amp_max))
    sup = support(line, ctx.min_windows, cfg, now_s)
    options, evidence = ctx.options(line, candidates, cfg)
    total = sum(m.probability for m in options) or 1.0
    ranked = tuple(
        RankedCause(
            m.candidate.kind, m.candidate.label, m.candidate.wavelength, m.z, sup * m.probability / total
        )
        for m in options
    )
    sigma = total_sigma(line, cfg)
    places = sorted({channel_places.get(c, 'other') for c in line.channels})
    where = f'on {len(line.channels)} channel(s) ({", ".join(places)})'
    lam = f'lambda = {line.wavelength:.3f} +- {sigma:.3f} m'
    if not ranked:
        verdict = 'unexplained'
        summary = f'speed line {lam} {where} fits no wheel order and no track spacing'
    elif len(ranked) == 1:
        verdict = ranked[0].kind
        alone = (
            'the wavelength and the axle-box phases rule out the rest'
            if evidence is not None
            else 'no other candidate fits'
        )
        summary = f'{ranked[0].kind} ({ranked[0].label}): {lam} {where}; {alone}'
    else:
        verdict = 'undecided'
        names = ' or '.join(f'{r.kind} {r.label} ({r.expected_wavelength:.3f} m)' for r in ranked)
        summary = f'undecided: {lam} {where} fits {names}; a more precise speed or more speeds are needed'
    if evidence is not None:
        summary += f'; {evidence.summary}'
    if not is_confirmed(line, cfg):
        summary += ' (seen at one speed only)'
    return RootCause(
        source=ctx.source,
        verdict=verdict,
        ranked=ranked,
        wavelength=line.wavelength,
        wavelength_sigma=sigma if math.isfinite(sigma) else math.nan,
        speed_min=line.speed_min,
        speed_max=line.speed_max,
        several_speeds=is_confirmed(line, cfg),
        windows=line.windows,
        channels=line.channels,
        summary=summary,
        axle_phase=evidence,
    )
