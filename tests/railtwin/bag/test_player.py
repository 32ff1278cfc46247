"""The player core under a fake clock: order, timing, rate, pause, clock ticks, offset, loop."""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from railtwin.bag import BagWriter
from railtwin.bag.peek import peek_block
from railtwin.bag.player import Event, Player, PlayerOptions
from railtwin.errors import BagError
from railtwin.odometry import OdomSample

from .helpers import T0, block

MID = '/measured/floor/mid/accel'
FRONT = '/measured/floor/front/accel'
ODOM = '/measured/odom'
N_BLOCKS = 20  # 2 s of 200-sample blocks at 2 kHz


class FakeTime:
    """A clock that jumps forward when slept on, running scheduled actions on the way."""

    def __init__(self) -> None:
        self.t = 1000.0
        self.actions: list[tuple[float, Callable[[], None]]] = []

    def now(self) -> float:
        return self.t

    def at(self, t: float, action: Callable[[], None]) -> None:
        self.actions.append((t, action))
        self.actions.sort(key=lambda a: a[0])

    def sleep(self, dt: float) -> None:
        target = self.t + dt
        while self.actions and self.actions[0][0] <= target:
            when, action = self.actions.pop(0)
            self.t = max(self.t, when)
            action()
            return  # let the player recompute after a state change
        self.t = target


@pytest.fixture(scope='module')
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp('play') / 'run'
    with BagWriter(path) as w:
        for k in range(N_BLOCKS):
            w.write_block(MID, block(200 * k))
            w.write_block(FRONT, block(200 * k, location='floor/front'))
            for j in range(5):
                stamp = T0 + k * 100_000_000 + j * 20_000_000
                w.write_odom(ODOM, OdomSample(stamp, 0.0, 1.0))
    return path


def _run(bag: Path, fake: FakeTime, **options: object) -> list[Event]:
    player = Player(bag, PlayerOptions(**options), now=fake.now, sleep=fake.sleep)  # type: ignore[arg-type]
    return list(player.play())


def _messages(events: list[Event]) -> list[Event]:
    return [e for e in events if e.kind == 'message']


@pytest.mark.parametrize('rate', [1.0, 0.5, 4.0])
def test_messages_in_order_at_the_recorded_timing(bag: Path, rate: float) -> None:
    fake = FakeTime()
    start = fake.t
    msgs = _messages(_run(bag, fake, rate=rate, clock_rate=0))
    assert len(msgs) == 2 * N_BLOCKS + 5 * N_BLOCKS
    assert [m.log_ns for m in msgs] == sorted(m.log_ns for m in msgs)
    for m in msgs:
        assert m.deadline == pytest.approx(start + (m.log_ns - T0) / 1e9 / rate, abs=1e-9)
    assert fake.t == pytest.approx(start + (N_BLOCKS * 0.1 - 0.02) / rate, abs=1e-9)


def test_block_stamp_is_its_first_sample(bag: Path) -> None:
    for m in _messages(_run(bag, FakeTime(), topics=(MID,), clock_rate=0)):
        assert (
            m.stamp_ns
            == peek_block(m.data).stamp_ns
            == T0 + round(peek_block(m.data).first_sample_index * 5e5)
        )


def test_topic_selection_and_remap(bag: Path) -> None:
    msgs = _messages(_run(bag, FakeTime(), topics=(MID, ODOM), remap={MID: '/replay/mid'}, clock_rate=0))
    assert {m.topic for m in msgs} == {'/replay/mid', ODOM}


def test_clock_ticks_between_messages_follow_bag_time(bag: Path) -> None:
    fake = FakeTime()
    events = _run(bag, fake, rate=2.0, clock_rate=100.0, topics=(MID,))
    ticks = [e for e in events if e.kind == 'clock']
    # 0.95 s of wall time at 100 Hz, plus the initial tick
    assert len(ticks) == pytest.approx(96, abs=2)
    assert ticks[0].stamp_ns == T0
    values = [t.stamp_ns for t in ticks]
    assert values == sorted(values)
    for t in ticks:  # the clock shows the bag time at the tick: (wall - start) * rate
        assert t.stamp_ns == pytest.approx(T0 + (t.deadline - 1000.0) * 2.0 * 1e9, abs=1e6 * 20)


