"""Waveforms for people: the acceleration itself, downsampled two ways, never block RMS.

- :class:`Envelope`: the minimum and maximum of each pixel column over a trailing span of the
  record (what an oscilloscope draws): every peak stays visible at any zoom-out, for the page.
- :class:`TraceDecimator`: an anti-aliased, decimated copy of a stream for the viewer topics
  (one ``Vector3Stamped`` per output sample that PlotJuggler and Foxglove plot as a time
  trace). The low-pass is scipy's own ``decimate`` design (Chebyshev type I, order 8, 0.05 dB
  ripple, edge at 0.8 of the output Nyquist frequency), run as second-order sections with its
  state carried from block to block, so a stream cut into blocks gives the same trace as the
  whole record; a gap (lost or repeated samples) or a rate change starts the filter again from
  the next sample.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from scipy import signal

F64 = npt.NDArray[np.float64]


class Envelope:
    """Min/max per column of one channel over the last ``span_s`` seconds of the record.

    Args:
        span_s: Time span shown (s of the record).
        columns: Pixel columns over that span; a column is ``span_s / columns`` seconds wide.
    """

    def __init__(self, span_s: float = 20.0, columns: int = 400) -> None:
        if not (span_s > 0 and columns >= 1):
            msg = f'envelope: need span_s > 0 and columns >= 1 (got {span_s}, {columns})'
            raise ValueError(msg)
        self.dt = span_s / columns
        self._col = np.full(columns, -1, dtype=np.int64)  # column number held by each ring slot
        self._min = np.zeros(columns)
        self._max = np.zeros(columns)
        self._latest = -1

    def add(self, t0_s: float, rate: float, x: npt.ArrayLike) -> None:
        """Samples ``x`` of one channel, the first at ``t0_s`` (s), at ``rate`` (Hz)."""
        v = np.asarray(x, dtype=np.float64)
        if v.size == 0 or not (rate > 0 and math.isfinite(t0_s)):
            return
        cols = np.floor((t0_s + np.arange(v.size) / rate) / self.dt).astype(np.int64)
        n = len(self._col)
        if self._latest >= 0 and cols[-1] < self._latest - n:  # the record went back: start again
            self._col[:] = -1
            self._latest = -1
        starts = np.flatnonzero(np.r_[True, cols[1:] != cols[:-1]])
        finite = np.where(np.isfinite(v), v, np.nan)
        with np.errstate(invalid='ignore'):
            mins = np.fmin.reduceat(finite, starts)
            maxs = np.fmax.reduceat(finite, starts)
        for c, lo, hi in zip(cols[starts].tolist(), mins.tolist(), maxs.tolist(), strict=True):
            if c <= self._latest - n or not math.isfinite(lo):
                continue
            slot = c % n
            if self._col[slot] == c:
                self._min[slot] = min(self._min[slot], lo)
                self._max[slot] = max(self._max[slot], hi)
            else:
                self._col[slot], self._min[slot], self._max[slot] = c, lo, hi
            self._latest = max(self._latest, c)

    @property
    def latest_s(self) -> float:
        """End of the newest column (s of the record); NaN before any sample."""
        return (self._latest + 1) * self.dt if self._latest >= 0 else math.nan

    def columns(self) -> tuple[F64, F64, F64]:
        """(column centre times (s), minima, maxima) of the kept columns, oldest first."""
        keep = (self._col >= 0) & (self._col > self._latest - len(self._col))
        order = np.argsort(self._col[keep])
        cols = self._col[keep][order]
        return (cols.astype(np.float64) + 0.5) * self.dt, self._min[keep][order], self._max[keep][order]


class TraceDecimator:
    """Anti-aliased decimation of a multi-channel stream, block by block.

    Args:
        rate: Input sampling rate (Hz).
        target_rate: Wanted output rate (Hz); the factor is ``round(rate / target_rate)`` (at
            least 1), so the output rate is ``rate / factor``.
    """

    def __init__(self, rate: float, target_rate: float) -> None:
        if not (rate > 0 and target_rate > 0):
            msg = f'trace decimation: rates must be > 0 Hz (got {rate}, {target_rate})'
            raise ValueError(msg)
        self.rate = float(rate)
        self.factor = max(1, round(rate / target_rate))
        self._sos = signal.cheby1(8, 0.05, 0.8 / self.factor, output='sos') if self.factor > 1 else None
        self._zi: F64 | None = None
        self._next_index: int | None = None

    @property
    def output_rate(self) -> float:
        """Output sampling rate (Hz)."""
        return self.rate / self.factor

    def add(self, first_index: int, t0_s: float, samples: npt.ArrayLike) -> tuple[F64, F64]:
        """One block in: the (times (s), samples x channels) of the output samples it completes.

        The block is samples x channels; its first sample is sample ``first_index`` of the
        stream, at ``t0_s`` (s).

        Output samples sit on every ``factor``-th sample of the stream (by index), so the trace's
        time grid does not depend on how the stream was cut into blocks.
        """
        x = np.asarray(samples, dtype=np.float64)
        if x.ndim == 1:
            x = x[:, None]
        n = x.shape[0]
        if n == 0:
            return np.empty(0), np.empty((0, x.shape[1]))
        x = np.where(np.isfinite(x), x, 0.0)  # a NaN would poison the filter state for good
        if self._sos is None:
            y = x
        else:
            if self._zi is None or self._next_index != first_index or self._zi.shape[2] != x.shape[1]:
                zi = signal.sosfilt_zi(self._sos)  # steady state for a step: no start-up ringing
                self._zi = zi[:, :, None] * x[0][None, None, :]
            y, self._zi = signal.sosfilt(self._sos, x, axis=0, zi=self._zi)
        self._next_index = first_index + n
        keep = np.flatnonzero((first_index + np.arange(n)) % self.factor == 0)
        return t0_s + keep / self.rate, y[keep]
