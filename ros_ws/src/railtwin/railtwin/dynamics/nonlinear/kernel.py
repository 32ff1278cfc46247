"""The compiled kernel: generalised forces of the force elements, and the fixed-step integrator.

Why numba: the model is small (tens of DOFs, tens of elements) and must be evaluated four times
per sub-step, thousands of sub-steps per simulated second; in Python each evaluation costs
hundreds of microseconds of interpreter overhead, compiled it costs about a microsecond. The
elements are data (type codes and parameter rows), so one compiled loop serves every model.

Layout (built by :mod:`railtwin.dynamics.nonlinear.system`):

- kinematic rows in CSR form (``rp``, ``ri``, ``rv``): a row is a linear combination of the
  DOFs (small rotations), e.g. the vertical displacement of a wheel centre;
- element ``e`` has a type ``etype[e]``, up to four rows ``erows[e]`` (-1 for none), a parameter
  row ``epar[e]`` and up to two input columns ``ein[e]`` (-1 for none) into the input vector
  ``w = [u; u']`` (track displacements and their rates, ``nu`` of each);
- every element's deflection is ``x = row0 . q + g0 u[ein0]`` and its rate
  ``x' = row0 . q' + g0 u'[ein0]``; its force ``f`` acts against the row: ``Q -= f row0``.

Element types (parameters by column):

- ``SPRING`` (0): ``f = k x + c x' + f0``; k, c, f0, g0; optionally a second row scaled by an
  input, ``x += u[ein1] row1 . q`` (kinematics that change along the route), the force acting
  along ``row0 + u[ein1] row1``. Springs without it are folded into ``K``, ``C``, ``Kin``.
- ``CONTACT`` (1): unilateral, compression ``s = s0 + x`` (s0 > 0 preload, s0 < 0 clearance);
  ``f = max(0, k s + c x')`` while ``s > 0``, else 0; k, c, s0, g0.
- ``GAP`` (2): bump stop or coupler buffer: free while ``|x| <= gap``; beyond it
  ``f = k_c (x - gap) + c x'`` (compression, kept >= 0) or ``f = k_t (x + gap) + c x'`` (tension,
  kept <= 0); k_c, k_t, gap, g0, c.
- ``TYRE`` (3): radial load as ``CONTACT`` from row 0; with load, the magic-formula side force
  along row 1 and the aligning moment along row 2 (yaw); camber from row 3 (roll); k, c, s0,
  g0, g1, v_min. Slip velocity ``v_y = row1 . q' - V row2 . q + g1 u[ein1]`` (the contact
  point's lateral velocity, the sideways rolling of a yawed wheel, and an input in m/s).
  Slip angle ``alpha = -atan(v_y / max(V, v_min))`` (v_min keeps the slip finite at stand-still,
  where a real tyre's relaxation length takes over), camber ``gamma = -roll`` (the lean to +y).
"""

# ruff: noqa: PLR0917, C901, PLR0912, PLR0915  # compiled loops take flat arrays positionally, one loop per kind
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit

from railtwin.dynamics.model import FloatArray
from railtwin.dynamics.nonlinear.pacejka import NO_REFCOUNT, aligning_moment, side_force

SPRING, CONTACT, GAP, TYRE = 0, 1, 2, 3
N_PAR = 8
_DEG = 180.0 / math.pi

IntArray = np.ndarray
#: The model's arrays after the state, inputs and loads (:meth:`Packed.args`): the linear
#: springs (kp, kj, kk, kc), the input map (Kin, kin_cols), the kinematic rows (rp, ri, rv), the
#: elements (etype, erows, epar, ein) and the tyres' magic-formula coefficients (acoef, ccoef).
SystemArrays = tuple[
    IntArray, IntArray, FloatArray, FloatArray, FloatArray, IntArray, IntArray, IntArray, FloatArray,
    IntArray, IntArray, FloatArray, IntArray, FloatArray, FloatArray,
]  # fmt: skip


@njit(cache=True, inline='always')
def _row(r: int, v: FloatArray, rp: IntArray, ri: IntArray, rv: FloatArray) -> float:
    acc = 0.0
    for j in range(rp[r], rp[r + 1]):
        acc += rv[j] * v[ri[j]]
    return acc


@njit(cache=True, inline='always')
def _apply(r: int, f: float, out: FloatArray, rp: IntArray, ri: IntArray, rv: FloatArray) -> None:
    for j in range(rp[r], rp[r + 1]):
        out[ri[j]] += f * rv[j]


