"""Evidence records and the spectral lines found in them.

Every analysis window contributes, per channel, its strongest significant peaks as
records (time, speed, frequency, amplitude, floor, location, channel). The records of one
source and band are kept in a fixed-size ring (bounded memory). A *line* is a set of
records that agree either

- in wavelength lambda = v / f (a speed line: the frequency moves with speed), or
- in frequency (a fixed line: the frequency stays put),

within a relative tolerance. Lines are found by greedy mode seeking on a histogram of
log(lambda) or log(f) (O(n) per line). At one constant speed both views hold; the speed
ratio v_max / v_min of the records tells whether the line was seen at several speeds.

The wavelength of a speed line is the inverse of the least-squares slope of f against v
through the origin, f = v / lambda, with its standard error; records at one speed (many
channels, the windows of a plateau) share their errors, so the error is inflated by
sqrt(records / distinct speeds), speeds binned at 2 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

LineKind = Literal['speed', 'fixed']

#: Record fields, in column order of the ring.
FIELDS = ('t', 'speed', 'freq', 'amp', 'floor', 'loc', 'channel', 'axle')
_T, _V, _F, _A, _FLOOR, _LOC, _CH, _AXLE = range(len(FIELDS))

#: Relative width of the speed bins that count as independent in the slope error (1).
_SPEED_BIN = 0.02
#: Histogram bins per tolerance half-width.
_BINS_PER_TOL = 4
#: Lines looked for per evaluation.
MAX_LINES = 8
#: Ranges of the histograms (log of m and of Hz).
_RANGES: dict[LineKind, tuple[float, float]] = {
    'speed': (math.log(1e-3), math.log(1e4)),
    'fixed': (math.log(1e-2), math.log(1e4)),
}


class EvidenceStore:
    """A fixed-size ring of evidence records of one source and band."""

    def __init__(self, capacity: int) -> None:
        self._data = np.zeros((capacity, len(FIELDS)), dtype=np.float64)
        self._capacity = capacity
        self._n = 0  # records ever written since the last clear

    def __len__(self) -> int:
        """Records held."""
        return min(self._n, self._capacity)

    def add(self, rows: npt.NDArray[np.float64]) -> None:
        """Append records, shape (k, len(FIELDS)); the oldest are overwritten when full."""
        k = rows.shape[0]
        if k == 0:
            return
        if k >= self._capacity:
            rows = rows[-self._capacity :]
            k = self._capacity
        i0 = self._n % self._capacity
        first = min(k, self._capacity - i0)
        self._data[i0 : i0 + first] = rows[:first]
        if first < k:
            self._data[: k - first] = rows[first:]
        self._n += k

    @property
    def total_written(self) -> int:
        """Records ever written since the last clear (tells whether anything is new)."""
        return self._n

    def records(self) -> npt.NDArray[np.float64]:
        """All records held (a view or copy), shape (n, len(FIELDS))."""
        return self._data[: len(self)]

    def clear(self) -> None:
        """Forget every record."""
        self._n = 0


@dataclass(frozen=True)
class Line:
    """A spectral line: records that agree in wavelength (speed line) or frequency (fixed line).

    Attributes:
        kind: ``speed`` or ``fixed``.
        members: Indices of the records into the array the line was found in.
        windows: Distinct analysis windows (by time) with a record in the line.
        channels: Test-layout channels with a record, ascending.
        locations: Location indices with a record.
        speed_min: Lowest speed of a record (m/s); NaN without speed.
        speed_max: Highest speed of a record (m/s); NaN without speed.
        freq_min: Lowest frequency (Hz).
        freq_max: Highest frequency (Hz).
        frequency: Median frequency of the newest window (Hz).
        wavelength: lambda = 1 / slope of f over v (m); NaN for a fixed line without speed.
        wavelength_sigma: Standard error of lambda (m), statistical only.
        first_t: Time of the oldest record (s).
        last_t: Time of the newest record (s).
        amp_max: Largest amplitude (m/s^2).
        axle_windows: Windows with a record at an axle box.
    """

    kind: LineKind
    members: npt.NDArray[np.intp]
    windows: int
    channels: tuple[int, ...]
    locations: tuple[int, ...]
    speed_min: float
    speed_max: float
    freq_min: float
    freq_max: float
    frequency: float
    wavelength: float
    wavelength_sigma: float
    first_t: float
    last_t: float
    amp_max: float
    axle_windows: int

    @property
    def speed_ratio(self) -> float:
        """v_max / v_min of the records (1); 1 without speed."""
        if not (self.speed_min > 0 and math.isfinite(self.speed_max)):
            return 1.0
        return self.speed_max / self.speed_min


def find_lines(
    records: npt.NDArray[np.float64], kind: LineKind, *, tolerance: float, min_windows: int, min_speed: float
) -> list[Line]:
    """Lines of one kind in ``records`` (rows as in :data:`FIELDS`), strongest first.

    Args:
        records: Evidence records.
        kind: ``speed`` (cluster lambda = v / f) or ``fixed`` (cluster f).
        tolerance: Relative half-width of a line (1).
        min_windows: Distinct windows a line needs (1).
        min_speed: Records slower than this have no usable wavelength (m/s).
    """
    if records.shape[0] == 0:
        return []
    if kind == 'speed':
        rows = np.flatnonzero(records[:, _V] >= min_speed)
        values = records[rows, _V] / records[rows, _F]
    else:
        rows = np.arange(records.shape[0])
        values = records[rows, _F]
    if rows.size < min_windows:
        return []
    order = np.argsort(values)
    xs = np.log(values[order])  # sorted: a line is a contiguous range of xs
    lo, hi = _RANGES[kind]
    width = tolerance / _BINS_PER_TOL
    n_bins = math.ceil((hi - lo) / width)
    idx = np.clip(((xs - lo) / width).astype(np.intp), 0, n_bins - 1)
    counts = np.bincount(idx, minlength=n_bins).astype(np.float64)
    remaining = np.ones(xs.size, dtype=bool)
    box = np.ones(2 * _BINS_PER_TOL + 1)
    lines: list[Line] = []
    for _ in range(2 * MAX_LINES):
        smooth = np.convolve(counts, box, mode='same')
        peak = int(np.argmax(smooth))
        if len(lines) >= MAX_LINES or smooth[peak] < min_windows:
            break
        centre_bin = lo + (peak + 0.5) * width
        near = _range(xs, centre_bin, tolerance + width)
        near_x = xs[near][remaining[near]]
        centre = float(np.median(near_x)) if near_x.size else centre_bin
        span = _range(xs, centre, tolerance)
        taken = slice(min(near.start, span.start), max(near.stop, span.stop))
        members = np.flatnonzero(remaining[span]) + span.start
        gone = np.flatnonzero(remaining[taken]) + taken.start
        remaining[taken] = False
        counts -= np.bincount(idx[gone], minlength=n_bins)
        if members.size == 0:
            continue
        line = _summarise(records, rows[order[members]], kind)
        if line.windows >= min_windows:
            lines.append(line)
    return lines


def _range(xs: npt.NDArray[np.float64], centre: float, half: float) -> slice:
    """The indices of sorted ``xs`` within centre +- half, as a slice."""
    return slice(
        int(np.searchsorted(xs, centre - half, 'left')), int(np.searchsorted(xs, centre + half, 'right'))
    )


def _summarise(records: npt.NDArray[np.float64], members: npt.NDArray[np.intp], kind: LineKind) -> Line:
    sub = records[members]
    t = sub[:, _T]
    windows = np.unique(t)
    speeds = sub[:, _V]
    has_speed = np.isfinite(speeds) & (speeds > 0)
    newest = sub[t == t.max(), _F]
    lam, sigma = math.nan, math.nan
    if has_speed.sum() >= 1:
        v = speeds[has_speed]
        f = sub[has_speed, _F]
        svv = float(np.dot(v, v))
        slope = float(np.dot(f, v)) / svv
        resid = f - slope * v
        n = v.size
        var = float(np.dot(resid, resid)) / max(1, n - 1)
        # Records at one speed share their errors (a plateau, a track section): count the
        # distinct speeds (2 % bins), not the windows, as the independent samples.
        bins = np.round(np.log(v) / _SPEED_BIN).astype(np.intp)
        n_eff = max(1, int(np.count_nonzero(np.bincount(bins - bins.min()))))
        sigma_s = math.sqrt(var / svv) * math.sqrt(n / n_eff)
        lam = 1.0 / slope
        sigma = sigma_s / slope**2
    axle = sub[:, _AXLE] > 0
    return Line(
        kind=kind,
        members=members,
        windows=int(windows.size),
        channels=_distinct(sub[:, _CH]),
        locations=_distinct(sub[:, _LOC]),
        speed_min=float(speeds[has_speed].min()) if has_speed.any() else math.nan,
        speed_max=float(speeds[has_speed].max()) if has_speed.any() else math.nan,
        freq_min=float(sub[:, _F].min()),
        freq_max=float(sub[:, _F].max()),
        frequency=float(np.median(newest)),
        wavelength=lam,
        wavelength_sigma=sigma,
        first_t=float(t.min()),
        last_t=float(t.max()),
        amp_max=float(sub[:, _A].max()),
        axle_windows=int(np.unique(t[axle]).size),
    )


def _distinct(values: npt.NDArray[np.float64]) -> tuple[int, ...]:
    """The distinct small non-negative integers in ``values``, ascending (bincount, no sort)."""
    return tuple(int(c) for c in np.flatnonzero(np.bincount(values.astype(np.intp))))


def labels(lines: list[Line], n: int) -> npt.NDArray[np.intp]:
    """Per record of an array of ``n``: the index of the line holding it, or -1.

    The lines of one kind are disjoint (each record goes to one line at most).
    """
    out = np.full(n, -1, dtype=np.intp)
    for i, line in enumerate(lines):
        out[line.members] = i
    return out


def shared_fraction(a: Line, other_labels: npt.NDArray[np.intp], j: int) -> float:
    """Fraction of the records of ``a`` held by line ``j`` of the other kind (see :func:`labels`)."""
    if a.members.size == 0:
        return 0.0
    return float(np.mean(other_labels[a.members] == j))


def column(records: npt.NDArray[np.float64], name: str) -> npt.NDArray[np.float64]:
    """One field of the records by name (see :data:`FIELDS`)."""
    return records[:, FIELDS.index(name)]
