"""Anti-aliased resampling of a stream of rows, on request only (``railtwin import --resample``).

Polyphase resampling by the rational ratio up/down nearest to ``rate_out / rate_in``
(denominator at most 10,000; the exact output rate, rate_in * up / down, is what the
blocks carry), with scipy's ``resample_poly``: a Kaiser-windowed (beta 5) low-pass FIR of
2 * 10 * max(up, down) + 1 taps at the upsampled rate, cut off at the lower Nyquist
frequency, its delay compensated so that output sample j lies at input position
j * down / up.

Streamed: each call resamples the rows it can finish, with a margin of input rows (a
multiple of ``down``, at least the filter's half length) on each side, and keeps only the
outputs whose filter support lay inside the block, so the result equals one
``resample_poly`` over the whole file except within a filter length of the file's two
ends (zero padding there, as resample_poly itself does). Memory: one chunk plus the margin.
The input is taken as uniformly sampled at ``rate_in`` (its jitter is in the quality report).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import numpy.typing as npt

from railtwin.fielddata.errors import FieldDataError

F64 = npt.NDArray[np.float64]
MAX_DENOMINATOR = 10_000
#: resample_poly's default filter half length, in taps of the upsampled rate per max(up, down).
_HALF_TAPS = 10


class Resampler:
    """Rows at ``rate_in`` in, rows at ``rate_out`` (the nearest rational ratio) out."""

    def __init__(self, rate_in: float, rate_out: float, n_columns: int) -> None:
        if not (math.isfinite(rate_out) and rate_out > 0):
            msg = f'--resample {rate_out}: the new rate must be a number of Hz > 0'
            raise FieldDataError(msg)
        ratio = Fraction(rate_out / rate_in).limit_denominator(MAX_DENOMINATOR)
        if ratio == 0:
            msg = f'--resample {rate_out:g} Hz is too far below {rate_in:.6g} Hz'
            raise FieldDataError(msg)
        self.up, self.down = ratio.numerator, ratio.denominator
        self.rate_in = rate_in
        self.rate_out = rate_in * self.up / self.down
        half = math.ceil(_HALF_TAPS * max(self.up, self.down) / self.up) + 1
        self.margin = self.down * math.ceil(half / self.down)
        self._buf = np.zeros((0, n_columns))
        self._buf_start = 0  # input index of _buf[0]
        self.next_out = 0  # index of the next output row

    def feed(self, x: F64, *, final: bool = False) -> F64:
        """Append input rows; the output rows that are now complete (index ``next_out`` on)."""
        self._buf = np.concatenate((self._buf, x)) if self._buf.size else np.asarray(x, dtype=np.float64)
        end = self._buf_start + self._buf.shape[0]
        if final:
            out_end = -(-end * self.up // self.down)
            core_end = end
        else:
            core_end = ((end - self.margin) // self.down) * self.down
            out_end = core_end * self.up // self.down
        start = self.next_out
        if out_end <= start:
            return np.zeros((0, self._buf.shape[1]))
        e0 = max(0, ((start * self.down // self.up - self.margin) // self.down) * self.down)
        e1 = end if final else min(end, core_end + self.margin)
        ext = self._buf[e0 - self._buf_start : e1 - self._buf_start]
        from scipy.signal import resample_poly  # noqa: PLC0415  # 0.7 CPU-s to import: only when resampling

        y = resample_poly(ext, self.up, self.down, axis=0)
        j0 = start - e0 * self.up // self.down
        out = np.asarray(y[j0 : j0 + out_end - start], dtype=np.float64)
        self.next_out = start + out.shape[0]
        keep = max(0, ((self.next_out * self.down // self.up - self.margin) // self.down) * self.down)
        if keep > self._buf_start:
            self._buf = self._buf[keep - self._buf_start :]
            self._buf_start = keep
        return out

    def describe(self) -> str:
        """How the data was resampled, for the bag and the report."""
        return (
            f'resampled from {self.rate_in:.9g} Hz to {self.rate_out:.9g} Hz (x{self.up}/{self.down}, '
            'scipy resample_poly: Kaiser-windowed FIR low-pass at the lower Nyquist frequency)'
        )
