"""Per-location ring buffer of one stream, with its data-quality bookkeeping.

A stream is the sequence of AccelBlocks of one (source, location). The buffer keeps the
last ``capacity`` samples of every channel (bounded memory); bad samples (NaN, Inf or
clipped) are stored as 0, so that the FFT of a window stays finite, and remembered per
channel as runs of sample indices (only the runs the buffer still holds are kept).

- A gap in ``first_sample_index`` (a lost block) starts a new contiguous run: no window
  may begin before the first sample after the gap.
- A block that goes back in time (index or stamp) is a time jump: ``feed`` reports it and
  the caller resets its state.
- The engine cuts windows that end on a grid of absolute time (multiples of the hop since the
  epoch, ``engine._aligned_end``), so that the windows of the measured and the twin streams of
  one location line up in time even when the twin joined later.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from railtwin.blocks import AccelBlock, sample_stamp_ns
from railtwin.layout import Axis

FeedResult = Literal['ok', 'gap', 'jump', 'restart']


@dataclass
class QualityCounters:
    """Counts of data-quality events of one stream (since the last reset).

    Attributes:
        blocks: Blocks received.
        samples: Samples received (per channel).
        gaps: Lost-block gaps detected.
        lost_samples: Samples missing in those gaps.
        nonfinite_samples: NaN or Inf samples (all channels).
        clipped_samples: Clipped samples (all channels).
        skipped_windows: Channel windows not analysed because they held bad samples.
        gap_windows: Windows not analysed because they spanned a gap.
        time_jumps: Jumps back in time seen.
        restarts: Changes of channels or sampling rate (the stream was restarted).
    """

    blocks: int = 0
    samples: int = 0
    gaps: int = 0
    lost_samples: int = 0
    nonfinite_samples: int = 0
    clipped_samples: int = 0
    skipped_windows: int = 0
    gap_windows: int = 0
    time_jumps: int = 0
    restarts: int = 0

    def as_dict(self) -> dict[str, int]:
        """The counters as a plain dict (for JSON)."""
        return dict(vars(self))


class LocationStream:
    """The ring buffer of one (source, location) stream.

    Args:
        capacity: Samples kept per channel (the longest window); with ``capacity_s``, the
            capacity is instead ``capacity_s`` seconds at the stream's own sampling rate,
            set when the stream (re)starts.
        capacity_s: Seconds kept per channel, or None for a fixed ``capacity``.
        clip_level: |a| >= clip_level is clipped (m/s^2); None disables the level test.
        clip_run: Identical samples at the block extreme that count as clipping (1).
        clip_min_level: Flat tops below this magnitude are not clipping (m/s^2).
    """

    def __init__(
        self,
        *,
        capacity: int = 0,
        clip_level: float | None,
        clip_run: int,
        clip_min_level: float,
        capacity_s: float | None = None,
    ) -> None:
        self.capacity = capacity
        self.capacity_s = capacity_s
        self.clip_level = clip_level
        self.clip_run = clip_run
        self.clip_min_level = clip_min_level
        self.counters = QualityCounters()
        self.channels: tuple[int, ...] = ()
        self.axes: tuple[Axis, ...] = ()
        self.unavailable: tuple[int, ...] = ()
        self.sample_rate = 0.0
        self._buf: npt.NDArray[np.float32] = np.zeros((0, 0), dtype=np.float32)
        self._bad_runs: list[deque[list[int]]] = []  # per channel: [first, last] bad indices
        self._next_index: int | None = None
        self._last_stamp_ns = -1
        self._run_start = 0  # first index of the current contiguous run
        self.first_index = 0  # first index since the stream (re)started
        self.first_stamp_ns = 0  # stamp of that sample
        self._origin = (0, 0)  # (index, stamp_ns) of a reference sample of the current run
        self.last_block_stamp_ns: int | None = None

    @property
    def started(self) -> bool:
        """True once a block has been taken."""
        return self._next_index is not None

    @property
    def next_index(self) -> int:
        """Index of the next expected sample (0 before the first block)."""
        return self._next_index or 0

    @property
    def run_start(self) -> int:
        """First sample index of the current contiguous run."""
        return self._run_start

    def stamp_of(self, index: int) -> int:
        """Stamp of sample ``index`` of the current run (ns), from the run's reference sample."""
        ref_index, ref_ns = self._origin
        return sample_stamp_ns(ref_ns, index - ref_index, self.sample_rate)

    def feed(self, block: AccelBlock) -> FeedResult:
        """Append a block; 'jump' means the block went back in time and was not taken."""
        if self.started and (
            block.first_sample_index < self.next_index or block.stamp_ns < self._last_stamp_ns
        ):
            self.counters.time_jumps += 1
            return 'jump'
        result: FeedResult = 'ok'
        if not self.started or block.channels != self.channels or block.sample_rate != self.sample_rate:
            result = 'restart' if self.started else 'ok'
            self._start(block)
        elif block.first_sample_index > self.next_index:
            self.counters.gaps += 1
            self.counters.lost_samples += block.first_sample_index - self.next_index
            self._run_start = block.first_sample_index
            self._origin = (block.first_sample_index, block.stamp_ns)
            result = 'gap'
        self._write(block)
        return result

    def _start(self, block: AccelBlock) -> None:
        if self.started:
            self.counters.restarts += 1
        c = len(block.channels)
        self.channels = block.channels
        self.axes = block.axes
        self.unavailable = block.unavailable_channels
        self.sample_rate = block.sample_rate
        if self.capacity_s is not None:  # the buffer follows the stream's own rate
            self.capacity = max(1, math.ceil(self.capacity_s * block.sample_rate))
        self._buf = np.zeros((self.capacity, c), dtype=np.float32)
        self._bad_runs = [deque() for _ in range(c)]
        self._run_start = block.first_sample_index
        self.first_index = block.first_sample_index
        self.first_stamp_ns = block.stamp_ns
        self._origin = (block.first_sample_index, block.stamp_ns)
        self._next_index = block.first_sample_index

    def _write(self, block: AccelBlock) -> None:
        x = np.asarray(block.samples, dtype=np.float32)
        n = x.shape[0]
        bad = self._flag(x)
        if bad is not None:
            x = np.where(bad, np.float32(0.0), x)
            self._remember(bad, block.first_sample_index)
        if n > self.capacity:  # only the newest samples can ever be part of a window
            x = x[-self.capacity :]
        start = (block.first_sample_index + n - x.shape[0]) % self.capacity
        first = min(x.shape[0], self.capacity - start)
        self._buf[start : start + first] = x[:first]
        if first < x.shape[0]:
            self._buf[: x.shape[0] - first] = x[first:]
        self._next_index = block.next_index
        self._last_stamp_ns = block.stamp_ns
        self.last_block_stamp_ns = block.stamp_ns
        self.unavailable = block.unavailable_channels
        self.counters.blocks += 1
        self.counters.samples += n

    def _remember(self, bad: npt.NDArray[np.bool_], base: int) -> None:
        """Add the bad samples of a block (mask, first index ``base``) to the runs per channel."""
        oldest = base + bad.shape[0] - self.capacity
        for j in np.flatnonzero(bad.any(axis=0)):
            idx = np.flatnonzero(bad[:, j]) + base
            breaks = np.flatnonzero(np.diff(idx) > 1)
            firsts = np.concatenate([[idx[0]], idx[breaks + 1]])
            lasts = np.concatenate([idx[breaks], [idx[-1]]])
            runs = self._bad_runs[j]
            for a, b in zip(firsts.tolist(), lasts.tolist(), strict=True):
                if runs and runs[-1][1] + 1 >= a:
                    runs[-1][1] = b
                else:
                    runs.append([a, b])
            while runs and runs[0][1] < oldest:
                runs.popleft()

    def _flag(self, x: npt.NDArray[np.float32]) -> npt.NDArray[np.bool_] | None:
        """Mask of NaN/Inf and clipped samples, or None when there is none; counts them."""
        # The common case first, in one reduction: small samples cannot be clipped (a NaN makes
        # the peak NaN and an Inf makes it Inf, neither of which passes the test).
        peak = float(np.abs(x).max(initial=0.0))
        if peak < self.clip_min_level and (self.clip_level is None or peak < self.clip_level):
            return None
        finite = np.isfinite(x)
        all_finite = bool(finite.all())
        bad = ~finite
        if not all_finite:
            self.counters.nonfinite_samples += int(bad.sum())
        clipped = np.zeros_like(bad)
        if self.clip_level is not None:
            clipped |= finite & (np.abs(x) >= self.clip_level)
        if x.shape[0] >= self.clip_run:
            clipped |= self._flat_tops(x if all_finite else np.where(finite, x, np.float32(0.0)))
        self.counters.clipped_samples += int((clipped & ~bad).sum())
        out = bad | clipped
        return out if out.any() else None

    def _flat_tops(self, x: npt.NDArray[np.float32]) -> npt.NDArray[np.bool_]:
        """Samples in runs of ``clip_run`` identical values at the block extreme (|a| large)."""
        hi = x.max(axis=0)
        lo = x.min(axis=0)
        if hi.max() < self.clip_min_level and lo.min() > -self.clip_min_level:
            return np.zeros(x.shape, dtype=bool)
        at_top = ((x == hi) & (hi >= self.clip_min_level)) | ((x == lo) & (lo <= -self.clip_min_level))
        if not at_top.any():
            return np.zeros_like(at_top)
        # Runs of clip_run consecutive True values, by a moving sum over the run length.
        k = self.clip_run
        csum = np.concatenate(
            [np.zeros((1, x.shape[1]), dtype=np.int32), np.cumsum(at_top, axis=0, dtype=np.int32)]
        )
        full = (csum[k:] - csum[:-k]) == k  # run of k starting at row i
        mask = np.zeros_like(at_top)
        for shift in range(k):  # mark every sample of every full run
            mask[shift : shift + full.shape[0]] |= full
        return np.asarray(mask, dtype=bool)

    def window(self, end: int, length: int) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.bool_]] | None:
        """Samples (length, c) ending before index ``end`` and the channels holding bad samples.

        Returns None when the window reaches before the current run (a gap or the stream
        start) or beyond the newest sample.
        """
        start = end - length
        if start < self._run_start or end > self.next_index or length > self.capacity:
            return None
        bad = np.array([any(a < end and b >= start for a, b in runs) for runs in self._bad_runs], dtype=bool)
        i0 = start % self.capacity
        i1 = i0 + length
        if i1 <= self.capacity:
            return self._buf[i0:i1].copy(), bad
        split = self.capacity - i0
        data = np.concatenate([self._buf[i0:], self._buf[: length - split]]).astype(np.float32, copy=False)
        return data, bad