def test_pause_freezes_bag_time_and_resume_continues(bag: Path) -> None:
    fake = FakeTime()
    player = Player(bag, PlayerOptions(topics=(MID,), clock_rate=10.0), now=fake.now, sleep=fake.sleep)
    fake.at(1000.55, player.pause)
    fake.at(1003.55, player.resume)
    events = list(player.play())
    msgs = _messages(events)
    for m in msgs:
        offset = (m.log_ns - T0) / 1e9
        expected = 1000.0 + offset + (3.0 if offset > 0.55 else 0.0)
        assert m.deadline == pytest.approx(expected, abs=1e-6)
    paused = [e.stamp_ns for e in events if e.kind == 'clock' and 1000.6 < e.deadline < 1003.5]
    assert len(paused) >= 25  # the clock keeps ticking while paused ...
    assert set(paused) == {T0 + 550_000_000}  # ... at the frozen bag time


def test_a_held_publish_shifts_the_schedule_instead_of_a_burst(bag: Path) -> None:
    # The replay node's publish of message 5 waits 2 s for a subscriber (back-pressure).
    fake = FakeTime()
    player = Player(bag, PlayerOptions(topics=(MID,), clock_rate=10.0), now=fake.now, sleep=fake.sleep)
    events: list[Event] = []
    for event in player.play():
        events.append(event)
        if event.kind == 'message' and len(_messages(events)) == 5:
            fake.t += 2.0
            player.held(2.0)
    msgs = _messages(events)
    for k, m in enumerate(msgs):
        offset = (m.log_ns - T0) / 1e9
        assert m.deadline == pytest.approx(1000.0 + offset + (2.0 if k >= 5 else 0.0), abs=1e-6)
    # Bag time goes on from where the hold began: no clock value jumps over the held 2 s.
    ticks = [e.stamp_ns for e in events if e.kind == 'clock']
    assert max(b - a for a, b in itertools.pairwise(ticks)) <= 150_000_000


def test_set_rate_changes_speed_without_a_jump(bag: Path) -> None:
    fake = FakeTime()
    player = Player(bag, PlayerOptions(topics=(MID,), clock_rate=0), now=fake.now, sleep=fake.sleep)
    fake.at(1001.0, lambda: player.set_rate(4.0))
    msgs = _messages(list(player.play()))
    for m in msgs:
        offset = (m.log_ns - T0) / 1e9
        expected = 1000.0 + offset if offset <= 1.0 else 1001.0 + (offset - 1.0) / 4.0
        assert m.deadline == pytest.approx(expected, abs=1e-6)
    with pytest.raises(BagError, match='must be a number > 0'):
        player.set_rate(0.0)


def test_start_offset(bag: Path) -> None:
    fake = FakeTime()
    msgs = _messages(_run(bag, fake, start_offset=1.0, topics=(MID,), clock_rate=0))
    assert msgs[0].log_ns == T0 + 1_000_000_000
    assert msgs[0].deadline == pytest.approx(1000.0)
    assert len(msgs) == N_BLOCKS // 2


def test_loop_restarts_and_the_clock_jumps_back(bag: Path) -> None:
    fake = FakeTime()
    player = Player(
        bag, PlayerOptions(topics=(MID,), loop=True, clock_rate=5.0), now=fake.now, sleep=fake.sleep
    )
    events = []
    for e in player.play():
        events.append(e)
        if e.iteration == 2:
            player.stop()
    kinds = [e.kind for e in events]
    assert kinds.count('loop') == 2
    k = kinds.index('loop')
    assert events[k + 1].kind == 'clock'
    assert events[k + 1].stamp_ns == T0  # back at the start
    assert events[k - 1].stamp_ns > T0 + 1_800_000_000
    first_pass = [e for e in _messages(events) if e.iteration == 0]
    second = [e for e in _messages(events) if e.iteration == 1]
    assert [m.log_ns for m in second] == [m.log_ns for m in first_pass]


