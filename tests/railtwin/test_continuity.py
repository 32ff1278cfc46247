"""Continuity accounting from first-sample indices: exact counts of lost and repeated samples."""

from __future__ import annotations

from railtwin.continuity import Arrival, ContinuityTracker, StreamContinuity


def test_contiguous_blocks_lose_nothing() -> None:
    s = StreamContinuity()
    arrivals = [s.observe(i * 100, 100) for i in range(50)]
    assert arrivals[0] is Arrival.FIRST
    assert set(arrivals[1:]) == {Arrival.CONTIGUOUS}
    assert (s.blocks, s.samples, s.lost_samples, s.gaps, s.next_index) == (50, 5000, 0, 0, 5000)


def test_lost_blocks_are_counted_exactly() -> None:
    s = StreamContinuity()
    kept = [i for i in range(100) if i % 7 != 3]  # every 7th block, from the 4th, is lost
    for i in kept:
        s.observe(i * 50, 50)
    lost_blocks = 100 - len(kept)
    assert s.lost_samples == lost_blocks * 50
    assert s.gaps == lost_blocks


def test_a_repeated_block_is_a_repeat_not_a_loss() -> None:
    s = StreamContinuity()
    for idx in (0, 100, 200, 100, 300):
        s.observe(idx, 100)
    assert s.repeats == 1
    assert s.lost_samples == 0
    assert s.next_index == 400


def test_going_back_to_zero_is_a_restart() -> None:
    t = ContinuityTracker()
    for idx in (0, 100, 200, 0, 100):
        t.observe('/a', idx, 100)
    stream = t.streams['/a']
    assert stream.restarts == 1
    assert stream.lost_samples == 0
    assert t.summary()['/a']['next_index'] == 200
