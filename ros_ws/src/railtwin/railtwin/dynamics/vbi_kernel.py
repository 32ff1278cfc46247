"""The compiled loops of the coupled train-beam stepping (:mod:`railtwin.dynamics.coupled`).

A module of its own so that numba's on-disk cache (keyed on this file) survives edits of the
Python around it. The equations are those of :mod:`railtwin.dynamics.coupled`; the system's
arrays travel as one tuple (:data:`SystemArrays`) into the inlined derivative (measured as fast
as the arrays one by one).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
from numba import njit

FloatArray = npt.NDArray[np.floating[Any]]
IntArray = npt.NDArray[np.int64]

#: Intervals of a two-sample RK4 step.
_PAIR = 2


@njit(cache=True)
def shapes(  # noqa: PLR0917  # compiled: plain positional arrays
    distance: FloatArray,
    speed: FloatArray,
    x: FloatArray,
    length: float,
    span: IntArray,
    phi: FloatArray,
    dphiv: FloatArray,
) -> None:  # pragma: no cover  # compiled; covered through CoupledSystem.shapes
    """Span, sin(n theta) and v d/dxi sin(n pi xi / L) of every contact at every point.

    sin and cos of (n + 1) theta come from those of n theta by the angle-addition formulas.
    """
    nm = phi.shape[2]
    wave = math.pi / length
    for p in range(distance.size):
        for i in range(x.size):
            pos = distance[p] + x[i]
            k = math.floor(pos / length)
            theta = (pos - k * length) * wave
            s1 = math.sin(theta)
            c1 = math.cos(theta)
            sn, cn = s1, c1
            span[p, i] = k
            for n in range(nm):
                phi[p, i, n] = sn
                dphiv[p, i, n] = speed[p] * (n + 1) * wave * cn
                sn, cn = sn * c1 + cn * s1, cn * c1 - sn * s1


#: The system's arrays and constants after the state (:meth:`CoupledSimulator.step` builds it):
#: train DOFs nv and beam modes nm; per point and tyre (the contacts on the beam, listed first)
#: the slot, mode shapes phi and speed times slopes dphiv; per point and contact the track
#: inputs r and rates rd; the train's inverse masses and its stiffness,
#: damping and contact maps in CSR (ks_*, cs_*, d_*); the contacts' stiffness kc, damping cc and
#: static loads P; the beam modes' omega^2 w2, damping c2 and load gain; two-way coupling.
SystemArrays = tuple[
    int, int, IntArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
    IntArray, IntArray, FloatArray, IntArray, IntArray, FloatArray, IntArray, IntArray, FloatArray,
    FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, float, bool,
]  # fmt: skip


@njit(cache=True, fastmath=True, inline='always')
def _derivative(  # noqa: C901, PLR0912  # one compiled loop over every part of the system
    x: FloatArray, p: int, out: FloatArray, system: SystemArrays, f: FloatArray
) -> None:  # pragma: no cover  # compiled; covered through CoupledSimulator
    (
        nv, nm, slot, phi, dphiv, r, rd, inv_mass, ks_ptr, ks_idx, ks_val, cs_ptr, cs_idx, cs_val,
        d_ptr, d_idx, d_val, kc, cc, P, w2, c2, gain, two_way,
    ) = system  # fmt: skip
    nc = kc.size
    nt = phi.shape[1]  # the first nt contacts are on the beam (tyres); the rest are guide wheels
    nb = x.size // 2 - nv
    yo = 2 * nv
    ydo = 2 * nv + nb
    for i in range(nc):
        u = r[p, i]
        ud = rd[p, i]
        if i < nt:
            s = slot[p, i] * nm
            for n in range(nm):
                ph = phi[p, i, n]
                u += ph * x[yo + s + n]
                ud += ph * x[ydo + s + n] + dphiv[p, i, n] * x[yo + s + n]
        dq = 0.0
        dqd = 0.0
        for j in range(d_ptr[i], d_ptr[i + 1]):
            dq += d_val[j] * x[d_idx[j]]
            dqd += d_val[j] * x[nv + d_idx[j]]
        f[i] = kc[i] * (u - dq) + cc[i] * (ud - dqd)
    for a in range(nv):
        out[a] = x[nv + a]
        acc = 0.0
        for j in range(ks_ptr[a], ks_ptr[a + 1]):
            acc -= ks_val[j] * x[ks_idx[j]]
        for j in range(cs_ptr[a], cs_ptr[a + 1]):
            acc -= cs_val[j] * x[nv + cs_idx[j]]
        out[nv + a] = acc
    for i in range(nc):
        for j in range(d_ptr[i], d_ptr[i + 1]):
            out[nv + d_idx[j]] += d_val[j] * f[i]
    for a in range(nv):
        out[nv + a] *= inv_mass[a]
    for b0 in range(0, nb, max(nm, 1)):
        for n in range(nm):
            b = b0 + n
            out[yo + b] = x[ydo + b]
            out[ydo + b] = -w2[n] * x[yo + b] - c2[n] * x[ydo + b]
    for i in range(nt):
        load = P[i] + f[i] if two_way else P[i]
        s = slot[p, i] * nm
        for n in range(nm):
            out[ydo + s + n] -= gain * phi[p, i, n] * load


@njit(cache=True, fastmath=True)
def run_steps(  # noqa: PLR0917, C901, PLR0912, PLR0915  # the compiled loop takes its arrays one by one
    x: FloatArray,
    h: float,
    reset: IntArray,
    step_len: IntArray,
    step_mid: IntArray,
    acc: FloatArray,
    states: FloatArray,
    loads: FloatArray,
    first_out: bool,
    system: SystemArrays,
) -> None:  # pragma: no cover  # compiled; covered through CoupledSimulator
    """RK4 steps over the table points; writes the train accelerations of every sample.

    Points 0..S are samples (point 0: the sample before the block, or the block's first
    sample when ``first_out``), then the midpoints of single-sample steps. Step k covers
    ``step_len[k]`` (1 or 2) intervals, its middle stages at point ``step_mid[k]``; a
    two-interval step has its stages on samples (exact shapes and inputs, no interpolation)
    and reads the sample in between from its cubic Hermite interpolant (state error O(h^4)).
    ``reset[j] >= 0``: zero that slot before the step that covers interval j (the slot's old
    span carries no tyre long before its new span's first one arrives). ``loads`` (rows or
    none): the total tyre loads P + f of every sample.
    """
    nv, nm, P = system[0], system[1], system[19]
    n = x.size
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    tmp = np.empty(n)
    nc = P.size
    f = np.empty(nc)
    keep = states.shape[0] > 0
    want_loads = loads.shape[0] > 0
    f_end = np.empty(nc)
    nb = n // 2 - nv

    def der(xx: FloatArray, p: int, out: FloatArray) -> None:
        _derivative(xx, p, out, system, f)

    def record(row: int, state: FloatArray, rate: FloatArray, force: FloatArray) -> None:
        """Sample ``row``: the train accelerations (of the state's derivative), state, loads."""
        for a in range(nv):
            acc[row, a] = rate[nv + a]
        if keep:
            states[row] = state
        if want_loads:
            for i in range(nc):
                loads[row, i] = P[i] + force[i]

    row = 0
    der(x, 0, k1)
    if first_out:
        record(0, x, k1, f)
        row = 1
    j = 0
    for k in range(step_len.size):
        span = step_len[k]
        for jj in range(j, j + span):
            if reset[jj] >= 0:
                s = reset[jj] * nm
                for m in range(nm):
                    x[2 * nv + s + m] = 0.0
                    x[2 * nv + nb + s + m] = 0.0
                der(x, j, k1)  # the state changed: its derivative too
        H = span * h
        mid = step_mid[k]
        for a in range(n):
            tmp[a] = x[a] + 0.5 * H * k1[a]
        der(tmp, mid, k2)
        for a in range(n):
            tmp[a] = x[a] + 0.5 * H * k2[a]
        der(tmp, mid, k3)
        for a in range(n):
            tmp[a] = x[a] + H * k3[a]
        der(tmp, j + span, k4)
        for a in range(n):
            k4[a] = x[a] + (H / 6.0) * (k1[a] + 2.0 * k2[a] + 2.0 * k3[a] + k4[a])  # k4: the new state
        der(k4, j + span, k2)  # k2: the derivative at the step's end
        for i in range(nc):
            f_end[i] = f[i]
        if span == _PAIR:
            for a in range(n):
                tmp[a] = 0.5 * (x[a] + k4[a]) + (H / 8.0) * (k1[a] - k2[a])
            der(tmp, j + 1, k3)
            record(row, tmp, k3, f)
            row += 1
        for a in range(n):
            x[a] = k4[a]
            k1[a] = k2[a]
        record(row, x, k1, f_end)
        row += 1
        j += span
