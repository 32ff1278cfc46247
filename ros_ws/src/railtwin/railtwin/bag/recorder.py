"""The recorder core: what the record node feeds with every message it receives.

The node only hands over ``(topic, msgtype, receive time, CDR bytes)``; this class writes
them to an MCAP bag (chunked, zstd, CRCs; see :mod:`railtwin.bag.writer`), flushes a
chunk at least every ``flush_interval`` seconds or ``chunk_size`` bytes so a killed
process loses at most the chunk in progress, and checks every ``AccelBlock`` stream for
lost, repeated and out-of-order blocks through ``first_sample_index`` (header only, the
samples are not deserialized).

The bag is written straight into its folder (a recording must survive a crash where it
is); ``metadata.yaml`` appears only when :meth:`Recorder.close` ran, so a folder without
it is an interrupted recording: ``railtwin bag recover`` turns it into a valid bag.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Self

from railtwin.bag.peek import peek_block
from railtwin.bag.writer import CHUNK_SIZE, FLUSH_INTERVAL_S, BagWriter
from railtwin.blocks import NS_PER_S
from railtwin.continuity import StreamCheck
from railtwin.errors import BagError
from railtwin.topics import ACCEL_BLOCK_TYPE

#: custom_data key of the recorder summary.
SUMMARY_KEY = 'railtwin.recorder_summary'
#: The recorder's chunk size (bytes, uncompressed). The mcap writer keeps an index record of
#: every chunk in memory until the summary is written at the end (measured: 1.4 kB a chunk with
#: 14 channels), so the recorder's memory grows with its chunk count. Chunks larger than the
#: data of one flush interval make that one chunk a second (5 MB an hour) even at 10x, where the
#: twin's 13 streams are 1.13 MB/s (the one-hour soak) and 1 MiB chunks closed about two a second
#: (one by size, one by the flush). Durability is unchanged: the flush interval closes a chunk.
RECORDER_CHUNK_SIZE = 8 * CHUNK_SIZE


@dataclass
class TopicStats:
    """Messages of one topic."""

    msgtype: str
    messages: int = 0
    bytes: int = 0
    first_ns: int = 0
    last_ns: int = 0
    check: StreamCheck | None = None


class Recorder:
    """Writes the messages a record node receives and checks the block streams.

    Args:
        folder: Bag folder to create; must not exist.
        chunk_size: Close a chunk at this many uncompressed bytes.
        flush_interval: Close the chunk and flush the file at least this often (s).
        clock: Monotonic time source (s) for the flush interval; injectable for tests.
        metadata: Key-value pairs for the bag's ``custom_data``.
    """

    def __init__(
        self,
        folder: Path | str,
        *,
        chunk_size: int = RECORDER_CHUNK_SIZE,
        flush_interval: float = FLUSH_INTERVAL_S,
        clock: Callable[[], float] = time.monotonic,
        metadata: dict[str, str] | None = None,
    ) -> None:
        self.folder = Path(folder)
        if self.folder.exists():
            msg = f'{self.folder}: exists already, not overwriting'
            raise BagError(msg)
        self._writer = BagWriter(
            self.folder, in_place=True, chunk_size=chunk_size, flush_interval=flush_interval, clock=clock
        )
        self._writer.open()
        for key, value in (metadata or {}).items():
            self._writer.set_metadata(key, value)
        self._stats: dict[str, TopicStats] = {}
        self._closed = False
        self._wall_start = time.time()

    def __enter__(self) -> Self:
        """The recorder (already open)."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close cleanly."""
        self.close()

    def add_topic(self, topic: str, msgtype: str, *, msgdef: str | None = None, type_hash: str = '') -> None:
        """Register a topic ahead of its first message, optionally with its definition.

        Args:
            topic: Topic name.
            msgtype: Message type (``pkg/msg/Name``).
            msgdef: Full ros2msg definition (with dependencies) for a type the ROS 2 Jazzy
                type store and railtwin_msgs do not know; looked up when None.
            type_hash: RIHS01 hash that goes with ``msgdef``.

        Raises:
            BagError: Unknown type without a definition, or the topic has another type.
        """
        self._writer.add_topic(topic, msgtype, msgdef=msgdef, type_hash=type_hash)

    def write(
        self,
        topic: str,
        msgtype: str,
        receive_ns: int,
        data: bytes | memoryview,
        *,
        stamp_ns: int | None = None,
    ) -> None:
        """Record one message.

        Args:
            topic: Topic name.
            msgtype: Message type (``pkg/msg/Name``).
            receive_ns: Receive time (ns): the bag's log time.
            data: CDR bytes as received.
            stamp_ns: Publish time (ns) if known; ``receive_ns`` otherwise.
        """
        if self._closed:
            msg = f'{self.folder}: recorder is closed'
            raise BagError(msg)
        self._writer.write(topic, msgtype, receive_ns, data, publish_time_ns=stamp_ns)
        stats = self._stats.get(topic)
        if stats is None:
            check = StreamCheck() if msgtype == ACCEL_BLOCK_TYPE else None
            stats = self._stats[topic] = TopicStats(msgtype, first_ns=receive_ns, check=check)
        stats.messages += 1
        stats.bytes += len(data)
        stats.last_ns = receive_ns
        if stats.check is not None:
            try:
                head = peek_block(data)
            except BagError:
                stats.check.malformed += 1
            else:
                stats.check.add(head.first_sample_index, head.n_samples)

    def flush(self) -> None:
        """Close the chunk in progress now."""
        self._writer.flush()

    def flush_if_due(self) -> bool:
        """Close the chunk in progress if it holds messages older than the flush interval.

        Call it from a timer: a stream that pauses or ends is then durable within the interval too.
        """
        return self._writer.flush_if_due()

    def summary(self) -> dict[str, object]:
        """Messages, bytes and block continuity per topic, as plain data."""
        topics: dict[str, object] = {}
        for name, s in self._stats.items():
            entry: dict[str, object] = {
                'msgtype': s.msgtype,
                'messages': s.messages,
                'bytes': s.bytes,
                'first_ns': s.first_ns,
                'last_ns': s.last_ns,
            }
            if s.check is not None:
                entry.update(s.check.to_dict())
            topics[name] = entry
        start = self._writer.start_ns
        end = self._writer.end_ns
        return {
            'path': str(self.folder),
            'closed': self._closed,
            'messages': sum(s.messages for s in self._stats.values()),
            'bytes': sum(s.bytes for s in self._stats.values()),
            'start_ns': start,
            'end_ns': end,
            'duration_s': (end - start) / NS_PER_S if start is not None and end is not None else 0.0,
            'flushes': self._writer.flushes,
            'lost_samples': sum(s.check.lost_samples for s in self._stats.values() if s.check),
            'lost_blocks': sum(s.check.lost_blocks for s in self._stats.values() if s.check),
            'topics': topics,
        }

    def close(self) -> dict[str, object]:
        """Finish the bag (summary stored in ``custom_data``); returns the summary."""
        if not self._closed:
            self._closed = True
            self._writer.set_metadata(SUMMARY_KEY, json.dumps(self.summary(), sort_keys=True))
            self._writer.close()
        return self.summary()
