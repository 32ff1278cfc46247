"""Continuity of block streams: lost, repeated and out-of-order blocks from the sample index.

Every ``AccelBlock`` carries the index of its first sample, so a consumer knows exactly how many
samples it missed. :class:`StreamCheck` is what every consumer that counts them uses (the
recorder, the topic monitor); :class:`ContinuityTracker` keeps one per topic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

#: Gaps remembered per stream so that a late block can fill its gap (bounded memory).
MAX_OPEN_GAPS = 1024


@dataclass
class StreamCheck:
    """Continuity of one ``AccelBlock`` stream, from ``first_sample_index``.

    A block that starts after the expected index opens a gap (lost samples); a block that
    falls inside a remembered gap fills it (out of order, not lost); a block that starts
    before the expected index otherwise is a repetition; index 0 after data is a restart.
    """

    expected: int | None = None
    block_size: int = 0
    blocks: int = 0
    samples: int = 0
    repeated_blocks: int = 0
    out_of_order_blocks: int = 0
    restarts: int = 0
    malformed: int = 0
    gaps: list[list[int]] = field(default_factory=list)
    forgotten_lost_samples: int = 0
    forgotten_lost_blocks: int = 0

    def add(self, first: int, n: int) -> None:
        """Account for a block of ``n`` samples starting at sample ``first``."""
        self.blocks += 1
        self.samples += n
        self.block_size = n or self.block_size
        end = first + n
        if self.expected is None or first == self.expected:
            self.expected = end
        elif first > self.expected:
            self._open_gap(self.expected, first)
            self.expected = end
        elif first == 0:
            self.restarts += 1
            self.expected = end
        elif self._fill_gap(first, end):
            self.out_of_order_blocks += 1
        else:
            self.repeated_blocks += 1

    def _open_gap(self, start: int, end: int) -> None:
        self.gaps.append([start, end])
        if len(self.gaps) > MAX_OPEN_GAPS:
            old = self.gaps.pop(0)
            self.forgotten_lost_samples += old[1] - old[0]
            self.forgotten_lost_blocks += self._blocks_in(old[1] - old[0])

    def _fill_gap(self, start: int, end: int) -> bool:
        for k, (g0, g1) in enumerate(self.gaps):
            if start >= g0 and end <= g1:
                pieces = [[g0, start], [end, g1]]
                self.gaps[k : k + 1] = [p for p in pieces if p[1] > p[0]]
                return True
        return False

    def _blocks_in(self, samples: int) -> int:
        return math.ceil(samples / self.block_size) if self.block_size else 0

    @property
    def lost_samples(self) -> int:
        """Samples of the stream that never arrived."""
        return self.forgotten_lost_samples + sum(g1 - g0 for g0, g1 in self.gaps)

    @property
    def lost_blocks(self) -> int:
        """Blocks that never arrived (gap length over the block size, rounded up)."""
        return self.forgotten_lost_blocks + sum(self._blocks_in(g1 - g0) for g0, g1 in self.gaps)

    def to_dict(self) -> dict[str, int]:
        """The counters as plain data."""
        return {
            'blocks': self.blocks,
            'samples': self.samples,
            'lost_samples': self.lost_samples,
            'lost_blocks': self.lost_blocks,
            'repeated_blocks': self.repeated_blocks,
            'out_of_order_blocks': self.out_of_order_blocks,
            'restarts': self.restarts,
            'malformed_blocks': self.malformed,
        }

    @property
    def next_index(self) -> int | None:
        """First sample index expected next (None before the first block)."""
        return self.expected


@dataclass
class ContinuityTracker:
    """Continuity of many streams, keyed by topic."""

    streams: dict[str, StreamCheck] = field(default_factory=dict)

    def add(self, topic: str, first_index: int, n_samples: int) -> None:
        """Account for one block of ``topic``."""
        self.streams.setdefault(topic, StreamCheck()).add(first_index, n_samples)

    @property
    def lost_samples(self) -> int:
        """Samples lost over all streams."""
        return sum(s.lost_samples for s in self.streams.values())

    def summary(self) -> dict[str, dict[str, int | None]]:
        """Counters per topic (for JSON), with the next expected index."""
        return {
            topic: {**s.to_dict(), 'next_index': s.next_index} for topic, s in sorted(self.streams.items())
        }
