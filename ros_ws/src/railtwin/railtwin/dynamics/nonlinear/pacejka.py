"""The Pacejka magic formula of seed 003 (eq. 1), in the units of its fitted coefficients.

``Y(X) = D sin(C atan(B x - E (B x - atan(B x)))) + Sv`` with ``x = X + Sh`` (the 1989 form).
The coefficients a (side force), b (longitudinal force) and c (aligning moment) are seed 003's;
their magnitudes fix the units of that form: vertical load Fz in kN, slip angle and camber in
degrees, longitudinal slip in percent, forces in N and moment in N m (D = Fz (a1 Fz + a2) is
989 N at 1 kN: a friction coefficient near 1).

The paper prints ``C, D, E, Sh, Sv``; the stiffness products ``BCD`` follow the 1989 form the
coefficients belong to (``BCD_y = a3 sin(2 atan(Fz / a4)) (1 - a5 |gamma|)``,
``BCD_x = (b3 Fz^2 + b4 Fz) exp(-b5 Fz)``, ``BCD_z = (c3 Fz^2 + c4 Fz) (1 - c6 |gamma|) exp(-c5 Fz)``,
``E_x = b6 Fz^2 + b7 Fz + b8``, ``E_z = (c7 Fz^2 + c8 Fz + c9) (1 - c10 |gamma|)``). The paper
gives no b11, b12 (Sv of Fx): zero; a15 has no place in the printed form and is unused.

Sign convention (SAE, as fitted): for a positive slip angle, Fy > 0 and Mz < 0 (the force acts
a pneumatic trail behind the contact centre). A tyre with no load (Fz <= 0) carries nothing.
These functions are compiled with numba so that the engine's kernel calls them directly.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
from numba import njit

from railtwin.dynamics.model import FloatArray

#: Compile without the runtime's reference counting (numba's ``_nrt`` option, numba pinned in
#: requirements.lock), for functions that allocate nothing and run in the engine's inner loop:
#: with it, every call took and released each array argument with atomic operations (the
#: kernel's force evaluation ran about 8 % faster without; same results to the bit).
NO_REFCOUNT: dict[str, Any] = {'_nrt': False}

_F = TypeVar('_F', bound=Callable[..., float])


def _compiled(f: _F) -> _F:
    return cast('_F', njit(cache=True, **NO_REFCOUNT)(f))


#: Side-force coefficients a0..a15 (seed 003).
A_COEFFS = np.array(
    [1.3, -22.1, 1011.0, 1078.0, 4.902, 0.022, -0.354, 0.707, 0.029, 0.0, 0.0, 14.8, 0.0, 0.0, 0.0, 1.82]
)
#: Longitudinal-force coefficients b0..b10 (seed 003).
B_COEFFS = np.array([1.65, -21.3, 1144.0, 49.6, 226.0, 0.069, -0.006, 0.056, 0.486, 0.0, 0.0])
#: Aligning-moment coefficients c0..c17 (seed 003).
C_COEFFS = np.array(
    [
        2.4, -2.72, -2.28, -1.86, -2.73, 0.11, 0.03, -0.07, 0.643, -4.04, 0.03, 0.015, 0.0, 0.0, -0.066,
        0.945, 0.0, 0.0,
    ]
)  # fmt: skip


@_compiled
def magic(x: float, b: float, c: float, d: float, e: float) -> float:
    """The magic formula ``D sin(C atan(B x - E (B x - atan(B x))))``."""
    bx = b * x
    return float(d * math.sin(c * math.atan(bx - e * (bx - math.atan(bx)))))


@_compiled
def side_force(alpha_deg: float, fz_kn: float, gamma_deg: float, a: FloatArray) -> float:
    """Side force Fy (N) at a slip angle (deg), load (kN) and camber (deg)."""
    if fz_kn <= 0.0:
        return 0.0
    c = a[0]
    d = fz_kn * (a[1] * fz_kn + a[2])
    u = fz_kn / a[4]
    bcd = a[3] * (2.0 * u / (1.0 + u * u)) * (1.0 - a[5] * abs(gamma_deg))  # sin(2 atan u)
    b = bcd / (c * d) if c * d != 0.0 else 0.0
    e = a[6] * fz_kn + a[7]
    sh = a[8] * gamma_deg + a[9] * fz_kn + a[10]
    sv = (a[11] * fz_kn + a[12]) * gamma_deg * fz_kn + a[13] * fz_kn + a[14]
    return float(magic(alpha_deg + sh, b, c, d, e) + sv)


@_compiled
def longitudinal_force(slip_pct: float, fz_kn: float, b_: FloatArray) -> float:
    """Longitudinal force Fx (N) at a longitudinal slip (percent) and load (kN)."""
    if fz_kn <= 0.0:
        return 0.0
    c = b_[0]
    d = fz_kn * (b_[1] * fz_kn + b_[2])
    bcd = (b_[3] * fz_kn**2 + b_[4] * fz_kn) * math.exp(-b_[5] * fz_kn)
    b = bcd / (c * d) if c * d != 0.0 else 0.0
    e = b_[6] * fz_kn**2 + b_[7] * fz_kn + b_[8]
    sh = b_[9] * fz_kn + b_[10]
    return float(magic(slip_pct + sh, b, c, d, e))


@_compiled
def aligning_moment(alpha_deg: float, fz_kn: float, gamma_deg: float, c_: FloatArray) -> float:
    """Aligning moment Mz (N m) at a slip angle (deg), load (kN) and camber (deg)."""
    if fz_kn <= 0.0:
        return 0.0
    c = c_[0]
    d = fz_kn * (c_[1] * fz_kn + c_[2])
    bcd = (c_[3] * fz_kn**2 + c_[4] * fz_kn) * (1.0 - c_[6] * abs(gamma_deg)) * math.exp(-c_[5] * fz_kn)
    b = bcd / (c * d) if c * d != 0.0 else 0.0
    e = (c_[7] * fz_kn**2 + c_[8] * fz_kn + c_[9]) * (1.0 - c_[10] * abs(gamma_deg))
    sh = c_[11] * gamma_deg + c_[12] * fz_kn + c_[13]
    sv = (c_[14] * fz_kn**2 + c_[15] * fz_kn) * gamma_deg + c_[16] * fz_kn + c_[17]
    return float(magic(alpha_deg + sh, b, c, d, e) + sv)


def cornering_stiffness(fz_kn: float, a: FloatArray = A_COEFFS) -> float:
    """dFy/dalpha at zero slip and camber (N/rad): BCD of the side force, per radian."""
    return float(a[3] * math.sin(2.0 * math.atan(fz_kn / a[4]))) * 180.0 / math.pi
