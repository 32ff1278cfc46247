"""Wheel or track: the phase between the axle boxes at a speed line.

A wheel order and a track spacing of nearly the same wavelength give the same speed line
(f = v / lambda); within each other's uncertainty (seed 000: the 1.6 m ribs and the 1.652 m
rolling circumference) the wavelength cannot tell them apart. The phase between the axles can:

- a periodic track feature of wavenumber k = 2 pi / lambda reaches each axle at its own place
  x_a along the car (forward of the car centre): the input of axle a is A cos(k (s + x_a)), s
  the distance run. Between two axles the phase is k (x_a - x_b) at every speed: the
  wheelbase and bogie-distance delays (x_a - x_b) / v at the line's frequency;
- a wheel's eccentricity turns with its own wheel: the phase between two axles is set by how
  the wheels sit on their axles and has no relation to x_a - x_b (all phases equally likely).

The axle box follows its own wheel: the twins' frequency response puts the vertical axle-box
phase of a track feature within 8 deg of k (x_a - x_ref) for the suspended monorail (10-40
km/h), 12 deg for the straddle monorail (20-60 km/h) and 0.1 deg for the slab-track train
(200-400 km/h), and within 15.4 deg with their secondary stiffness and damping each 30 % off
(tests/railtwin/analysis/test_axlephase.py checks it on the presets). So the prediction is the
geometry alone, with ``MODEL_SIGMA_DEG`` as the allowance for the dynamics; a vehicle whose
axle boxes depart further from their wheels (a soft primary suspension near its bogie modes)
would need the twin's own prediction instead, which this module does not make.

Measurement, per source and band: the windows of the vertical axle-box channels that end at
the same instant are pooled per speed bin (``crossspectra``); against a reference axle box that
gives the Welch cross-spectra S_a = sum over segments of X_a conj(X_ref), with the auto-spectra
beside them. For a line of
wavelength lambda, each bin contributes its spectral line nearest f = v / lambda; the pooled
S_a gives the measured phase phi_a = arg S_a, the coherence g^2 = |S_a|^2 / (S_aa S_rr) and
the standard deviation sqrt((1 - g^2) / (2 n g^2)) of the phase (Bendat and Piersol, Random
Data, 4th ed., eq. 9.52), n the independent averages: the analysed seconds over the segment
length (windows overlap; counting every segment of every window would count a sample many times).

Evidence: the Bayes factor of the track hypothesis against the wheel hypothesis. Under the
track hypothesis each axle's residual d_a = phi_a - k (x_a - x_ref) (wrapped) follows a von
Mises law of concentration kappa_a = 1 / sigma_a^2, sigma_a^2 the phase variance plus the model
allowance; under the wheel hypothesis each phase is uniform, density 1 / (2 pi). Per axle the
ratio is exp(kappa (cos d - 1)) / I0e(kappa) (I0e the scaled Bessel function). The wavelength's
uncertainty is a scale error common to every axle (the speed's calibration: the same delay
error for all), so it is integrated over once instead of widening each axle's sigma. The axles'
residuals are otherwise treated as independent (the reference's noise is shared: a mild
overstatement).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt
import scipy.special

from railtwin.analysis.candidates import Match
from railtwin.analysis.crossspectra import CrossSpectra
from railtwin.analysis.window import WindowResult
from railtwin.records import PlainRecord

#: Allowance (deg, one standard deviation) for the axle box not following its own wheel
#: exactly: the largest departure of the twins' axle-box phase from the geometry, their
#: suspension 30 % off included, is 15.4 deg, 1.23 allowances (see the module docstring).
MODEL_SIGMA_DEG = 12.5
#: Fewest pooled windows of all axle boxes before the phases are evidence.
MIN_WINDOWS = 5
#: Lowest coherence of an axle box with the reference at the line for its phase to count.
MIN_COHERENCE = 0.5
#: The log Bayes factor is bounded: beyond this the evidence is decisive either way.
MAX_LOG_FACTOR = 50.0
#: Nodes of the quadrature over the wavelength's scale error.
_QUADRATURE = 41


@dataclass(frozen=True)
class AxlePhase(PlainRecord):
    """The phase of one axle box against the reference axle box at a speed line.

    Attributes:
        location: Axle-box location.
        reference: Reference axle-box location.
        offset_m: x_location - x_reference (m, forward positive).
        measured_deg: Measured phase (deg, -180..180).
        sigma_deg: Its standard deviation (deg).
        coherence: Magnitude-squared coherence with the reference (1).
        track_deg: The phase a track feature of the line's wavelength gives (deg).
        residual_deg: measured - track, wrapped (deg).
    """

    location: str
    reference: str
    offset_m: float
    measured_deg: float
    sigma_deg: float
    coherence: float
    track_deg: float
    residual_deg: float


@dataclass(frozen=True)
class PhaseEvidence(PlainRecord):
    """What the axle-box phases say about a speed line: track feature or wheel.

    Attributes:
        wavelength: The line's wavelength (m).
        windows: Pooled window groups.
        phases: Per axle box with a coherent phase.
        log_factor: Natural log of p(phases | track feature) / p(phases | wheel).
    """

    wavelength: float
    windows: int
    phases: tuple[AxlePhase, ...]
    log_factor: float

    def as_dict(self) -> dict[str, object]:
        """Plain record for JSON, with the summary."""
        return {
            'wavelength_m': self.wavelength,
            'windows': self.windows,
            'phases': [p.as_dict() for p in self.phases],
            'log_factor': self.log_factor,
            'summary': self.summary,
        }

    @property
    def summary(self) -> str:
        """One clause for a finding or root cause."""
        each = ', '.join(
            f'{p.location} {p.measured_deg:.0f} +- {p.sigma_deg:.0f} deg (a track feature: {p.track_deg:.0f})'
            for p in self.phases
        )
        if self.log_factor > math.log(10.0):
            says = 'as a track feature would give'
        elif self.log_factor < -math.log(10.0):
            says = 'not what a track feature would give'
        else:
            says = 'not decisive'
        return f'axle-box phases against {self.phases[0].reference}: {each}: {says}'


@dataclass
class AxlePhases:
    """Pooled axle-box cross-spectra of one source and band (bounded: one entry per speed bin).

    Args:
        positions: Axle-box location -> x of its axle (m, forward of the car centre); the first
            in sorted order of those the stream carries is the reference.
        seconds_per_window: Data seconds each window adds (the band's update interval).
        segment_s: Welch segment length of the band (s).
    """

    positions: Mapping[str, float]
    seconds_per_window: float
    segment_s: float
    _pool: CrossSpectra = field(init=False)

    def __post_init__(self) -> None:
        """The reference and empty pools."""
        self._pool = CrossSpectra(sorted(self.positions))

    @property
    def usable(self) -> bool:
        """True with two axle boxes or more (one phase at least)."""
        return self._pool.usable

    def clear(self) -> None:
        """Forget everything pooled (a restart of the source)."""
        self._pool.clear()

    def add(self, location: str, res: WindowResult) -> None:
        """Take the vertical channel of one axle-box window (other locations are ignored)."""
        self._pool.add(location, res)

    def evidence(self, wavelength: float, wavelength_sigma: float) -> PhaseEvidence | None:
        """The axle-box phases at the line f = v / wavelength, or None without enough data."""
        got = self._pool.at_line(wavelength)
        if got is None or got.windows < MIN_WINDOWS:
            return None
        cross = got.matrix[:, 0]  # X_a conj(X_ref)
        auto = np.real(np.diag(got.matrix))
        return self._judge(cross, auto, got.windows, wavelength=wavelength, wavelength_sigma=wavelength_sigma)

    def _judge(
        self,
        cross: npt.NDArray[np.complex128],
        auto: npt.NDArray[np.float64],
        windows: int,
        *,
        wavelength: float,
        wavelength_sigma: float,
    ) -> PhaseEvidence | None:
        """Phases, their uncertainties and the Bayes factor of the pooled line (module docstring)."""
        order, positions = self._pool.active, self.positions
        averages = max(1.0, windows * self.seconds_per_window / self.segment_s)
        k = 2.0 * math.pi / wavelength
        ref = order[0]
        phases: list[AxlePhase] = []
        measured, offsets, kappas = [], [], []
        for a in range(1, len(order)):
            denom = auto[a] * auto[0]
            g2 = float(abs(cross[a]) ** 2 / denom) if denom > 0 else 0.0
            if g2 < MIN_COHERENCE:
                continue
            offset = positions[order[a]] - positions[ref]
            phi = float(np.angle(cross[a]))
            sigma_phi = math.sqrt((1.0 - min(g2, 1.0)) / (2.0 * averages * g2))
            measured.append(phi)
            offsets.append(offset)
            kappas.append(1.0 / (sigma_phi**2 + math.radians(MODEL_SIGMA_DEG) ** 2))
            track = _wrap(k * offset)
            phases.append(
                AxlePhase(
                    order[a],
                    ref,
                    offset,
                    math.degrees(phi),
                    math.degrees(sigma_phi),
                    g2,
                    math.degrees(track),
                    math.degrees(_wrap(phi - track)),
                )
            )
        if not phases:
            return None
        rel = wavelength_sigma / wavelength if math.isfinite(wavelength_sigma) else 0.0
        log_factor = _log_factor(np.array(measured), k * np.array(offsets), np.array(kappas), rel)
        bounded = max(-MAX_LOG_FACTOR, min(MAX_LOG_FACTOR, log_factor))
        return PhaseEvidence(wavelength, windows, tuple(phases), bounded)


def _log_factor(
    phi: npt.NDArray[np.float64],
    track: npt.NDArray[np.float64],
    kappa: npt.NDArray[np.float64],
    rel_sigma: float,
) -> float:
    """The natural log of p(phi | track) / p(phi | wheel), the wavelength's scale error integrated out.

    The wavelength's uncertainty is mostly a common scale (the speed's calibration): one error
    eps for every axle, track phases k x / (1 + eps), eps ~ N(0, rel_sigma^2), integrated by
    Gauss-Hermite quadrature rather than added per axle (which would count it once per axle).
    """
    nodes, weights = np.polynomial.hermite_e.hermegauss(_QUADRATURE)
    weights = weights / math.sqrt(2.0 * math.pi)
    eps = np.clip(rel_sigma * nodes, -0.5, 0.5)  # (Q,)
    d = phi[None, :] - track[None, :] / (1.0 + eps[:, None])  # (Q, A)
    per = kappa[None, :] * (np.cos(d) - 1.0) - np.log(scipy.special.i0e(kappa))[None, :]
    terms = np.log(weights) + per.sum(axis=1)
    top = float(terms.max())
    return top + math.log(float(np.exp(terms - top).sum()))


def _wrap(angle: float) -> float:
    """The angle in (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


def weigh(matches: list[Match], evidence: PhaseEvidence | None) -> list[Match]:
    """The matches of a line with the track candidates' share scaled by the phase evidence.

    The wheel candidates keep their wavelength likelihood (their phases are free); the track
    candidates' is multiplied by the Bayes factor; the shares are normalised again and sorted.
    """
    if evidence is None or not matches:
        return matches
    factor = math.exp(evidence.log_factor)
    scaled = [m.probability * (factor if m.candidate.kind == 'periodic_track' else 1.0) for m in matches]
    total = sum(scaled)
    if not total > 0:
        return matches
    weighed = [replace(m, probability=p / total) for m, p in zip(matches, scaled, strict=True)]
    return sorted(weighed, key=lambda m: -m.probability)
