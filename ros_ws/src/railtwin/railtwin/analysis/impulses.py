"""Impulsive events at the bogies and axle boxes: wheels landing, guide wheels striking.

A monorail's wheel that lifts off lands with a blow on its axle or bogie; a guide or stabilising
wheel that crosses its clearance strikes its rail; a finger plate or a rail joint knocks every
axle in turn. What the accelerometers see of each is a burst of a few milliseconds far above
the vibration around it: a high crest factor. So, per sensor location and channel:

1. high-pass the signal (second-order Butterworth at ``highpass_hz``, state carried across
   blocks), so that gravity, a sensor's offset and the quasi-static lateral acceleration of a
   curve do not count;
2. keep a background mean square ``sigma^2``: an exponential average over ``background_s`` of
   the block mean squares, the flagged samples left out, so that an impact does not raise its
   own threshold;
3. flag a sample when ``|a| > crest * sigma`` and ``|a| > min_peak``; flags of one location
   (any channel) closer than ``merge_s`` together are one event, reported at its sample of
   the largest crest factor, with that channel and axis.

The threshold is a stated assumption: a crest factor of 6 is far beyond stationary vibration
(a sine has 1.41; a Gaussian process exceeds 6 sigma with probability 2e-9 per sample, once in
three days at 2 kHz) and is the usual line between vibration and shock in condition monitoring.
No detection runs during the first ``background_s`` of a stream or after a restart, while
sigma is being learnt.

The axis says what kind of blow it is: a lateral (y) impulse at a bogie is a guide or stable
wheel striking, a vertical (z) one a wheel landing or a joint. This module only detects and
locates; :class:`ImpulseEvent` carries the time, and the engine adds the distance along the run
from the odometry (``SpeedTrack.at``).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
import numpy.typing as npt

from railtwin.analysis.config import ImpulseConfig
from railtwin.analysis.iir import Biquad, butter2_highpass
from railtwin.blocks import AccelBlock
from railtwin.errors import RailtwinError

NS_PER_S = 1_000_000_000
#: Data scanned at a time (s): blocks are held until then (see ``ImpulseWatch.push``).
SCAN_S = 0.5
#: Slower streams are not searched: a blow of a few milliseconds falls between their samples.
MIN_RATE_HZ = 200.0


@dataclass(frozen=True)
class ImpulseEvent:
    """One impulsive event at a sensor location.

    Attributes:
        source: ``measured`` or ``sim``.
        location: Sensor location, e.g. ``bogie1/frame``.
        channel: Test-layout channel of the largest sample.
        axis: Its axis (``x``, ``y``, ``z``).
        stamp_ns: Time of the largest sample (ns).
        peak: The largest high-passed sample (m/s^2, signed).
        crest: ``|peak|`` over the background RMS (1).
        duration_s: From the first to the last flagged sample (s).
        distance_m: Distance along the run at ``stamp_ns`` (m; NaN without odometry).
        speed_mps: Speed then (m/s; NaN without odometry).
        seen_at: Every location that saw the same blow (within ``merge_s``), this one first;
            empty for the event of one location before :class:`ImpulseLog` groups it.
    """

    source: str
    location: str
    channel: int
    axis: str
    stamp_ns: int
    peak: float
    crest: float
    duration_s: float
    distance_m: float = math.nan
    speed_mps: float = math.nan
    seen_at: tuple[str, ...] = ()

    @property
    def kind(self) -> str:
        """What the axis says the blow was."""
        if self.axis == 'y':
            return 'lateral impact (a guide or stable wheel striking its rail)'
        if self.axis == 'z':
            return 'vertical impact (a wheel landing, a joint or finger plate)'
        return 'longitudinal impact (a coupler or a brake)'

    def sentence(self) -> str:
        """One line for people."""
        where = (
            f' at {self.distance_m:.1f} m, {self.speed_mps * 3.6:.1f} km/h'
            if math.isfinite(self.distance_m)
            else ''
        )
        return (
            f'{self.kind} at {self.location} (channel {self.channel}, {self.axis}), '
            f't={self.stamp_ns / NS_PER_S:.3f} s{where}: peak {self.peak:+.1f} m/s^2, '
            f'crest factor {self.crest:.1f}, {self.duration_s * 1e3:.1f} ms'
            + (f'; seen at {len(self.seen_at)} locations' if len(self.seen_at) > 1 else '')
        )

    def as_dict(self) -> dict[str, object]:
        """JSON-ready fields (NaN as None)."""
        return {
            'source': self.source,
            'location': self.location,
            'channel': self.channel,
            'axis': self.axis,
            'kind': self.kind,
            'time_s': self.stamp_ns / NS_PER_S,
            'peak_mps2': self.peak,
            'crest': self.crest,
            'duration_s': self.duration_s,
            'distance_m': self.distance_m if math.isfinite(self.distance_m) else None,
            'speed_mps': self.speed_mps if math.isfinite(self.speed_mps) else None,
            'seen_at': list(self.seen_at),
        }


@dataclass
class _Open:
    first: int  # sample index of the first flag
    last: int  # ... of the last flag
    peak_index: int
    peak: float
    crest: float
    column: int


class ImpulseWatch:
    """The impulse detector of one stream (source, location): blocks in, events out.

    Args:
        source: ``measured`` or ``sim`` (carried into the events).
        location: The stream's location.
        config: Thresholds.
    """

    def __init__(self, source: str, location: str, config: ImpulseConfig | None = None) -> None:
        self.source = source
        self.location = location
        self.config = config or ImpulseConfig()
        self.config.check()
        self._rate = 0.0
        self._channels: tuple[int, ...] = ()
        self._axes: tuple[str, ...] = ()
        self._open: _Open | None = None
        self._next_index = -1
        self._origin = (0, 0)  # (sample index, stamp ns) of the stream's time base
        self._ba: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] = (np.zeros(3), np.ones(3))
        self._filter: Biquad | None = None  # made at the first sample after a (re)start
        self._ms: npt.NDArray[np.float64] = np.zeros(0)
        self._last: npt.NDArray[np.float64] = np.zeros(0)  # last finite sample per channel
        self._learnt = 0  # background samples learnt since the start
        self._warmup = 1  # samples of background_s
        self._merge = 1  # samples of merge_s
        self._chunk = 1  # samples of SCAN_S
        self._blocks: list[npt.NDArray[np.float32]] = []  # held until SCAN_S of data
        self._held_samples = 0

    def push(self, block: AccelBlock) -> list[ImpulseEvent]:
        """Take one block; returns the events that ended (``merge_s`` without a flag) so far.

        Blocks are scanned ``SCAN_S`` of data at a time: most of the cost of a small block is
        per call, so an event is reported up to that much later.
        """
        n, columns = block.samples.shape
        if n == 0 or columns == 0:
            return []
        ended: list[ImpulseEvent] = []
        if (
            self._rate != block.sample_rate
            or block.channels != self._channels
            or block.first_sample_index != self._next_index
        ):
            ended += self._scan()  # what is held belongs to the stream before the break
            if self._open is not None:
                ended.append(self._event(self._open))
            self._start(block)
        self._next_index = block.first_sample_index + n
        self._blocks.append(block.samples)
        self._held_samples += n
        if self._held_samples >= self._chunk:
            ended += self._scan()
        return ended

    def _scan(self) -> list[ImpulseEvent]:
        """Search the blocks held for blows and learn the background from them."""
        if not self._blocks:
            return []
        first_index = self._next_index - self._held_samples
        x = self._held(np.concatenate(self._blocks).astype(np.float64))
        self._blocks, self._held_samples = [], 0
        if self._filter is None:  # the filter as if the first sample had always been there
            self._filter = Biquad(*self._ba, first=x[0])
        y = self._filter.run(x)
        cfg = self.config
        sigma = np.sqrt(self._ms)
        armed = self._learnt >= self._warmup
        level = np.maximum(cfg.crest * sigma, cfg.min_peak)
        flags = np.abs(y) > level if armed else np.zeros(y.shape, dtype=bool)
        rows = np.flatnonzero(flags.any(axis=1))
        ended: list[ImpulseEvent] = []
        if rows.size:
            ended += self._group(first_index, y, sigma, rows)
        self._learn(y, rows)
        if self._open is not None and self._next_index - 1 - self._open.last > self._merge:
            ended.append(self._event(self._open))
            self._open = None
        return ended

    def _learn(self, y: npt.NDArray[np.float64], rows: npt.NDArray[np.intp]) -> None:
        """Update the background from the samples not flagged (and not within merge_s of one)."""
        n = y.shape[0]
        if rows.size:
            hits = np.zeros(n + 1, dtype=np.int64)
            hits[rows + 1] = 1
            hits = np.cumsum(hits)
            i = np.arange(n)
            quiet = hits[np.minimum(n, i + self._merge + 1)] == hits[np.maximum(0, i - self._merge)]
            y = y[quiet]
        if not y.shape[0]:
            return
        ms = np.einsum('ij,ij->j', y, y) / y.shape[0]
        alpha = min(1.0, y.shape[0] / self._warmup)
        self._ms = ms if self._learnt == 0 else (1.0 - alpha) * self._ms + alpha * ms
        self._learnt += y.shape[0]

    def _held(self, x: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """The samples with every non-finite one replaced by the channel's last finite value.

        A NaN or an overflow is a data-quality fault (counted by the stream), not a blow: a
        zero in its place would be a step of the sensor's offset, which the filter rings on.
        """
        good = np.isfinite(x)
        if not good.all():
            x = np.vstack([self._last[None, :], x])
            good = np.vstack([np.ones((1, x.shape[1]), dtype=bool), good])
            rows = np.maximum.accumulate(np.where(good, np.arange(x.shape[0])[:, None], 0), axis=0)
            x = np.take_along_axis(x, rows, axis=0)[1:]
        self._last = x[-1].copy()
        return x

    def finish(self) -> list[ImpulseEvent]:
        """The events still held or open at the end of the stream."""
        out = self._scan()
        if self._open is not None:
            out.append(self._event(self._open))
            self._open = None
        return out

    def _start(self, block: AccelBlock) -> None:
        cfg = self.config
        fs = block.sample_rate
        if not (math.isfinite(fs) and fs >= MIN_RATE_HZ):
            msg = (
                f'/{self.source}/{self.location}: sample rate {fs} Hz is below {MIN_RATE_HZ} Hz for impulses'
            )
            raise RailtwinError(msg)
        self._rate = fs
        self._channels = block.channels
        self._axes = tuple(str(a) for a in block.axes)
        try:
            self._ba = butter2_highpass(cfg.highpass_hz, fs)
        except ValueError as err:
            msg = f'/{self.source}/{self.location}: impulse search: {err}'
            raise RailtwinError(msg) from err
        self._filter = None
        self._ms = np.zeros(len(block.channels))
        self._last = np.zeros(len(block.channels))
        self._learnt = 0
        self._warmup = max(1, round(cfg.background_s * fs))
        self._merge = max(1, round(cfg.merge_s * fs))
        self._chunk = max(1, round(SCAN_S * fs))
        self._origin = (block.first_sample_index, block.stamp_ns)
        self._open = None

    def _group(
        self, first_index: int, y: npt.NDArray[np.float64], sigma: npt.NDArray[np.float64], rows: np.ndarray
    ) -> list[ImpulseEvent]:
        """Merge the flagged rows of one block into the open event and new ones."""
        if rows.size == 0:
            return []
        ratio = np.abs(y[rows]) / np.maximum(sigma, 1e-12)
        columns = np.argmax(ratio, axis=1)
        crests = ratio[np.arange(rows.size), columns]
        indices = first_index + rows
        # Runs of flags with no gap longer than merge_s: one event each.
        cuts = np.flatnonzero(np.diff(indices) > self._merge) + 1
        ended: list[ImpulseEvent] = []
        for a, b in zip(np.r_[0, cuts].tolist(), np.r_[cuts, rows.size].tolist(), strict=True):
            k = a + int(np.argmax(crests[a:b]))
            column = int(columns[k])
            peak = _Open(
                int(indices[a]),
                int(indices[b - 1]),
                int(indices[k]),
                float(y[rows[k], column]),
                float(crests[k]),
                column,
            )
            ev = self._open
            if ev is not None and peak.first - ev.last > self._merge:
                ended.append(self._event(ev))
                ev = None
            if ev is None:
                self._open = peak
                continue
            ev.last = peak.last
            if peak.crest > ev.crest:
                ev.peak, ev.peak_index, ev.crest, ev.column = peak.peak, peak.peak_index, peak.crest, column
        return ended

    def _event(self, ev: _Open) -> ImpulseEvent:
        index0, stamp0 = self._origin
        stamp = stamp0 + round((ev.peak_index - index0) * NS_PER_S / self._rate)
        return ImpulseEvent(
            self.source,
            self.location,
            self._channels[ev.column],
            self._axes[ev.column],
            int(stamp),
            ev.peak,
            ev.crest,
            (ev.last - ev.first) / self._rate,
        )


class Locator(Protocol):
    """Where the vehicle was: ``SpeedTrack.at``."""

    def at(self, stamp_ns: int) -> tuple[float, float]:
        """(distance (m), speed (m/s)) at an instant."""
        ...


class ImpulseLog:
    """The impulses of one source: the locations' events grouped into blows, located, counted.

    One blow reaches every sensor of the car within a few milliseconds, and each location's
    watch reports it when it scans its own stream past it (``SCAN_S`` at a time), so the
    events of one blow arrive up to ``SCAN_S`` apart. :meth:`add` holds them; :meth:`take`
    groups what is older than ``hold_s`` of data: events closer than ``merge_s`` are one blow,
    reported as the event of the location where it stood out most (largest crest) with every
    location in ``seen_at``, its distance and speed from the odometry.

    Args:
        config: Thresholds (``merge_s``, ``max_events``).
        hold_s: Data time an event waits for the other locations' events of its blow (s).
    """

    def __init__(self, config: ImpulseConfig, hold_s: float = 2 * SCAN_S) -> None:
        self.config = config
        self.hold_ns = round(hold_s * NS_PER_S)
        self.count = 0
        self.by_location: dict[str, int] = {}
        self.by_axis: dict[str, int] = {}
        self.last: ImpulseEvent | None = None
        self._pending: list[ImpulseEvent] = []
        self._ready: list[ImpulseEvent] = []  # grouped by settle, not taken yet
        self._largest: list[tuple[float, int, ImpulseEvent]] = []  # min-heap by crest

    def add(self, events: list[ImpulseEvent]) -> None:
        """Hold events of any location (any order)."""
        self._pending += events

    def take(self, latest_ns: int | None, where: Locator) -> list[ImpulseEvent]:
        """The blows complete by ``latest_ns`` (data time; None: all held), in time order."""
        ready, self._ready = self._ready, []
        if not self._pending:
            return ready
        self._pending.sort(key=lambda e: e.stamp_ns)
        merge = round(self.config.merge_s * NS_PER_S)
        cut = len(self._pending) if latest_ns is None else 0
        if latest_ns is not None:
            while cut < len(self._pending) and self._pending[cut].stamp_ns <= latest_ns - self.hold_ns:
                cut += 1
            # A blow still growing at the cut stays whole in the pending list.
            while 0 < cut < len(self._pending) and (
                self._pending[cut].stamp_ns - self._pending[cut - 1].stamp_ns <= merge
            ):
                cut -= 1
        complete, self._pending = self._pending[:cut], self._pending[cut:]
        blows: list[list[ImpulseEvent]] = []
        for ev in complete:
            if blows and ev.stamp_ns - blows[-1][-1].stamp_ns <= merge:
                blows[-1].append(ev)
            else:
                blows.append([ev])
        return ready + [self._record(group, where) for group in blows]

    def settle(self, where: Locator) -> None:
        """Group and locate everything held now: the source's time base is about to change.

        The next :meth:`take` returns it.
        """
        self._ready = self.take(None, where)

    def _record(self, group: list[ImpulseEvent], where: Locator) -> ImpulseEvent:
        main = max(group, key=lambda e: e.crest)
        seen = (main.location, *dict.fromkeys(e.location for e in group if e.location != main.location))
        distance, speed = where.at(main.stamp_ns)
        blow = replace(main, distance_m=distance, speed_mps=speed, seen_at=seen)
        self.count += 1
        self.by_location[main.location] = self.by_location.get(main.location, 0) + 1
        self.by_axis[main.axis] = self.by_axis.get(main.axis, 0) + 1
        self.last = blow
        item = (blow.crest, self.count, blow)
        if len(self._largest) < self.config.max_events:
            heapq.heappush(self._largest, item)
        else:
            heapq.heappushpop(self._largest, item)
        return blow

    @property
    def largest(self) -> list[ImpulseEvent]:
        """The ``max_events`` blows of the largest crest factor so far, in time order."""
        return sorted((item[2] for item in self._largest), key=lambda e: e.stamp_ns)

    def summary(self) -> dict[str, object]:
        """Counts for JSON and diagnostics."""
        return {'count': self.count, 'by_location': dict(self.by_location), 'by_axis': dict(self.by_axis)}
