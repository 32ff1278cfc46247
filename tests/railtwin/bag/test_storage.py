"""The MCAP backend's chunk indexes: the same file, in a fraction of the memory."""

from __future__ import annotations

import io
import tracemalloc

from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from railtwin.bag.storage import PackedChunkIndexes, pack_chunk_indexes

CHANNELS = 45  # the recorder's topic count with every trace topic, order of magnitude
CHUNKS = 400


class _Sink:
    """A file that keeps its bytes only if asked to (so that they are not counted as held)."""

    def __init__(self, keep: bool) -> None:
        self.kept = bytearray() if keep else None
        self.position = 0

    def write(self, data: bytes) -> int:
        if self.kept is not None:
            self.kept += data
        self.position += len(data)
        return len(data)

    def tell(self) -> int:
        return self.position

    def flush(self) -> None:
        """Nothing is buffered."""


def _write(packed: bool, keep: bool = True) -> tuple[bytes, int]:
    """An MCAP file of CHUNKS flushed chunks over CHANNELS channels (empty unless kept), and
    the bytes its writer still held after the last chunk (traced allocations)."""
    out = _Sink(keep)
    writer = McapWriter(
        out,  # type: ignore[arg-type]  # a file as far as the writer uses one
        chunk_size=1 << 20,
        compression=CompressionType.ZSTD,
        enable_data_crcs=True,
    )
    if packed:
        assert pack_chunk_indexes(writer)
    writer.start(profile='ros2', library='test')
    schema = writer.register_schema('std_msgs/msg/Empty', 'ros2msg', b'')
    channels = [writer.register_channel(f'/c{i}', 'cdr', schema) for i in range(CHANNELS)]
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    stamp = 0
    for _ in range(CHUNKS):
        for channel in channels:
            writer.add_message(channel, stamp, b'\x00\x01\x00\x00', stamp)
            stamp += 1000
        writer.flush()  # type: ignore[no-untyped-call]  # mcap is untyped here
    held = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    writer.finish()  # type: ignore[no-untyped-call]  # mcap is untyped here
    return bytes(out.kept or b''), held


def test_packed_indexes_write_the_same_file_byte_for_byte() -> None:
    plain, _ = _write(packed=False)
    packed, _ = _write(packed=True)
    assert packed == plain
    summary = make_reader(io.BytesIO(packed)).get_summary()
    assert summary is not None
    assert len(summary.chunk_indexes) == CHUNKS
    assert all(len(index.message_index_offsets) == CHANNELS for index in summary.chunk_indexes)


def test_packed_indexes_hold_a_fraction_of_the_memory() -> None:
    _, plain = _write(packed=False, keep=False)
    _, packed = _write(packed=True, keep=False)
    # The serialized record is 10 bytes per channel and about 80 more (~530 B here).
    assert packed < CHUNKS * (10 * CHANNELS + 200)
    assert packed < plain / 4


def test_only_a_fresh_writer_of_the_known_layout_is_changed() -> None:
    writer = McapWriter(io.BytesIO())
    writer.start()
    schema = writer.register_schema('s', 'ros2msg', b'')
    channel = writer.register_channel('/c', 'cdr', schema)
    writer.add_message(channel, 0, b'', 0)
    writer.flush()  # type: ignore[no-untyped-call]  # one chunk index held already
    assert not pack_chunk_indexes(writer)
    assert not pack_chunk_indexes(object())  # type: ignore[arg-type]  # not an mcap writer


def test_no_chunk_writes_no_record() -> None:
    holder = PackedChunkIndexes()
    assert len(holder) == 0
    assert list(holder) == []