def _forces(
    q: FloatArray,
    qd: FloatArray,
    w: FloatArray,
    nu: int,
    fext: FloatArray,
    speed: float,
    kp: IntArray,
    kj: IntArray,
    kk: FloatArray,
    kc: FloatArray,
    Kin: FloatArray,
    kin_cols: IntArray,
    rp: IntArray,
    ri: IntArray,
    rv: FloatArray,
    etype: IntArray,
    erows: IntArray,
    epar: FloatArray,
    ein: IntArray,
    acoef: FloatArray,
    ccoef: FloatArray,
    out: FloatArray,
    fel: FloatArray,
) -> None:
    """Generalised forces ``out`` (N, N m) and element forces ``fel`` (E, 3: main, side, moment).

    The linear springs are folded into ``K``, ``C`` and the input map ``Kin`` (dense products
    vectorise; the rows of the nonlinear elements are sparse).
    """
    # Linear springs: K and C in one sparse pattern (CSR: kp, kj, kk, kc); inputs by column.
    n = out.size
    for i in range(n):
        acc = fext[i]
        for j in range(kp[i], kp[i + 1]):
            acc -= kk[j] * q[kj[j]] + kc[j] * qd[kj[j]]
        out[i] = acc
    for c in range(Kin.shape[0]):
        wc = w[kin_cols[c]]
        if wc != 0.0:
            for i in range(n):
                out[i] += Kin[c, i] * wc
    for e in range(etype.size):
        r0 = erows[e, 0]
        t = etype[e]
        x = _row(r0, q, rp, ri, rv)
        c0 = ein[e, 0]
        if c0 >= 0:
            x += epar[e, 3] * w[c0]
        fel[e, 0] = 0.0
        fel[e, 1] = 0.0
        fel[e, 2] = 0.0
        if t == CONTACT and epar[e, 2] + x <= 0.0:
            continue  # open: no velocity needed (most guide wheels, most of the time)
        xd = _row(r0, qd, rp, ri, rv)
        if c0 >= 0:
            xd += epar[e, 3] * w[nu + c0]
        f = 0.0
        fy = 0.0
        mz = 0.0
        if t == SPRING:
            # A row whose coefficients change along the route: x += u[ein1] * row1 . q.
            c1 = ein[e, 1]
            r1 = erows[e, 1]
            if c1 >= 0:
                p1 = _row(r1, q, rp, ri, rv)
                x += w[c1] * p1
                xd += w[c1] * _row(r1, qd, rp, ri, rv) + w[nu + c1] * p1
            f = epar[e, 0] * x + epar[e, 1] * xd + epar[e, 2]
            if c1 >= 0:
                _apply(r1, -f * w[c1], out, rp, ri, rv)
        elif t in (CONTACT, TYRE):  # a tuple: a set literal would allocate on every element
            s = epar[e, 2] + x
            if s > 0.0:
                f = epar[e, 0] * s + epar[e, 1] * xd
                f = max(f, 0.0)
            if t == TYRE and f > 0.0:
                # Slip velocity across the wheel: the contact point's lateral velocity, minus the
                # speed times the wheel's yaw to the track (a yawed wheel rolls sideways), plus
                # the input (the curve: the track turns under a wheel ahead of the body centre).
                vy = _row(erows[e, 1], qd, rp, ri, rv)
                if erows[e, 2] >= 0:
                    vy -= speed * _row(erows[e, 2], q, rp, ri, rv)
                c1 = ein[e, 1]
                if c1 >= 0:
                    vy += epar[e, 4] * w[c1]
                vref = max(speed, epar[e, 5])
                alpha = -math.atan(vy / vref) * _DEG
                gamma = 0.0
                if erows[e, 3] >= 0:
                    gamma = -_row(erows[e, 3], q, rp, ri, rv) * _DEG
                fz = f * 1e-3
                fy = side_force(alpha, fz, gamma, acoef)
                mz = aligning_moment(alpha, fz, gamma, ccoef)
                _apply(erows[e, 1], fy, out, rp, ri, rv)
                if erows[e, 2] >= 0:
                    _apply(erows[e, 2], mz, out, rp, ri, rv)
        elif t == GAP:
            gap = epar[e, 2]
            if x > gap:
                f = max(epar[e, 0] * (x - gap) + epar[e, 4] * xd, 0.0)
            elif x < -gap:
                f = min(epar[e, 1] * (x + gap) + epar[e, 4] * xd, 0.0)
        _apply(r0, -f, out, rp, ri, rv)
        fel[e, 0] = f
        fel[e, 1] = fy
        fel[e, 2] = mz