def test_start_paused_waits_for_resume(bag: Path) -> None:
    fake = FakeTime()
    player = Player(
        bag, PlayerOptions(topics=(MID,), start_paused=True, clock_rate=0), now=fake.now, sleep=fake.sleep
    )
    fake.at(1010.0, player.resume)
    msgs = _messages(list(player.play()))
    assert msgs[0].deadline == pytest.approx(1010.0)


@pytest.mark.parametrize(
    ('options', 'match'),
    [
        ({'rate': 0.0}, 'must be a number > 0'),
        ({'rate': -1.0}, 'must be a number > 0'),
        ({'rate': float('nan')}, 'must be a number > 0'),
        ({'start_offset': 99.0}, 'beyond the end'),
        ({'topics': ('/nope',)}, 'no topic /nope'),
        ({'clock_rate': -1.0}, 'clock rate'),
    ],
)
def test_bad_options(bag: Path, options: dict[str, object], match: str) -> None:
    with pytest.raises(BagError, match=match):
        Player(bag, PlayerOptions(**options))  # type: ignore[arg-type]


def test_real_time_and_stop_from_another_thread(bag: Path) -> None:
    # Real time: every message is scheduled at its bag time over the rate and never emitted
    # early (how late a loaded machine delivers it is not the player's schedule).
    player = Player(bag, PlayerOptions(rate=10.0, topics=(MID,), clock_rate=50.0))
    seen = [(e, time.monotonic()) for e in player.play()]
    msgs = [(e, t) for e, t in seen if e.kind == 'message']
    assert len(msgs) == N_BLOCKS
    first = msgs[0][0]
    for e, emitted in msgs:
        assert e.deadline == pytest.approx(first.deadline + (e.log_ns - first.log_ns) / 1e9 / 10.0, abs=1e-9)
        assert emitted >= e.deadline
    # stop() from another thread ends a wait at once: at 0.01x the second block is due 10 s
    # after the first; the stop comes when the first has been seen.
    slow = Player(bag, PlayerOptions(rate=0.01, topics=(MID,), clock_rate=0))
    first_seen = threading.Event()

    def stop_when_seen() -> None:
        if first_seen.wait(60):
            slow.stop()

    stopper = threading.Thread(target=stop_when_seen)
    stopper.start()
    got = []
    for e in slow.play():
        got.append(e)
        first_seen.set()
    ended = time.monotonic()
    stopper.join()
    assert len(_messages(got)) == 1
    assert ended < got[0].deadline + 0.1 / 0.01  # returned before the second block was due


def test_replay_into_the_recorder_reproduces_the_reference_bag(tmp_path: Path) -> None:
    """Player -> Recorder, as replay and record nodes would chain them: nothing lost or changed."""
    from railtwin.bag import BagReader, Recorder  # noqa: PLC0415

    ref = Path(__file__).resolve().parents[3] / 'bags' / 'suspended_monorail_reference'
    fake = FakeTime()
    player = Player(ref, PlayerOptions(rate=50.0, clock_rate=0), now=fake.now, sleep=fake.sleep)
    with Recorder(tmp_path / 'copy') as rec:
        for e in player.play():
            rec.write(e.topic, e.msgtype, e.log_ns, e.data, stamp_ns=e.stamp_ns)
    summary = rec.close()
    assert summary['lost_samples'] == 0
    assert all(t.get('repeated_blocks', 0) == 0 for t in summary['topics'].values())  # type: ignore[attr-defined]
    with BagReader(ref) as a, BagReader(tmp_path / 'copy') as b:
        assert a.message_counts == b.message_counts
        assert all(x == y for x, y in zip(a.raw_messages(), b.raw_messages(), strict=True))


