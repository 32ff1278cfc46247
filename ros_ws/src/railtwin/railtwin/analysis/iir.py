"""A second-order Butterworth high-pass run block by block, without ``scipy.signal``.

``scipy.signal`` costs about 0.7 CPU-s to import on this machine (it pulls in scipy.stats,
scipy.interpolate and scipy.optimize), more than the rest of the analysis's imports together,
and every start of ``railtwin analyze`` and ``analysis_node`` paid it for one filter. So:

- the coefficients are the bilinear transform of the analog prototype with the cut-off
  pre-warped, ``K = tan(pi fc / fs)``, ``D = 1 + sqrt(2) K + K^2``:
  ``b = [1, -2, 1] / D``, ``a = [1, 2 (K^2 - 1) / D, (1 - sqrt(2) K + K^2) / D]``
  (what ``scipy.signal.butter(2, fc, 'highpass', fs=fs)`` gives, tested);
- the recursion ``y[n] = sum b_k x[n-k] - a_1 y[n-1] - a_2 y[n-2]`` of a block is a lower
  triangular banded system ``T y = r`` (unit diagonal, ``a_1`` and ``a_2`` below it), solved by
  LAPACK's forward substitution ``dtbtrs``, all channels at once; the two last inputs and
  outputs carry the state to the next block (direct form I; ``scipy.signal.lfilter`` runs
  direct form II transposed: the same output to rounding, tested).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import numpy.typing as npt
from scipy.linalg import lapack

F64 = npt.NDArray[np.float64]


def butter2_highpass(cutoff_hz: float, fs: float) -> tuple[F64, F64]:
    """``(b, a)`` of the second-order Butterworth high-pass at ``cutoff_hz`` for rate ``fs`` (Hz)."""
    if not 0 < cutoff_hz < fs / 2:
        msg = f'high-pass cut-off {cutoff_hz} Hz must be in (0, {fs / 2:g}) Hz at {fs:g} Hz'
        raise ValueError(msg)
    k = math.tan(math.pi * cutoff_hz / fs)
    d = 1.0 + math.sqrt(2.0) * k + k * k
    b = np.array([1.0, -2.0, 1.0]) / d
    a = np.array([1.0, 2.0 * (k * k - 1.0) / d, (1.0 - math.sqrt(2.0) * k + k * k) / d])
    return b, a


@lru_cache(maxsize=8)
def _band(a1: float, a2: float, n: int) -> F64:
    """The recursion's matrix in LAPACK's lower band storage (3, n), Fortran order."""
    ab = np.empty((3, n), order='F')
    ab[0], ab[1], ab[2] = 1.0, a1, a2
    ab.setflags(write=False)
    return ab


class Biquad:
    """One second-order section over the columns of blocks (n, c), state carried between them.

    Args:
        b: Numerator (3,).
        a: Denominator (3,), ``a[0] == 1``.
        first: The first sample of each column (c,): the filter starts as if that value had
            always been there (a high-pass then starts at rest, as ``lfilter_zi`` would).
    """

    def __init__(self, b: F64, a: F64, first: F64) -> None:
        if a[0] != 1.0:
            msg = f'a[0] = {a[0]}: the section must be normalised'
            raise ValueError(msg)
        self._b = (float(b[0]), float(b[1]), float(b[2]))
        self._a = (float(a[1]), float(a[2]))
        x0 = np.asarray(first, dtype=np.float64)
        # At rest under a constant input x0 the output is y0 = x0 * sum(b) / sum(a).
        y0 = x0 * (sum(self._b) / (1.0 + sum(self._a)))
        self._x = np.vstack([x0, x0])  # x[n-2], x[n-1]
        self._y = np.vstack([y0, y0])  # y[n-2], y[n-1]

    def run(self, x: F64) -> F64:
        """The filtered block (n, c) of the block ``x`` (n, c), float64."""
        n = x.shape[0]
        if n == 0:
            return np.zeros_like(x, dtype=np.float64)
        b0, b1, b2 = self._b
        a1, a2 = self._a
        xe = np.concatenate([self._x, x])
        r = np.asfortranarray(b0 * xe[2:] + b1 * xe[1:-1] + b2 * xe[:-2])
        r[0] -= a1 * self._y[1] + a2 * self._y[0]
        if n > 1:
            r[1] -= a2 * self._y[1]
        y, info = lapack.dtbtrs(_band(a1, a2, n), r, uplo='L', diag='U', overwrite_b=1)
        if info != 0:  # a unit diagonal is never singular: a broken LAPACK
            msg = f'dtbtrs failed (info {info})'
            raise RuntimeError(msg)
        self._x = xe[-2:].copy()
        self._y = np.vstack([self._y, y])[-2:] if n < 2 else y[-2:].copy()  # noqa: PLR2004
        return np.asarray(y)