#: Compiled :func:`_forces` (typed loosely for the type checker: numba dispatches on the arrays),
#: without reference counting: it allocates nothing.
forces: Callable[..., None] = njit(cache=True, **NO_REFCOUNT)(_forces)


@njit(cache=True, inline='always')
def _inputs_at(
    W: FloatArray, F: FloatArray, V: FloatArray, k: int, tau: float, w: FloatArray, fx: FloatArray
) -> float:
    """Inputs w, loads fx and the speed (returned) at fraction tau from sample k-1 to k (linear)."""
    for i in range(w.size):
        w[i] = (1.0 - tau) * W[k - 1, i] + tau * W[k, i]
    for i in range(fx.size):
        fx[i] = (1.0 - tau) * F[k - 1, i] + tau * F[k, i]
    return float((1.0 - tau) * V[k - 1] + tau * V[k])


def _run(
    q: FloatArray,
    qd: FloatArray,
    W: FloatArray,
    nu: int,
    F: FloatArray,
    V: FloatArray,
    h: float,
    nsub: int,
    minv: FloatArray,
    arrays: SystemArrays,
    Qo: FloatArray,
    Vo: FloatArray,
    Ao: FloatArray,
    Fo: FloatArray,
) -> None:
    """Integrate from sample 0 to samples 1..N of the inputs (rows of W, F, V), in place.

    Classical Runge-Kutta (RK4) with ``nsub`` equal sub-steps per sample interval ``h``; the
    inputs are linear between samples (first-order hold). ``q``, ``qd`` enter at sample 0 and
    leave at sample N; row k-1 of Qo, Vo, Ao (displacement, velocity, acceleration) and of Fo
    (element forces) is sample k. ``arrays``: :data:`SystemArrays`, unpacked once here; the
    force calls take them one by one (and no closure: numba's closures cost a tenth of the run).
    """
    kp, kj, kk, kc, Kin, kin_cols, rp, ri, rv, etype, erows, epar, ein, acoef, ccoef = arrays
    n = q.size
    nw = W.shape[1]
    ne = Fo.shape[1]
    dt = h / nsub
    kq = np.empty((4, n))
    kv = np.empty((4, n))
    qs = np.empty(n)
    vs = np.empty(n)
    g = np.empty(n)
    w = np.empty(nw)
    fx = np.empty(n)
    fel = np.empty((ne, 3))
    frac = (0.0, 0.5, 0.5, 1.0)

    # Stage 1 of a step is the state at its start: evaluated once, at the first sample, and
    # after each sample for its output (first same as last).
    forces(q, qd, W[0], nu, F[0], V[0], kp, kj, kk, kc, Kin, kin_cols, rp, ri, rv, etype, erows, epar, ein,
           acoef, ccoef, g, fel)  # fmt: skip
    for k in range(1, W.shape[0]):
        for j in range(nsub):
            for stage in range(4):
                if stage > 0:
                    a = frac[stage] * dt
                    for i in range(n):
                        qs[i] = q[i] + a * kq[stage - 1, i]
                        vs[i] = qd[i] + a * kv[stage - 1, i]
                qq, vv = (q, qd) if stage == 0 else (qs, vs)
                if stage > 0 or j > 0:
                    sp = _inputs_at(W, F, V, k, (j + frac[stage]) / nsub, w, fx)
                    forces(qq, vv, w, nu, fx, sp, kp, kj, kk, kc, Kin, kin_cols, rp, ri, rv, etype, erows,
                           epar, ein, acoef, ccoef, g, fel)  # fmt: skip
                for i in range(n):
                    kq[stage, i] = vv[i]
                    kv[stage, i] = g[i] * minv[i]
            for i in range(n):
                q[i] += dt / 6.0 * (kq[0, i] + 2.0 * kq[1, i] + 2.0 * kq[2, i] + kq[3, i])
                qd[i] += dt / 6.0 * (kv[0, i] + 2.0 * kv[1, i] + 2.0 * kv[2, i] + kv[3, i])
        forces(q, qd, W[k], nu, F[k], V[k], kp, kj, kk, kc, Kin, kin_cols, rp, ri, rv, etype, erows, epar,
               ein, acoef, ccoef, g, fel)  # fmt: skip
        for i in range(n):
            Qo[k - 1, i] = q[i]
            Vo[k - 1, i] = qd[i]
            Ao[k - 1, i] = g[i] * minv[i]
        for e in range(ne):
            for c in range(3):
                Fo[k - 1, e, c] = fel[e, c]


#: Compiled :func:`_run`.
run: Callable[..., None] = njit(cache=True)(_run)
