"""Ride comfort at the car floor: the Sperling index, vertical and lateral, by speed.

Every floor stream is cut into consecutive records of ``record_s`` seconds; each record of a
vertical (z) channel gives a Sperling index with the vertical weighting, each record of a
lateral (y) channel one with the lateral weighting (``railtwin.comfort.sperling``:
seed 003 eq. 5 per line, the lines combined as GB 5599 does). Longitudinal (x) channels get
none: the Sperling weightings are defined for vertical and lateral motion only.

The record length is a stated assumption: 5 s holds 2.5 periods of the lowest weighted
frequency (0.5 Hz) and is the evaluation interval of EN 12299's comfort indices. A record
that spans a gap or a restart of its stream is dropped, not padded.

Each record is filed under the speed band of its mean speed (the comparison's bands,
``AnalysisConfig.compare_speed_band`` wide and centred on its multiples), so that measured
and twin are compared where they ran at the same speed; a record without odometry is filed
under no speed (NaN). Memory is fixed: a count, a sum and a maximum per (source, location,
axis, speed band).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from railtwin.analysis.speed import SpeedTrack
from railtwin.blocks import NS_PER_S, AccelBlock
from railtwin.comfort import Direction, sperling

#: Record length of one index (s), see the module docstring.
RECORD_S = 5.0
#: Weighting of each axis that has one.
WEIGHTING: dict[str, Direction] = {'z': 'vertical', 'y': 'lateral'}


@dataclass
class _Cell:
    records: int = 0
    total: float = 0.0
    largest: float = 0.0


@dataclass(frozen=True)
class RideRow:
    """The Sperling index of one floor channel in one speed band.

    Attributes:
        source: ``measured`` or ``sim``.
        location: Floor location.
        axis: ``z`` (vertical weighting) or ``y`` (lateral).
        speed_low: Lower edge of the speed band (m/s; NaN: records without odometry).
        speed_high: Upper edge (m/s).
        mean: Mean index over the band's records (1).
        max: Largest index of a record (1).
        records: Records of ``record_s`` seconds behind it.
    """

    source: str
    location: str
    axis: str
    speed_low: float
    speed_high: float
    mean: float
    max: float
    records: int

    @property
    def direction(self) -> Direction:
        """The weighting of the axis."""
        return WEIGHTING[self.axis]

    def as_dict(self) -> dict[str, object]:
        """JSON-ready fields (a missing speed as None)."""
        return {
            'source': self.source,
            'location': self.location,
            'axis': self.axis,
            'weighting': self.direction,
            'speed_low_mps': self.speed_low if math.isfinite(self.speed_low) else None,
            'speed_high_mps': self.speed_high if math.isfinite(self.speed_high) else None,
            'sperling_mean': self.mean,
            'sperling_max': self.max,
            'records': self.records,
        }


class _Recorder:
    """One floor stream's record in progress."""

    def __init__(self, block: AccelBlock, record_s: float) -> None:
        self.rate = block.sample_rate
        self.channels = block.channels
        self.columns = [i for i, a in enumerate(block.axes) if str(a) in WEIGHTING]
        self.axes = [str(block.axes[i]) for i in self.columns]
        self.size = max(2, round(record_s * block.sample_rate))
        self.next_index = block.first_sample_index
        self._parts: list[npt.NDArray[np.float32]] = []
        self._count = 0
        self.start_ns = block.stamp_ns

    def fits(self, block: AccelBlock) -> bool:
        """The block continues this stream (same rate and channels, no gap)."""
        return (
            block.sample_rate == self.rate
            and block.channels == self.channels
            and block.first_sample_index == self.next_index
        )

    def push(self, block: AccelBlock) -> list[tuple[int, int, npt.NDArray[np.float64]]]:
        """Add the block; the records it completes as (start ns, end ns, samples per column)."""
        out = []
        x = block.samples[:, self.columns]
        n = x.shape[0]
        at = 0
        while at < n:
            if not self._count:
                self.start_ns = block.stamp_ns + round(at * NS_PER_S / self.rate)
            take = min(self.size - self._count, n - at)
            self._parts.append(x[at : at + take])
            self._count += take
            at += take
            if self._count == self.size:
                end_ns = self.start_ns + round(self.size * NS_PER_S / self.rate)
                out.append((self.start_ns, end_ns, np.concatenate(self._parts).astype(np.float64)))
                self._parts, self._count = [], 0
        self.next_index = block.first_sample_index + n
        return out


class RideIndex:
    """Sperling indices of every floor stream, by source, location, axis and speed band.

    Args:
        speed_band: Width of a speed band (m/s).
        record_s: Record length of one index (s).
    """

    def __init__(self, speed_band: float, record_s: float = RECORD_S) -> None:
        self.speed_band = speed_band
        self.record_s = record_s
        self._recorders: dict[tuple[str, str], _Recorder] = {}
        self._cells: dict[tuple[str, str, str, int], _Cell] = {}
        self.last: dict[tuple[str, str, str], float] = {}

    def push(self, source: str, block: AccelBlock, speed: SpeedTrack) -> None:
        """Add one floor block of ``source``; complete records are indexed at once."""
        key = (source, block.location)
        rec = self._recorders.get(key)
        if rec is None or not rec.fits(block):
            rec = self._recorders[key] = _Recorder(block, self.record_s)  # a gap drops the partial record
        if not rec.columns:
            return
        for start_ns, end_ns, x in rec.push(block):
            v = speed.over(start_ns, end_ns).mean
            band = math.floor(v / self.speed_band + 0.5) if math.isfinite(v) else -1  # as the comparison
            for column, axis in enumerate(rec.axes):
                samples = x[:, column]
                if not np.all(np.isfinite(samples)):
                    continue  # a NaN or an overflow in the record: no index rather than a wrong one
                wz = sperling(samples, rec.rate, WEIGHTING[axis])
                cell = self._cells.setdefault((source, block.location, axis, band), _Cell())
                cell.records += 1
                cell.total += wz
                cell.largest = max(cell.largest, wz)
                self.last[(source, block.location, axis)] = wz

    def drop_partial(self, source: str) -> None:
        """Forget the records in progress of a source (its time base starts again)."""
        for key in [k for k in self._recorders if k[0] == source]:
            del self._recorders[key]

    def rows(self) -> list[RideRow]:
        """Every (source, location, axis, speed band) with a record, ordered by location, axis, speed."""
        out = []
        for (source, location, axis, band), c in self._cells.items():
            low = max(0.0, (band - 0.5) * self.speed_band) if band >= 0 else math.nan
            high = (band + 0.5) * self.speed_band if band >= 0 else math.nan
            out.append(
                RideRow(
                    source,
                    location,
                    axis,
                    low,
                    high,
                    c.total / c.records,
                    c.largest,
                    c.records,
                )
            )
        return sorted(out, key=lambda r: (r.location, r.axis, _order(r.speed_low), r.source))


def _order(speed: float) -> float:
    return speed if math.isfinite(speed) else -1.0
