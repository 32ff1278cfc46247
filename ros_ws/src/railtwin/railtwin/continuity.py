"""Continuity of block streams: lost, repeated and out-of-order blocks from the sample index.

Every ``AccelBlock`` carries the index of its first sample, so a consumer knows exactly how
many samples it missed. This tracker is what every consumer (monitor, recorder, analysis)
uses to count them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum


class Arrival(Enum):
    """How a block relates to the one before it on the same stream."""

    FIRST = 'first'
    CONTIGUOUS = 'contiguous'
    GAP = 'gap'  # samples were lost before this block
    REPEAT = 'repeat'  # the block (or part of it) was seen already
    RESTART = 'restart'  # the stream went back to an earlier index: a new run (loop, seek, restart)


@dataclass
class StreamContinuity:
    """Counts of one stream.

    Attributes:
        blocks: Blocks received.
        samples: Samples received.
        lost_samples: Samples missing between received blocks.
        gaps: Number of holes (one or more lost blocks each).
        repeats: Blocks that overlapped samples seen already.
        restarts: Times the stream started over at index 0 or jumped far back.
        next_index: First sample index expected next (None before the first block).
    """

    blocks: int = 0
    samples: int = 0
    lost_samples: int = 0
    gaps: int = 0
    repeats: int = 0
    restarts: int = 0
    next_index: int | None = None

    def observe(self, first_index: int, n_samples: int) -> Arrival:
        """Account for one block; returns how it arrived."""
        expected = self.next_index
        self.blocks += 1
        self.samples += n_samples
        if expected is None:
            self.next_index = first_index + n_samples
            return Arrival.FIRST
        if first_index == expected:
            self.next_index = expected + n_samples
            return Arrival.CONTIGUOUS
        if first_index > expected:
            self.lost_samples += first_index - expected
            self.gaps += 1
            self.next_index = first_index + n_samples
            return Arrival.GAP
        if first_index == 0 or first_index + n_samples <= expected - n_samples * 8:
            # Far behind: the producer started over (replay loop, seek, node restart).
            self.restarts += 1
            self.next_index = first_index + n_samples
            return Arrival.RESTART
        self.repeats += 1
        self.next_index = max(expected, first_index + n_samples)
        return Arrival.REPEAT


@dataclass
class ContinuityTracker:
    """Continuity of many streams, keyed by topic."""

    streams: dict[str, StreamContinuity] = field(default_factory=dict)

    def observe(self, topic: str, first_index: int, n_samples: int) -> Arrival:
        """Account for one block of ``topic``."""
        return self.streams.setdefault(topic, StreamContinuity()).observe(first_index, n_samples)

    @property
    def lost_samples(self) -> int:
        """Samples lost over all streams."""
        return sum(s.lost_samples for s in self.streams.values())

    def summary(self) -> dict[str, dict[str, int | None]]:
        """Counts per topic (for JSON)."""
        return {
            topic: {
                'blocks': s.blocks,
                'samples': s.samples,
                'lost_samples': s.lost_samples,
                'gaps': s.gaps,
                'repeats': s.repeats,
                'restarts': s.restarts,
                'next_index': s.next_index,
            }
            for topic, s in sorted(self.streams.items())
        }
