"""Time history of a run for the report: per stream an envelope (min, max, RMS) per time bucket.

Bounded memory over any run length: buckets start at ``bucket_s`` and, when a stream holds
``max_buckets``, neighbours are merged in pairs and the bucket length doubles (so a 20-minute
run at 0.25 s has at most 2048 buckets per channel, like a scope's peak-detect mode). Speeds
from odometry go into a trace of the same buckets (mean speed per bucket).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from railtwin.blocks import NS_PER_S, AccelBlock
from railtwin.odometry import OdomSample

F64 = npt.NDArray[np.float64]

#: Initial bucket length (s): 8 points per second show a 4 Hz beat's envelope.
BUCKET_S = 0.25
#: Most buckets kept per stream before merging pairs.
MAX_BUCKETS = 2048
#: Samples of a stream held before they are reduced into its envelope (bounded memory: 2 s of
#: three channels at 2 kHz are 48 kB).
PENDING_ROWS = 4096


@dataclass
class _Envelope:
    channels: tuple[int, ...]
    bucket_ns: int
    start_ns: int
    lo: list[F64] = field(default_factory=list)
    hi: list[F64] = field(default_factory=list)
    sq: list[F64] = field(default_factory=list)
    n: list[int] = field(default_factory=list)


@dataclass
class _Trace:
    bucket_ns: int
    start_ns: int
    total: list[float] = field(default_factory=list)
    n: list[int] = field(default_factory=list)


@dataclass(frozen=True)
class Envelope:
    """The envelope of one stream: bucket start times (s from the run start) and per channel values.

    Attributes:
        channels: Columns.
        t: Bucket start (s since the first data of the run), shape (B,).
        lo: Minimum (m/s^2), shape (B, C).
        hi: Maximum (m/s^2), shape (B, C).
        rms: RMS (m/s^2), shape (B, C).
    """

    channels: tuple[int, ...]
    t: F64
    lo: F64
    hi: F64
    rms: F64


class TimeHistory:
    """Envelopes of block streams and speed traces over a run."""

    def __init__(self, bucket_s: float = BUCKET_S, max_buckets: int = MAX_BUCKETS) -> None:
        self._bucket_ns = round(bucket_s * NS_PER_S)
        self._max = max_buckets
        self._env: dict[tuple[str, str], _Envelope] = {}
        self._speed: dict[str, _Trace] = {}
        self._pending: dict[tuple[str, str], list[AccelBlock]] = {}
        self._pending_rows: dict[tuple[str, str], int] = {}
        self.origin_ns: int | None = None

    def _origin(self, stamp_ns: int) -> int:
        if self.origin_ns is None:
            self.origin_ns = stamp_ns
        return self.origin_ns

    def add_block(self, source: str, block: AccelBlock) -> None:
        """Add a block of samples (its stamps are the sample times).

        Blocks wait per stream until PENDING_ROWS samples have come (or the envelope is read)
        and are then reduced together: the cost of a block was mostly call overhead.
        """
        origin = self._origin(block.stamp_ns)
        key = (source, block.location)
        env = self._env.get(key)
        if env is None or env.channels != block.channels:
            self._reduce(key)
            env = self._env[key] = _Envelope(block.channels, self._bucket_ns, origin)
        if block.n_samples == 0:
            return
        pending = self._pending.setdefault(key, [])
        pending.append(block)
        self._pending_rows[key] = rows = self._pending_rows.get(key, 0) + block.n_samples
        if rows >= PENDING_ROWS:
            self._reduce(key)

    def _reduce(self, key: tuple[str, str]) -> None:
        """Add the pending blocks of a stream to its envelope."""
        blocks = self._pending.pop(key, None)
        self._pending_rows.pop(key, None)
        if not blocks:
            return
        env = self._env[key]
        x = np.concatenate([b.samples for b in blocks]).astype(np.float64)
        t = _sample_times(blocks)
        while (t.max() - env.start_ns) // env.bucket_ns >= self._max:
            _merge_env(env)
        idx = ((t - env.start_ns) // env.bucket_ns).astype(np.int64)
        if (idx < 0).any():  # samples before the run's origin are not shown
            keep = idx >= 0
            x, idx = x[keep], idx[keep]
            if not idx.size:
                return
        _extend(env, int(idx.max()) + 1)
        # Each run of equal bucket index is reduced at once; a bucket met twice (a stream that
        # went back in time) is accumulated twice, as the reductions are order-free.
        starts = np.flatnonzero(np.concatenate(([True], idx[1:] != idx[:-1])))
        # Channel by row: reduceat then runs along contiguous rows, 3-4 times faster than down
        # three columns, with the same numbers (the same sums in the same order).
        xt = np.ascontiguousarray(x.T)
        squares = xt * xt
        if np.isnan(squares).any():
            squares[np.isnan(squares)] = 0.0  # NaN samples count, but add nothing (nansum)
        lo = np.fmin.reduceat(xt, starts, axis=1).T
        hi = np.fmax.reduceat(xt, starts, axis=1).T
        sq = np.add.reduceat(squares, starts, axis=1).T
        counts = np.diff(np.append(starts, idx.size)).tolist()
        for k, b in enumerate(idx[starts].tolist()):
            env.lo[b] = np.fmin(env.lo[b], lo[k])
            env.hi[b] = np.fmax(env.hi[b], hi[k])
            env.sq[b] = env.sq[b] + sq[k]
            env.n[b] += counts[k]

    def add_odom(self, source: str, odom: OdomSample) -> None:
        """Add one speed sample."""
        origin = self._origin(odom.stamp_ns)
        tr = self._speed.get(source)
        if tr is None:
            tr = self._speed[source] = _Trace(self._bucket_ns, origin)
        b = (odom.stamp_ns - tr.start_ns) // tr.bucket_ns
        if b < 0:
            return
        while b >= self._max:
            _merge_trace(tr)
            b = (odom.stamp_ns - tr.start_ns) // tr.bucket_ns
        while len(tr.n) <= b:
            tr.total.append(0.0)
            tr.n.append(0)
        tr.total[b] += abs(odom.speed)
        tr.n[b] += 1

    def envelope(self, source: str, location: str) -> Envelope | None:
        """The envelope of one stream, or None."""
        self._reduce((source, location))
        env = self._env.get((source, location))
        if env is None or not env.n:
            return None
        t, n, keep = self._buckets(env)
        rms = np.sqrt(np.asarray(env.sq)[keep] / n[keep, None])
        return Envelope(env.channels, t[keep], np.asarray(env.lo)[keep], np.asarray(env.hi)[keep], rms)

    def speed(self, source: str) -> tuple[F64, F64] | None:
        """(bucket start (s since the run start), mean speed (m/s)) of a source, or None."""
        tr = self._speed.get(source)
        if tr is None or not tr.n:
            return None
        t, n, keep = self._buckets(tr)
        return t[keep], np.asarray(tr.total)[keep] / n[keep]

    def _buckets(self, acc: _Envelope | _Trace) -> tuple[F64, F64, npt.NDArray[np.bool_]]:
        """(start of every bucket (s since the run start), samples in it, which hold any)."""
        n = np.asarray(acc.n, dtype=np.float64)
        origin = self.origin_ns or acc.start_ns
        return (acc.start_ns - origin + np.arange(n.size) * acc.bucket_ns) / NS_PER_S, n, n > 0


def _sample_times(blocks: list[AccelBlock]) -> F64:
    """The time of every sample of consecutive blocks (ns, float), block after block."""
    first = blocks[0]
    if all(b.n_samples == first.n_samples and b.sample_rate == first.sample_rate for b in blocks):
        offsets = np.arange(first.n_samples) * (NS_PER_S / first.sample_rate)
        stamps = np.array([b.stamp_ns for b in blocks], dtype=np.int64)
        return np.asarray((stamps[:, None] + offsets[None, :]).reshape(-1), dtype=np.float64)
    return np.concatenate([b.stamp_ns + np.arange(b.n_samples) * (NS_PER_S / b.sample_rate) for b in blocks])


def _extend(env: _Envelope, size: int) -> None:
    c = len(env.channels)
    while len(env.n) < size:
        env.lo.append(np.full(c, np.inf))
        env.hi.append(np.full(c, -np.inf))
        env.sq.append(np.zeros(c))
        env.n.append(0)


def _merge_env(env: _Envelope) -> None:
    pairs = range(0, len(env.n), 2)
    env.lo = [np.fmin(env.lo[i], env.lo[i + 1]) if i + 1 < len(env.n) else env.lo[i] for i in pairs]
    env.hi = [np.fmax(env.hi[i], env.hi[i + 1]) if i + 1 < len(env.n) else env.hi[i] for i in pairs]
    env.sq = [env.sq[i] + env.sq[i + 1] if i + 1 < len(env.n) else env.sq[i] for i in pairs]
    env.n = [env.n[i] + env.n[i + 1] if i + 1 < len(env.n) else env.n[i] for i in pairs]
    env.bucket_ns *= 2


def _merge_trace(tr: _Trace) -> None:
    pairs = range(0, len(tr.n), 2)
    tr.total = [tr.total[i] + (tr.total[i + 1] if i + 1 < len(tr.n) else 0.0) for i in pairs]
    tr.n = [tr.n[i] + (tr.n[i + 1] if i + 1 < len(tr.n) else 0) for i in pairs]
    tr.bucket_ns *= 2
