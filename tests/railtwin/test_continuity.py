"""Continuity accounting from first-sample indices: exact counts of lost and repeated samples.

(The block-level cases of StreamCheck, gaps filled out of order and restarts, are in
tests/railtwin/bag/test_recorder.py, where the recorder uses it.)
"""

from __future__ import annotations

from railtwin.continuity import ContinuityTracker, StreamCheck


def test_contiguous_blocks_lose_nothing() -> None:
    s = StreamCheck()
    for i in range(50):
        s.add(i * 100, 100)
    assert (s.blocks, s.samples, s.lost_samples, s.lost_blocks, s.next_index) == (50, 5000, 0, 0, 5000)


def test_lost_blocks_are_counted_exactly() -> None:
    s = StreamCheck()
    kept = [i for i in range(100) if i % 7 != 3]  # every 7th block, from the 4th, is lost
    for i in kept:
        s.add(i * 50, 50)
    lost_blocks = 100 - len(kept)
    assert s.lost_samples == lost_blocks * 50
    assert s.lost_blocks == lost_blocks


def test_a_repeated_block_is_a_repeat_not_a_loss() -> None:
    s = StreamCheck()
    for idx in (0, 100, 200, 100, 300):
        s.add(idx, 100)
    assert s.repeated_blocks == 1
    assert s.lost_samples == 0
    assert s.next_index == 400


def test_the_tracker_keeps_one_check_per_topic() -> None:
    t = ContinuityTracker()
    for idx in (0, 100, 200, 0, 100):
        t.add('/a', idx, 100)
    t.add('/b', 500, 100)
    summary = t.summary()
    assert summary['/a']['restarts'] == 1
    assert summary['/a']['next_index'] == 200
    assert summary['/b']['next_index'] == 600
    assert t.lost_samples == 0
