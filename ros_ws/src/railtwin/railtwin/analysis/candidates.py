"""What a speed line can be: wheel orders and track spacings, and how well each fits.

A speed line of wavelength lambda (m, with standard error sigma) is compared with

- wheel orders n = 1..N: lambda_n = 2 pi r / n (r the rolling radius, m);
- track spacings S with harmonics k = 1..K: lambda = S / k (m).

The distance of a candidate is z = |lambda - lambda_c| / s with
s^2 = sigma^2 + (e lambda)^2, e the relative systematic uncertainty of a wavelength
(speed calibration, rolling radius). A candidate is consistent when z <= z_max; the
consistent candidates share a probability in proportion to exp(-z^2 / 2). With the seed-000
numbers (ribs 1.6 m, rolling circumference 2 pi 0.263 = 1.652 m, 3.3 % apart) the two are
separated only when s is well below 1.1 % of lambda, i.e. when the speed is known to
better than about 1 %; otherwise the root cause is reported undecided.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from railtwin.analysis.config import DetectorConfig
from railtwin.analysis.findings import FindingKind
from railtwin.analysis.lines import Line


@dataclass(frozen=True)
class WavelengthCandidate:
    """An explanation of a speed line.

    Attributes:
        kind: Finding kind (wheel_eccentricity, wheel_polygon or periodic_track).
        label: e.g. ``order 1`` or ``ribs (1.6 m)`` or ``sleepers (0.65 m) harmonic 2``.
        wavelength: Expected wavelength (m).
        order: Wheel order n (1); NaN for a track spacing.
    """

    kind: FindingKind
    label: str
    wavelength: float
    order: float


@dataclass(frozen=True)
class Match:
    """A candidate against a line.

    Attributes:
        candidate: The candidate.
        z: Normalised distance (1).
        relative_difference: (lambda - lambda_c) / lambda_c (1).
        probability: Share among the consistent candidates (0..1).
    """

    candidate: WavelengthCandidate
    z: float
    relative_difference: float
    probability: float


def wavelength_candidates(
    rolling_radius: float | None, spacings: Mapping[str, float], cfg: DetectorConfig
) -> list[WavelengthCandidate]:
    """All wheel-order and track-spacing candidates of a configuration."""
    out: list[WavelengthCandidate] = []
    if rolling_radius is not None and rolling_radius > 0:
        circumference = 2.0 * math.pi * rolling_radius
        for n in range(1, cfg.max_wheel_order + 1):
            kind: FindingKind = 'wheel_eccentricity' if n == 1 else 'wheel_polygon'
            out.append(WavelengthCandidate(kind, f'order {n}', circumference / n, float(n)))
    for name, spacing in spacings.items():
        for k in range(1, cfg.max_track_harmonic + 1):
            label = f'{name} ({spacing:g} m)' + (f' harmonic {k}' if k > 1 else '')
            out.append(WavelengthCandidate('periodic_track', label, spacing / k, math.nan))
    return out


def total_sigma(line: Line, cfg: DetectorConfig) -> float:
    """Standard uncertainty of the line's wavelength: statistical and systematic (m)."""
    stat = line.wavelength_sigma if math.isfinite(line.wavelength_sigma) else 0.0
    return math.hypot(stat, cfg.wavelength_systematic * line.wavelength)


def match_line(line: Line, candidates: list[WavelengthCandidate], cfg: DetectorConfig) -> list[Match]:
    """Consistent candidates of a speed line, most probable first."""
    if not (math.isfinite(line.wavelength) and line.wavelength > 0):
        return []
    sigma = total_sigma(line, cfg)
    if sigma <= 0:
        return []
    scored: list[tuple[float, float, WavelengthCandidate]] = []
    for cand in candidates:
        rel = line.wavelength / cand.wavelength - 1.0
        z = abs(line.wavelength - cand.wavelength) / sigma
        if z <= cfg.max_z and abs(rel) <= cfg.line_tolerance * 2.5:
            scored.append((z, rel, cand))
    if not scored:
        return []
    weights = [math.exp(-0.5 * z * z) for z, _, _ in scored]
    total = sum(weights)
    matches = [Match(cand, z, rel, w / total) for (z, rel, cand), w in zip(scored, weights, strict=True)]
    return sorted(matches, key=lambda m: -m.probability)


def plausible(matches: list[Match], cfg: DetectorConfig) -> list[Match]:
    """The matches that cannot be ruled out against the best one (likelihood ratio)."""
    if not matches:
        return []
    best = matches[0].probability
    return [m for m in matches if m.probability >= cfg.undecided_ratio * best]
