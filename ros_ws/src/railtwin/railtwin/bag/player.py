"""The player core: ROS-free playback scheduling for the replay node.

:meth:`Player.play` streams a bag (bounded memory: messages are read as they are due) and
yields :class:`Event` records at the moment they are due: messages in recorded order with
the recorded timing (bag log time; for an ``AccelBlock`` the stamp is its first sample),
and clock ticks (the bag time to publish on ``/clock``) at ``clock_rate`` per wall second
in between. The node publishes each event as it comes; it may call :meth:`Player.pause`,
:meth:`Player.resume`, :meth:`Player.set_rate` and :meth:`Player.stop` from any thread.

Time model: while playing, bag time ``p(w) = p0 + (w - w0) * rate`` for wall time ``w``;
pausing freezes ``p``; resuming and rate changes re-anchor ``(w0, p0)`` at the current
position, so playback continues without a jump. A message with bag time ``T`` is due at
``w0 + (T - p0) / rate``. On loop the bag restarts, the clock jumps back to the start, and
an event of kind ``loop`` tells the consumer to reset.

Gaps: when the bag time of the next message is more than ``max_gap`` seconds after the previous
one (a recording paused for an hour, a DAQ that restarted), the player does not wait that long:
it yields an event of kind ``gap`` and re-anchors so that the message is due at once (the clock
jumps forward across the gap; the twin restarts there). ``keep_gaps`` keeps the wall-time wait
(``ros2 bag play`` does that).

Time is injectable: ``now`` gives wall time (s) and ``sleep`` waits; with the defaults
(``time.monotonic`` and a condition variable) a state change wakes a waiting player at once.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, NamedTuple

from railtwin.bag.peek import peek_block
from railtwin.bag.reader import BagReader
from railtwin.blocks import NS_PER_S
from railtwin.errors import BagError
from railtwin.follow import MAX_GAP_S
from railtwin.topics import ACCEL_BLOCK_TYPE

EventKind = Literal['message', 'clock', 'loop', 'gap']

#: Longest single wait while paused without a clock (s); a stop is noticed at least this often.
_IDLE_WAIT_S = 0.1


class Event(NamedTuple):
    """Something to publish now.

    Attributes:
        kind: ``message``, ``clock`` (publish ``stamp_ns`` on /clock), ``loop`` (restarted) or
            ``gap`` (a gap in bag time from ``log_ns`` to ``stamp_ns`` was skipped).
        deadline: Wall time (s, of the player's time source) the event was due.
        topic: Output topic (remapped); empty for clock and loop events.
        msgtype: Message type; empty for clock and loop events.
        stamp_ns: Message stamp (a block's first sample) or the clock value (ns).
        log_ns: Bag log time (ns) the event is scheduled by.
        data: CDR bytes; empty for clock and loop events.
        iteration: Loop iteration, from 0.
    """

    kind: EventKind
    deadline: float
    topic: str
    msgtype: str
    stamp_ns: int
    log_ns: int
    data: bytes
    iteration: int


#: Clock ticks per wall second (Hz) unless told otherwise: ``ros2 bag play --clock``'s own default.
#: Every ``use_sim_time`` node wakes for every tick: at 100 Hz the demo's /clock alone cost sim_node
#: 8.5 % and analysis_node 7 % of a core at 1x (make bench's nodes trial, 2026-12-15), and 40 Hz
#: still steps the clock by a quarter of a 0.1 s block at 1x.
DEFAULT_CLOCK_HZ = 40.0


@dataclass(frozen=True)
class PlayerOptions:
    """What and how to play.

    Attributes:
        topics: Topics to play (bag names); None for all.
        remap: Output name of bag topics (others keep their name).
        start_offset: Skip this much of the bag from its start (s).
        rate: Playback rate (> 0; 1 is real time, 0.5 half speed, 10 ten times faster).
        loop: Start again at the end.
        start_paused: Begin paused (resume() starts).
        clock_rate: Clock ticks per wall second (Hz); 0 for none.
        max_gap: A step in bag time longer than this (s) is a gap, skipped unless ``keep_gaps``.
        keep_gaps: Wait through gaps in wall time as the recording did.
    """

    topics: tuple[str, ...] | None = None
    remap: Mapping[str, str] = field(default_factory=dict)
    start_offset: float = 0.0
    rate: float = 1.0
    loop: bool = False
    start_paused: bool = False
    clock_rate: float = DEFAULT_CLOCK_HZ
    max_gap: float = MAX_GAP_S
    keep_gaps: bool = False

    def check(self) -> None:
        """Refuse impossible values."""
        _check_rate(self.rate)
        if not self.start_offset >= 0:
            msg = f'start offset {self.start_offset} s must be >= 0'
            raise BagError(msg)
        if not self.clock_rate >= 0:
            msg = f'clock rate {self.clock_rate} Hz must be >= 0'
            raise BagError(msg)
        if not (self.max_gap > 0 and self.max_gap < float('inf')):
            msg = f'max gap {self.max_gap} s must be a number > 0'
            raise BagError(msg)


def _check_rate(rate: float) -> None:
    if not (rate > 0 and rate < float('inf')):
        msg = f'playback rate {rate} must be a number > 0'
        raise BagError(msg)


class Player:
    """Schedules the playback of one bag.

    Args:
        path: The bag folder.
        options: What and how to play.
        now: Wall time source (s), monotonic.
        sleep: Waits the given time (s); None for a condition-variable wait that state
            changes interrupt (real time). Tests pass a fake that advances ``now``.

    Raises:
        BagError: Bad options, a bag that cannot be read, or unknown topics.
    """

    def __init__(
        self,
        path: Path | str,
        options: PlayerOptions | None = None,
        *,
        now: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] | None = None,
    ) -> None:
        self.path = Path(path)
        self.options = options or PlayerOptions()
        self.options.check()
        self._now = now
        self._sleep = sleep
        self._cond = threading.Condition()
        self._rate = self.options.rate
        self._paused = self.options.start_paused
        self._stopped = False
        with BagReader(self.path) as bag:  # fail early on a bad bag or unknown topics
            self.topics = dict(bag.topics)
            self.skipped = bag.skipped
            self.start_ns = bag.start_ns
            self.end_ns = bag.end_ns
        self._played = self.options.topics
        unknown = sorted(set(self.options.topics or ()) - set(self.topics))
        if unknown:
            msg = f'{self.path}: no topic {", ".join(unknown)} in the bag'
            raise BagError(msg)
        self.first_ns = self.start_ns + round(self.options.start_offset * NS_PER_S)
        if self.first_ns > self.end_ns:
            msg = f'{self.path}: start offset {self.options.start_offset} s is beyond the end of the bag'
            raise BagError(msg)
        self._w0 = 0.0
        self._p0 = self.first_ns

    def leave_out(self, topics: Iterable[str]) -> None:
        """Do not play these topics (bag names), e.g. of a type the consumer cannot publish."""
        dropped = set(topics)
        current = self.topics if self._played is None else self._played
        self._played = tuple(t for t in current if t not in dropped)

    # -- control, from any thread -------------------------------------------------

    @property
    def paused(self) -> bool:
        """True while paused."""
        return self._paused

    @property
    def rate(self) -> float:
        """The playback rate."""
        return self._rate

    def position_ns(self) -> int:
        """Bag time now (ns)."""
        with self._cond:
            return self._position(self._now())

    def pause(self) -> None:
        """Freeze bag time (idempotent)."""
        with self._cond:
            if not self._paused:
                self._anchor()
                self._paused = True
            self._cond.notify_all()

    def resume(self) -> None:
        """Continue from where playback was paused (idempotent)."""
        with self._cond:
            if self._paused:
                self._anchor()
                self._paused = False
            self._cond.notify_all()

    def set_rate(self, rate: float) -> None:
        """Change the rate without a jump in bag time.

        Raises:
            BagError: ``rate`` is not > 0.
        """
        _check_rate(rate)
        with self._cond:
            self._anchor()
            self._rate = float(rate)
            self._cond.notify_all()

    def held(self, seconds: float) -> None:
        """Shift the schedule by wall time a consumer held playback (a publish that waited).

        Playback then goes on at its rate from where it was, rather than catching up in a burst.
        """
        with self._cond:
            if not self._paused:
                self._w0 += seconds

    def stop(self) -> None:
        """End :meth:`play` at the next opportunity."""
        with self._cond:
            self._stopped = True
            self._cond.notify_all()

    # -- playback -------------------------------------------------------------------

    def play(self) -> Iterator[Event]:
        """Events as they become due, until the bag ends (or forever with loop) or stop()."""
        iteration = 0
        while not self._stopped:
            with self._cond:
                self._w0, self._p0 = self._now(), self.first_ns
            if iteration:
                yield Event('loop', self._w0, '', '', self.first_ns, self.first_ns, b'', iteration)
            if self._clock_period:
                yield Event('clock', self._w0, '', '', self.first_ns, self.first_ns, b'', iteration)
            yield from self._one_pass(iteration)
            if not self.options.loop:
                return
            iteration += 1

    @property
    def _clock_period(self) -> float:
        return 1.0 / self.options.clock_rate if self.options.clock_rate > 0 else 0.0

    def _one_pass(self, iteration: int) -> Iterator[Event]:
        next_tick = self._now() + self._clock_period if self._clock_period else float('inf')
        remap = self.options.remap
        max_gap_ns = None if self.options.keep_gaps else round(self.options.max_gap * NS_PER_S)
        previous: int | None = None
        with BagReader(self.path) as bag:
            for topic, msgtype, log_ns, data in bag.raw_messages(self._played):
                # Skip what lies before the offset; without one every message plays, even one before
                # the start that metadata.yaml claims (rosbag2's multi-file wbag test bag).
                if self.options.start_offset and log_ns < self.first_ns:
                    continue
                if max_gap_ns is not None and previous is not None and log_ns - previous > max_gap_ns:
                    yield self._skip_gap(previous, log_ns, iteration)
                previous = log_ns
                while True:
                    ready, due, next_tick, tick = self._wait_for(log_ns, next_tick)
                    if self._stopped:
                        return
                    if tick is not None:
                        yield Event('clock', tick[0], '', '', tick[1], tick[1], b'', iteration)
                    if ready:
                        break
                stamp = _stamp_of(msgtype, data, log_ns)
                yield Event(
                    'message', due, remap.get(topic, topic), msgtype, stamp, log_ns, bytes(data), iteration
                )

    def _skip_gap(self, previous: int, log_ns: int, iteration: int) -> Event:
        """Re-anchor bag time at ``log_ns`` so that it is due now; the event that reports it."""
        with self._cond:
            now = self._now()
            self._w0, self._p0 = now, log_ns
        return Event('gap', now, '', '', log_ns, previous, b'', iteration)

    def _wait_for(self, log_ns: int, next_tick: float) -> tuple[bool, float, float, tuple[float, int] | None]:
        """Wait until the message or the next clock tick is due, whichever is first.

        Returns:
            (message due now, its deadline, next tick deadline, (tick deadline, clock value) or None).
        """
        with self._cond:
            now = self._now()
            due = float('inf') if self._paused else self._w0 + (log_ns - self._p0) / NS_PER_S / self._rate
            if now >= due:
                return True, due, next_tick, None
            if now >= next_tick:
                tick = (next_tick, self._position(now))
                period = self._clock_period
                # after a long pause or stall, do not replay the missed ticks one by one
                return False, due, max(next_tick + period, now + period / 2), tick
            timeout = min(due, next_tick) - now
            if timeout == float('inf'):
                timeout = _IDLE_WAIT_S
            if self._sleep is None:
                self._cond.wait(timeout)
                return False, due, next_tick, None
        self._sleep(timeout)  # outside the lock: a fake sleep may call pause()/resume()
        return False, due, next_tick, None

    def _position(self, now: float) -> int:
        if self._paused:
            return self._p0
        return self._p0 + round((now - self._w0) * self._rate * NS_PER_S)

    def _anchor(self) -> None:
        now = self._now()
        self._p0 = self._position(now)
        self._w0 = now


def _stamp_of(msgtype: str, data: bytes | memoryview, log_ns: int) -> int:
    """A block's first-sample stamp; the log time for other messages (and broken blocks)."""
    if msgtype != ACCEL_BLOCK_TYPE:
        return log_ns
    try:
        return peek_block(data).stamp_ns
    except BagError:
        return log_ns