def test_pause_and_resume_from_another_thread_in_real_time(bag: Path) -> None:
    """The real clock and a real second thread, driven by events rather than by timing: the
    controller pauses after the 5th message and resumes after 10 ticks at the frozen time."""
    player = Player(bag, PlayerOptions(rate=10.0, topics=(MID,), clock_rate=50.0))
    pause_now, resume_now, done = threading.Event(), threading.Event(), threading.Event()

    def controller() -> None:
        if pause_now.wait(30.0):
            player.pause()
        if resume_now.wait(30.0):
            player.resume()
        done.set()

    threading.Thread(target=controller, daemon=True).start()
    events: list[Event] = []
    frozen: list[int] = []
    paused_at = resumed_after = None
    for e in player.play():
        events.append(e)
        if e.kind == 'message' and len(_messages(events)) == 5:
            pause_now.set()
            paused_at = e.log_ns
        elif e.kind == 'clock' and player.paused and not resume_now.is_set():
            frozen.append(e.stamp_ns)
            if len(frozen) == 10:
                resume_now.set()
                resumed_after = len(events)
        assert len(events) < 10_000, 'the player never ended'
    assert done.wait(5.0)
    msgs = _messages(events)
    assert len(msgs) == N_BLOCKS  # nothing lost or repeated across the pause
    assert [m.log_ns for m in msgs] == sorted(m.log_ns for m in msgs)
    assert len(frozen) == 10
    assert len(set(frozen)) == 1  # the clock stood still while paused ...
    assert paused_at is not None
    assert resumed_after is not None
    assert frozen[0] >= paused_at
    # ... and held back exactly the blocks past the frozen time until the resume.
    assert all(m.log_ns <= frozen[0] for m in _messages(events[:resumed_after]))
    assert all(m.log_ns > frozen[0] for m in _messages(events[resumed_after:]))
    after = [e.stamp_ns for e in events if e.kind == 'clock' and e.stamp_ns > frozen[0]]
    assert after  # ... and went on from there after the resume: within one tick of bag time
    # (20 ms of wall at 10x = 0.2 s), where a jump over the pause would be 10 ticks (2 s).
    assert min(after) - frozen[0] <= 250_000_000


HOUR_NS = 3600 * 1_000_000_000


def test_a_gap_is_reported_and_skipped_unless_kept(tmp_path: Path) -> None:
    path = tmp_path / 'run'
    with BagWriter(path) as w:
        for k in range(2 * N_BLOCKS):
            stamp = T0 + k * 100_000_000 + HOUR_NS * (k >= N_BLOCKS)
            w.write(MID, 'railtwin_msgs/msg/AccelBlock', stamp, b'')
    fake = FakeTime()
    start = fake.t
    events = _run(path, fake, clock_rate=10.0)
    gaps = [e for e in events if e.kind == 'gap']
    assert len(gaps) == 1
    assert gaps[0].stamp_ns - gaps[0].log_ns == HOUR_NS + 100_000_000
    assert fake.t - start == pytest.approx(2 * N_BLOCKS * 0.1 - 0.2, abs=1e-6)  # no hour of waiting
    clock = [e.stamp_ns for e in events if e.kind == 'clock']
    assert clock == sorted(clock)  # the clock jumps forward across the gap, never back
    assert max(clock) > T0 + HOUR_NS
    fake = FakeTime()
    start = fake.t
    kept = _run(path, fake, clock_rate=0, keep_gaps=True)
    assert not [e for e in kept if e.kind == 'gap']
    assert fake.t - start == pytest.approx(3600 + 2 * N_BLOCKS * 0.1 - 0.1, abs=1e-6)
    assert len(_messages(kept)) == len(_messages(events)) == 2 * N_BLOCKS


def test_a_gap_threshold_must_be_positive(bag: Path) -> None:
    with pytest.raises(BagError, match='max gap'):
        Player(bag, PlayerOptions(max_gap=0.0))
