"""Speed from odometry and the speed-normalised views of a spectrum.

- Wavelength of an excitation seen at frequency f and speed v: lambda = v / f (m)
  (seed 000 eq. 1).
- Wheel order: f / f_wheel with the wheel rotation frequency f_wheel = v / (2 pi r_rolling)
  (Hz); order 1 is eccentricity, order n > 1 an n-sided polygon (seed 000 eq. 2).
- Speed-frequency map: speed bins x frequency bins of accumulated amplitude, of a fixed
  size chosen by the configuration (bounded memory over any run length).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from railtwin.blocks import NS_PER_S
from railtwin.odometry import OdomSample

#: Odometry samples kept per source (at 50 Hz: 80 s); windows are at most a few seconds long.
ODOM_HISTORY = 4096
#: A window more than this far from any odometry sample has no speed (s).
MAX_ODOM_DISTANCE_S = 1.0


def wavelength(speed: float, frequency: float) -> float:
    """Excitation wavelength lambda = v / f (m); NaN without a speed or a frequency."""
    if not (math.isfinite(speed) and frequency > 0):
        return math.nan
    return abs(speed) / frequency


def wheel_frequency(speed: float, rolling_radius: float | None) -> float:
    """Wheel rotation frequency f_wheel = v / (2 pi r) (Hz); NaN when unknown."""
    if rolling_radius is None or not math.isfinite(speed) or rolling_radius <= 0:
        return math.nan
    return abs(speed) / (2.0 * math.pi * rolling_radius)


def wheel_order(frequency: float, speed: float, rolling_radius: float | None) -> float:
    """Wheel order f / f_wheel (1); NaN when the speed or the rolling radius is unknown."""
    fw = wheel_frequency(speed, rolling_radius)
    if not fw > 0:
        return math.nan
    return frequency / fw


@dataclass(frozen=True)
class WindowSpeed:
    """Speed over an analysis window.

    Attributes:
        mean: Mean speed (m/s); NaN without odometry.
        spread: (max - min) / mean over the window (1); NaN without odometry.
    """

    mean: float
    spread: float


NO_SPEED = WindowSpeed(math.nan, math.nan)


class SpeedTrack:
    """Recent odometry of one source (bounded arrays), queried for the speed over a window."""

    def __init__(self, capacity: int = ODOM_HISTORY) -> None:
        self._stamps = np.zeros(2 * capacity, dtype=np.int64)
        self._speeds = np.zeros(2 * capacity, dtype=np.float64)
        self._distances = np.zeros(2 * capacity, dtype=np.float64)
        self._capacity = capacity
        self._n = 0

    def __len__(self) -> int:
        """Number of samples held."""
        return self._n

    @property
    def last_stamp_ns(self) -> int | None:
        """Stamp of the newest sample (ns)."""
        return int(self._stamps[self._n - 1]) if self._n else None

    def feed(self, odom: OdomSample) -> bool:
        """Add a sample; False (and nothing added) when it goes back in time."""
        if self._n and odom.stamp_ns < self._stamps[self._n - 1]:
            return False
        if self._n == self._stamps.shape[0]:  # keep the newest half: amortised O(1) appends
            keep = self._capacity
            self._stamps[:keep] = self._stamps[self._n - keep : self._n]
            self._speeds[:keep] = self._speeds[self._n - keep : self._n]
            self._distances[:keep] = self._distances[self._n - keep : self._n]
            self._n = keep
        self._stamps[self._n] = odom.stamp_ns
        self._speeds[self._n] = abs(odom.speed)
        self._distances[self._n] = odom.distance
        self._n += 1
        return True

    def at(self, stamp_ns: int) -> tuple[float, float]:
        """(distance (m), speed (m/s)) at an instant, linear between samples.

        Beyond the newest (or before the oldest) sample the distance runs on at that sample's
        speed; farther than ``MAX_ODOM_DISTANCE_S`` from any sample it is (NaN, NaN).
        """
        if not self._n:
            return math.nan, math.nan
        stamps = self._stamps[: self._n]
        i = int(np.searchsorted(stamps, stamp_ns, side='right'))
        reach = MAX_ODOM_DISTANCE_S * NS_PER_S
        if 0 < i < self._n:
            t0, t1 = int(stamps[i - 1]), int(stamps[i])
            if min(stamp_ns - t0, t1 - stamp_ns) > reach:
                return math.nan, math.nan
            w = (stamp_ns - t0) / (t1 - t0)
            d = (1 - w) * self._distances[i - 1] + w * self._distances[i]
            return float(d), float((1 - w) * self._speeds[i - 1] + w * self._speeds[i])
        k = 0 if i == 0 else self._n - 1
        dt = (stamp_ns - int(stamps[k])) / NS_PER_S
        if abs(dt) > MAX_ODOM_DISTANCE_S:
            return math.nan, math.nan
        v = float(self._speeds[k])
        return float(self._distances[k] + v * dt), v

    def clear(self) -> None:
        """Forget every sample."""
        self._n = 0

    def over(self, start_ns: int, end_ns: int) -> WindowSpeed:
        """Mean and spread of the speed over [start_ns, end_ns]."""
        if not self._n:
            return NO_SPEED
        stamps = self._stamps[: self._n]
        i0 = int(np.searchsorted(stamps, start_ns, side='left'))
        i1 = int(np.searchsorted(stamps, end_ns, side='right'))
        if i1 > i0:
            speeds = self._speeds[i0:i1]
        else:  # no sample inside: the nearest one, if close enough
            j = min(max(i0, 0), self._n - 1)
            cands = [k for k in (j - 1, j) if 0 <= k < self._n]
            k = min(cands, key=lambda k: min(abs(int(stamps[k]) - start_ns), abs(int(stamps[k]) - end_ns)))
            gap = min(abs(int(stamps[k]) - start_ns), abs(int(stamps[k]) - end_ns))
            if gap > MAX_ODOM_DISTANCE_S * NS_PER_S:
                return NO_SPEED
            speeds = self._speeds[k : k + 1]
        mean = float(speeds.mean())
        spread = float((speeds.max() - speeds.min()) / mean) if mean > 0 else math.nan
        return WindowSpeed(mean, spread)


class SpeedFrequencyMap:
    """Accumulated amplitude over (speed bin, frequency bin), fixed size.

    Args:
        speed_max: Upper edge of the speed axis (m/s); faster windows go to the last bin.
        speed_step: Speed bin width (m/s).
        freq_max: Upper edge of the frequency axis (Hz).
        freq_step: Frequency bin width (Hz).
        freq_min: Lower edge of the frequency axis (Hz).
    """

    def __init__(
        self, *, speed_max: float, speed_step: float, freq_max: float, freq_step: float, freq_min: float = 0.0
    ) -> None:
        self.speed_step = speed_step
        self.freq_step = freq_step
        self.freq_min = freq_min
        self.n_speed = max(1, math.ceil(speed_max / speed_step))
        self.n_freq = max(1, math.ceil((freq_max - freq_min) / freq_step))
        # float32 sums and int32 counts: 8 bytes a cell keep a 240 x 80 map at 150 kB.
        self._sum = np.zeros((self.n_speed, self.n_freq), dtype=np.float32)
        self._count = np.zeros((self.n_speed, self.n_freq), dtype=np.int32)

    @property
    def speed_edges(self) -> npt.NDArray[np.float64]:
        """Edges of the speed bins (m/s)."""
        return np.arange(self.n_speed + 1, dtype=np.float64) * self.speed_step

    @property
    def freq_edges(self) -> npt.NDArray[np.float64]:
        """Edges of the frequency bins (Hz)."""
        return self.freq_min + np.arange(self.n_freq + 1, dtype=np.float64) * self.freq_step

    def add(self, speed: float, freqs: npt.NDArray[np.float64], amp: npt.NDArray[np.float32]) -> None:
        """Add one spectrum (amplitude (m/s^2) at ``freqs`` (Hz)) seen at ``speed`` (m/s).

        Lines falling into one frequency bin are reduced to their maximum (peak-preserving).
        """
        if not math.isfinite(speed) or freqs.size == 0:
            return
        i = min(self.n_speed - 1, int(abs(speed) / self.speed_step))
        j = np.floor((freqs - self.freq_min) / self.freq_step).astype(np.intp)
        keep = (j >= 0) & (j < self.n_freq)
        if not keep.any():
            return
        jk, ak = j[keep], amp[keep].astype(np.float32)
        if jk.size > 1 and np.any(jk[1:] == jk[:-1]):  # lines finer than the bins: keep the maximum
            row = np.zeros(self.n_freq, dtype=np.float32)
            np.maximum.at(row, jk, ak)
            jk = np.unique(jk)
            ak = row[jk]
        self._sum[i, jk] += ak
        self._count[i, jk] += 1

    def mean(self) -> npt.NDArray[np.float64]:
        """Mean amplitude per cell (m/s^2); NaN where nothing was added."""
        with np.errstate(invalid='ignore', divide='ignore'):
            mean = self._sum.astype(np.float64) / np.maximum(self._count, 1)
        return np.where(self._count > 0, mean, np.nan)

    def profile(
        self, wavelength: float
    ) -> tuple[
        npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.int64], npt.NDArray[np.float64]
    ]:
        """Amplitude along the line f = v / wavelength, per speed bin.

        In each speed row [v_i, v_i+1) the line spans v_i / wavelength .. v_i+1 / wavelength;
        the largest mean amplitude over those frequency bins (and one either side) is taken.

        Returns:
            Speed bin centres (m/s), amplitude (m/s^2; NaN where the row has no data on the
            line), the window count and the centre frequency (Hz) of the chosen cell.
        """
        edges = self.speed_edges
        lo = np.floor((edges[:-1] / wavelength - self.freq_min) / self.freq_step).astype(np.intp) - 1
        hi = np.floor((edges[1:] / wavelength - self.freq_min) / self.freq_step).astype(np.intp) + 1
        width = int(max(1, (hi - lo).max() + 1))
        cols = lo[:, None] + np.arange(width)[None, :]
        inside = (cols <= hi[:, None]) & (cols >= 0) & (cols < self.n_freq)
        cols_c = np.clip(cols, 0, self.n_freq - 1)
        rows = np.arange(self.n_speed)[:, None]
        counts = np.where(inside, self._count[rows, cols_c], 0)
        with np.errstate(invalid='ignore', divide='ignore'):
            means = np.where(counts > 0, self._sum[rows, cols_c] / np.maximum(counts, 1), -np.inf)
        best = np.argmax(means, axis=1)
        amp = means[np.arange(self.n_speed), best].astype(np.float64)
        n = counts[np.arange(self.n_speed), best].astype(np.int64)
        amp[~np.isfinite(amp)] = np.nan
        centres = (edges[:-1] + edges[1:]) / 2
        freqs = self.freq_min + (cols_c[np.arange(self.n_speed), best] + 0.5) * self.freq_step
        return centres, amp, n, freqs.astype(np.float64)

    @property
    def windows(self) -> int:
        """Spectra added (counted once per speed row and line)."""
        return int(self._count.max(initial=0))

    def clear(self) -> None:
        """Forget everything accumulated."""
        self._sum[:] = 0.0
        self._count[:] = 0
