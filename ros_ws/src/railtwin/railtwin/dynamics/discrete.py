"""Exact discretisation of first-order complex modes with a first-order hold on the input.

For ``eta' = lambda eta + r(t)`` with r linear between samples t_n and t_n + h, the exact
solution is ``eta[n+1] = a eta[n] + g_prev r[n] + g_cur r[n+1]`` with ``a = exp(lambda h)``,
``Phi1 = (a - 1) / lambda`` and ``Phi2 = (1/h) integral_0^h s exp(lambda s) ds``:
``g_prev = Phi2``, ``g_cur = Phi1 - Phi2``. Phi2 uses its series when ``|lambda h|`` is small,
where the closed form ``a / lambda - (a - 1) / (lambda^2 h)`` would cancel.

The recursion is run with ``scipy.signal.lfilter`` (b = [g_cur, g_prev], a = [1, -a]) mode by
mode; its filter state ``zi = g_prev r[n] + a eta[n]`` carries the last sample into the next
block, so a stream cut into blocks of any size gives the same samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.signal import lfilter

try:  # The compiled kernel behind lfilter: the same arithmetic without the argument checks.
    from scipy.signal._sigtools import _linear_filter
except ImportError:  # pragma: no cover  # a SciPy without it: use the public function
    _linear_filter = None

from railtwin.dynamics.modal import ComplexArray
from railtwin.dynamics.model import FloatArray

_SERIES = 0.05


@dataclass(frozen=True, eq=False)
class FohModes:
    """FOH coefficients of a set of modes for one time step.

    Attributes:
        a: exp(lambda h) (m,).
        g_prev: Weight of the previous input sample (m,).
        g_cur: Weight of the current input sample (m,).
        num: lfilter numerators [g_cur, g_prev] per mode (m, 2).
        den: lfilter denominators [1, -a] per mode (m, 2).
    """

    a: ComplexArray
    g_prev: ComplexArray
    g_cur: ComplexArray
    num: ComplexArray
    den: ComplexArray

    @classmethod
    def of(cls, lam: ComplexArray, h: float) -> FohModes:
        """Coefficients for eigenvalues ``lam`` (1/s) and time step ``h`` (s)."""
        z = lam * h
        a = np.exp(z)
        phi1 = h * np.where(np.abs(z) > 0, np.expm1(z) / np.where(z == 0, 1, z), 1.0)
        small = np.abs(z) < _SERIES
        series = h * (0.5 + z / 3.0 + z**2 / 8.0 + z**3 / 30.0 + z**4 / 144.0 + z**5 / 840.0)
        zs = np.where(small, 1.0, z)
        closed = h * (a / zs - np.expm1(zs) / zs**2)
        phi2 = np.where(small, series, closed)
        g_cur = phi1 - phi2
        num = np.stack([g_cur, phi2], axis=1)
        den = np.stack([np.ones_like(a), -a], axis=1)
        return cls(a=a, g_prev=phi2, g_cur=g_cur, num=num, den=den)

    def run(self, r: ComplexArray, eta_prev: ComplexArray, r_prev: ComplexArray) -> ComplexArray:
        """Modal states at the samples of ``r`` (m, N), given the state and input of the sample before."""
        out = np.empty(r.shape, dtype=np.complex128)
        for k in range(r.shape[0]):
            out[k] = self._one(k, r[k], eta_prev[k], r_prev[k])
        return out

    def run_real(
        self,
        r: ComplexArray,
        eta_prev: ComplexArray,
        r_prev: ComplexArray,
        out: FloatArray,
        silent: npt.NDArray[np.bool_] | None = None,
    ) -> None:
        """As :meth:`run`, writing real parts to ``out[:m]`` and imaginary parts to ``out[m:]`` (2m, N).

        Modes flagged ``silent`` (no input at all) whose state is exactly zero stay zero: they
        are not run, which is exact.
        """
        m = r.shape[0]
        for k in range(m):
            if silent is not None and silent[k] and eta_prev[k] == 0:
                out[k] = 0.0
                out[m + k] = 0.0
                continue
            eta = self._one(k, r[k], eta_prev[k], r_prev[k])
            out[k] = eta.real
            out[m + k] = eta.imag

    def _one(self, k: int, r: ComplexArray, eta_prev: complex, r_prev: complex) -> ComplexArray:
        zi = np.array([self.g_prev[k] * r_prev + self.a[k] * eta_prev])
        if _linear_filter is not None and r.dtype == np.complex128 and r.flags.c_contiguous:
            eta, _ = _linear_filter(self.num[k], self.den[k], r, -1, zi)
        else:
            eta, _ = lfilter(self.num[k], self.den[k], r, zi=zi)
        result: ComplexArray = eta
        return result
