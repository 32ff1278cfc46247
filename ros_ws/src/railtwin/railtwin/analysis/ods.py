"""Which mode a resonance shows: the operating deflection shape against the twin's mode shapes.

A speed line can cross two car-body modes of nearly the same frequency (an uncalibrated twin's
bounce and pitch may swap places); the frequency alone then names the wrong one. The floor
accelerometers tell them apart: car-body bounce moves floor/front, floor/mid and floor/rear in
phase with about one amplitude; pitch moves front against rear in antiphase with floor/mid near
its node.

Measurement, per source and band: the vertical floor channels are pooled per speed bin as their
spectral matrix G = sum X X^H (``crossspectra``). At a resonance, the bins whose speed lies in the
finding's near-resonance range give G at the line f = v / lambda. The operating deflection shape
(ODS) is G's principal eigenvector u: the frequency-domain-decomposition estimate of the shape
that carries the response (Brincker, Zhang and Andersen, Modal identification of output-only
systems using frequency domain decomposition, Smart Mater. Struct. 10, 2001); the share of G's
trace its eigenvalue carries (``dominance``) says whether one shape carries it at all.

Comparison: the modal assurance criterion MAC = |phi^T u|^2 / ((phi^T phi) (u^H u)) (Allemang and
Brown, 1982) between u and the mode's predicted shape phi at the same sensors (``Mode.at_sensors``:
the model's output rows applied to its real mode shape). 1: the same shape; 0: orthogonal
(bounce against pitch on a floor sensed at front, middle and rear).

What is not covered: modes of the bogies and wheelsets. At their sensors (bogie frames, axle
boxes) the response also carries the forcing itself (the wheel's own displacement input), so the
ODS there is not the mode's shape; only car-body modes are checked, on the floor sensors.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from railtwin.analysis.crossspectra import CrossSpectra
from railtwin.analysis.window import WindowResult
from railtwin.records import PlainRecord

#: MAC at which the shape confirms a mode (assumption): modal testing usually reads 0.8-0.9 and
#: above as the same shape (Allemang, The modal assurance criterion - twenty years of use and
#: abuse, Sound and Vibration, 2003); the lower end, for a shape estimated in operation from three
#: sensors.
MAC_CONFIRMS = 0.8
#: MAC below which the shape rules a mode out (assumption): less than half of the measured shape
#: is the mode's.
MAC_RULES_OUT = 0.5
#: Share of the pooled response the first shape must carry to be one shape (else noise or two
#: shapes at once, and the check says nothing).
MIN_DOMINANCE = 0.6
#: Fewest pooled window groups before the shape is evidence.
MIN_WINDOWS = 5

Verdict = str  # 'confirms', 'rules out', 'not decisive'


@dataclass(frozen=True)
class DeflectionShape(PlainRecord):
    """The operating deflection shape at a speed line, over some speeds.

    Attributes:
        locations: Sensor locations (vertical channels).
        amplitude: |u| per location, the largest 1 (1).
        phase_deg: Phase per location against the largest (deg, -180..180).
        dominance: Share of the pooled response the shape carries (1).
        windows: Pooled window groups.
    """

    locations: tuple[str, ...]
    amplitude: tuple[float, ...]
    phase_deg: tuple[float, ...]
    dominance: float
    windows: int

    def mac(self, predicted: Mapping[str, float]) -> float | None:
        """MAC against a real predicted shape over the shared locations; None with fewer than two."""
        shared = [i for i, loc in enumerate(self.locations) if loc in predicted]
        if len(shared) < 2:  # noqa: PLR2004  # a shape needs two points
            return None
        u = np.array([self.amplitude[i] * cmath.exp(1j * math.radians(self.phase_deg[i])) for i in shared])
        phi = np.array([predicted[self.locations[i]] for i in shared], dtype=np.float64)
        denom = float(phi @ phi) * float(np.real(np.vdot(u, u)))
        return float(abs(phi @ u) ** 2 / denom) if denom > 0 else None

    def judge(self, predicted: Mapping[str, float]) -> tuple[Verdict, float | None]:
        """Whether the shape confirms a mode's predicted shape, rules it out or says nothing."""
        mac = self.mac(predicted)
        if mac is None or self.dominance < MIN_DOMINANCE:
            return 'not decisive', mac
        if mac >= MAC_CONFIRMS:
            return 'confirms', mac
        if mac < MAC_RULES_OUT:
            return 'rules out', mac
        return 'not decisive', mac

    @property
    def described(self) -> str:
        """The shape in words: each location's amplitude and phase."""
        return ', '.join(
            f'{loc} {a:.2f} at {p:+.0f} deg'
            for loc, a, p in zip(self.locations, self.amplitude, self.phase_deg, strict=True)
        )


class DeflectionShapes:
    """Pooled spectral matrices of the car-body (floor) sensors of one source and band."""

    def __init__(self, locations: Sequence[str]) -> None:
        self._pool = CrossSpectra(locations)

    def clear(self) -> None:
        """Forget everything pooled (a restart of the source)."""
        self._pool.clear()

    def add(self, location: str, res: WindowResult) -> None:
        """Take the vertical channel of one window (locations off the car body are ignored)."""
        self._pool.add(location, res)

    def at(self, wavelength: float, speed_min: float, speed_max: float) -> DeflectionShape | None:
        """The ODS at the line f = v / wavelength for speeds in [speed_min, speed_max] (m/s)."""
        got = self._pool.at_line(wavelength, speed_min, speed_max)
        if got is None or got.windows < MIN_WINDOWS:
            return None
        values, vectors = np.linalg.eigh(got.matrix)  # ascending; G is Hermitian
        total = float(values.sum())
        if not total > 0:
            return None
        u = vectors[:, -1]
        top = int(np.argmax(np.abs(u)))
        u = u * np.exp(-1j * np.angle(u[top])) / abs(u[top])  # the largest: 1 at 0 deg
        return DeflectionShape(
            locations=self._pool.active,
            amplitude=tuple(round(float(a), 4) for a in np.abs(u)),
            phase_deg=tuple(round(math.degrees(float(p)), 1) + 0.0 for p in np.angle(u)),
            dominance=float(values[-1]) / total,
            windows=got.windows,
        )
