"""A time-scrolling spectrogram of one channel: frequency against time, newest at the right.

Each published spectrum of the channel becomes one column (the analysis updates its low band
once a second of data, so a column is a second of the record at any replay rate). Lines are
binned onto a fixed frequency grid keeping the largest line of each bin (peak-preserving,
like :class:`~railtwin.analysis.speed.SpeedFrequencyMap`). The last ``columns`` columns are kept
in a ring, so memory is fixed; when the stream's time goes back (a looping replay, a restart)
the spectrogram starts again, so that two passes are never drawn as one.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from railtwin.live.image import db, rgb

F64 = npt.NDArray[np.float64]


class Spectrogram:
    """The last ``columns`` spectra of a channel on a fixed frequency grid.

    Args:
        columns: Columns kept (one per spectrum).
        freq_max: Upper frequency of the grid (Hz).
        freq_step: Bin width (Hz).
    """

    def __init__(self, columns: int = 120, *, freq_max: float = 20.0, freq_step: float = 0.25) -> None:
        if columns < 1 or not (0 < freq_step < freq_max):
            msg = (
                'spectrogram: need columns >= 1 and 0 < freq_step < freq_max '
                f'(got {columns}, {freq_step}, {freq_max})'
            )
            raise ValueError(msg)
        self.n_freq = round(freq_max / freq_step)
        self.freq_step = freq_step
        self._amp = np.full((columns, self.n_freq), np.nan, dtype=np.float32)
        self._time = np.full(columns, np.nan)
        self._speed = np.full(columns, np.nan)
        self._next = 0  # ring index of the next column
        self._count = 0
        self.restarts = 0

    @property
    def frequencies(self) -> F64:
        """Bin centres (Hz)."""
        return (np.arange(self.n_freq, dtype=np.float64) + 0.5) * self.freq_step

    def add(self, stamp_s: float, speed: float, freqs: npt.ArrayLike, amp: npt.ArrayLike) -> None:
        """One spectrum (amplitude, m/s^2, at ``freqs``, Hz) whose window ends at ``stamp_s`` (s)."""
        if self._count and stamp_s < self._time[(self._next - 1) % len(self._time)]:
            self.clear()
            self.restarts += 1
        f = np.asarray(freqs, dtype=np.float64)
        a = np.asarray(amp, dtype=np.float32)
        j = np.floor(f / self.freq_step).astype(np.intp)
        keep = (j >= 0) & (j < self.n_freq) & np.isfinite(a)
        column = np.full(self.n_freq, np.nan, dtype=np.float32)
        if keep.any():
            filled = np.zeros(self.n_freq, dtype=np.float32)
            np.maximum.at(filled, j[keep], np.maximum(a[keep], 0.0))
            hit = np.zeros(self.n_freq, dtype=bool)
            hit[j[keep]] = True
            column[hit] = filled[hit]
        self._amp[self._next] = column
        self._time[self._next] = stamp_s
        self._speed[self._next] = speed if math.isfinite(speed) else np.nan
        self._next = (self._next + 1) % len(self._time)
        self._count = min(self._count + 1, len(self._time))

    def clear(self) -> None:
        """Forget every column."""
        self._amp[:] = np.nan
        self._time[:] = np.nan
        self._speed[:] = np.nan
        self._next = self._count = 0

    def __len__(self) -> int:
        """Columns kept."""
        return self._count

    def _order(self) -> npt.NDArray[np.intp]:
        """Ring indices of the kept columns, oldest first."""
        n = len(self._time)
        return (np.arange(self._count) + self._next - self._count) % n

    def times(self) -> F64:
        """End time of each kept column's window (s), oldest first."""
        return self._time[self._order()].copy()

    def speeds(self) -> F64:
        """Mean speed of each kept column's window (m/s; NaN without odometry), oldest first."""
        return self._speed[self._order()].copy()

    def levels(self) -> F64:
        """DB re 1 um/s^2, shape (frequency, kept column), oldest column first; NaN where empty."""
        return db(self._amp[self._order()].T)

    def image(self) -> npt.NDArray[np.uint8]:
        """RGB image of the whole ring: rows frequency (top = highest), columns time.

        The newest column is at the right; empty columns stay black on the left until the ring
        has filled.
        """
        level = np.full((self.n_freq, len(self._time)), np.nan)
        if self._count:
            level[:, len(self._time) - self._count :] = self.levels()
        return rgb(level[::-1])
