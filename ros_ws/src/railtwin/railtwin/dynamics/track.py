"""Track formulas: rail on a Winkler foundation, Hertz contact, simply supported beam spans.

Rail on a continuous elastic (Winkler) foundation of modulus ``k = k_pad / spacing`` (N/m^2):
``beta = (k / (4 E I))^(1/4)`` (1/m); under a point load P the static deflection is
``w(x) = w0 exp(-beta |x|) (cos(beta x) + sin(beta |x|))`` with ``w0 = P / K`` and the point
stiffness ``K = 2 k / beta = 8 E I beta^3`` (N/m).

Effective moving rail mass (kinetic-energy equivalent with the static deflection shape): with
``psi = w / w0``, ``m_eff = m' * integral psi^2 dx`` over the whole rail. Since
``(cos + sin)^2 = 1 + sin(2 beta x)``, the integral over x > 0 is
``1/(2 beta) + 1/(4 beta) = 3/(4 beta)``, so ``m_eff = 3 m' / (2 beta)``. The same shape gives the
equivalent foundation damping ``c_eff = c' * 3 / (2 beta)`` with ``c' = c_pad / spacing`` (Rayleigh
dissipation), while the exact static point stiffness K is kept.

Hertz wheel-rail contact: ``delta = G P^(2/3)`` (m), linearised about the static wheel load P0:
``k_H = dP / d delta = 3 P0^(1/3) / (2 G)`` (N/m).

Simply supported span of length L, bending stiffness EI, mass per length m': mode n has the shape
``sin(n pi x / L)``, the modal mass ``m' L / 2`` and the circular frequency
``omega_n = (n pi / L)^2 sqrt(E I / m')``.
"""

from __future__ import annotations

import math
from typing import NamedTuple


class WinklerTrack(NamedTuple):
    """Equivalent single-degree-of-freedom track under one wheel (one rail).

    Attributes:
        beta: Winkler wavenumber (1/m).
        stiffness: Point stiffness K = 2 k / beta (N/m).
        mass: Effective moving rail mass 3 m' / (2 beta) (kg).
        damping: Equivalent foundation damping 3 c' / (2 beta) (N s/m).
    """

    beta: float
    stiffness: float
    mass: float
    damping: float


def winkler_track(
    *,
    youngs_modulus: float,
    second_moment: float,
    mass_per_length: float,
    pad_stiffness: float,
    pad_damping: float,
    spacing: float,
) -> WinklerTrack:
    """The equivalent track under one wheel from the rail and fastener data.

    Args:
        youngs_modulus: Rail Young's modulus E (Pa).
        second_moment: Rail second moment of area I (m^4).
        mass_per_length: Rail mass per length m' (kg/m).
        pad_stiffness: Vertical stiffness of one fastener (N/m).
        pad_damping: Vertical damping of one fastener (N s/m).
        spacing: Fastener spacing (m).
    """
    k = pad_stiffness / spacing
    beta = (k / (4.0 * youngs_modulus * second_moment)) ** 0.25
    return WinklerTrack(
        beta=beta,
        stiffness=2.0 * k / beta,
        mass=1.5 * mass_per_length / beta,
        damping=1.5 * (pad_damping / spacing) / beta,
    )


def hertz_coefficient(coefficient: float, wheel_radius: float) -> float:
    """Hertz constant G = coefficient * R^-0.149 (m/N^(2/3)) of the Jin/Zhai wheel-rail formula."""
    return float(coefficient * wheel_radius**-0.149)


def hertz_stiffness(hertz_constant: float, static_load: float) -> float:
    """Linearised Hertz stiffness 3 P0^(1/3) / (2 G) (N/m) at the static wheel load P0 (N)."""
    return float(1.5 * static_load ** (1.0 / 3.0) / hertz_constant)


def p2_frequency(track_stiffness: float, unsprung_mass: float, track_mass: float) -> float:
    """Closed-form P2 frequency 1/(2 pi) sqrt(K / (M_u + M_t)) (Hz), Jenkins et al. 1974."""
    return math.sqrt(track_stiffness / (unsprung_mass + track_mass)) / (2.0 * math.pi)


def series(*stiffnesses: float) -> float:
    """Stiffness of springs in series (N/m)."""
    return 1.0 / sum(1.0 / k for k in stiffnesses)


class BeamSpan(NamedTuple):
    """A simply supported track-beam span (one of a chain of identical spans).

    Attributes:
        span: Length L (m).
        bending_stiffness: E I (N m^2).
        mass_per_length: m' (kg/m).
        damping_ratio: Modal damping ratio of every mode (1).
        n_modes: Number of bending modes kept.
    """

    span: float
    bending_stiffness: float
    mass_per_length: float
    damping_ratio: float
    n_modes: int

    def omega(self, n: int) -> float:
        """Circular frequency of mode n (rad/s)."""
        return (n * math.pi / self.span) ** 2 * math.sqrt(self.bending_stiffness / self.mass_per_length)

    def frequencies(self) -> list[float]:
        """Natural frequencies of the kept modes (Hz)."""
        return [self.omega(n) / (2.0 * math.pi) for n in range(1, self.n_modes + 1)]

    def static_deflection(self, x: float, a: float, load: float) -> float:
        """Exact static deflection (m, downward) at x of a load (N) at a, both within the span (m)."""
        length = self.span
        lo, hi = min(x, a), max(x, a)
        b = length - hi
        return load * b * lo * (length**2 - b**2 - lo**2) / (6.0 * self.bending_stiffness * length)
