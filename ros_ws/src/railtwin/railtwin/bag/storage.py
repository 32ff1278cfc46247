"""Storage backends of :class:`railtwin.bag.writer.BagWriter`: how one storage file is written.

The writer owns everything the two formats share (the bag folder, the temporary name, the
topic table, counts, time range, flushing policy, ``custom_data`` and ``metadata.yaml``); a
backend only turns registered topics and messages into its file, like the storage plugins of
rosbag2 and rosbags:

- :class:`McapStorage` on the ``mcap`` package: chunked, zstd, the CRC32 of every chunk's
  uncompressed records and of the data section (checked by every reader, rosbags included),
  the full ros2msg definition of every type, and a copy of the metadata inside the file.
- :class:`Sqlite3Storage` on rosbags' sqlite3 plugin: rosbag2's own ``.db3`` layout. sqlite3
  has no per-record checksum; ``flush`` is a no-op (rosbags commits when the bag is closed),
  so it serves whole-bag writers (import, simulate), not crash-tolerant recording.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO, Protocol

from mcap.data_stream import RecordBuilder
from mcap.records import ChunkIndex
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Connection
from rosbags.rosbag2 import StoragePlugin, WriterError
from rosbags.rosbag2 import Writer as RosbagsWriter
from rosbags.typesys.base import TypesysError

from railtwin import __version__
from railtwin.bag.metadata import BagSummary, dump_yaml, metadata_dict
from railtwin.bag.typestore import typestore
from railtwin.errors import BagError

#: MCAP schema encoding, message encoding and profile of rosbag2.
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
PROFILE = 'ros2'


def msgdef_of(msgtype: str) -> tuple[str, str]:
    """(full ros2msg definition with dependencies, RIHS01 hash) of a known message type.

    Raises:
        BagError: The type store does not know the type.
    """
    store = typestore()
    try:
        msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
        return msgdef, store.hash_rihs01(msgtype)
    except (TypesysError, KeyError) as err:
        msg = f'unknown message type {msgtype!r} (not in the ROS 2 Jazzy type store nor railtwin_msgs)'
        raise BagError(msg) from err


class Storage(Protocol):
    """What :class:`BagWriter` asks of a storage backend."""

    #: Name of the storage file inside the bag folder.
    file_name: str

    def add_topic(self, topic: str, schema: Schema) -> None:
        """Register a topic before its first message."""

    def write(self, topic: str, log_time_ns: int, publish_time_ns: int, sequence: int, data: bytes) -> None:
        """Write one serialized message."""

    def flush(self) -> None:
        """Hand everything written so far to the operating system (a complete chunk)."""

    def close(self, summary: BagSummary) -> None:
        """Finish the file (its own summary and footer); ``metadata.yaml`` is the writer's job."""

    def abort(self) -> None:
        """Stop without finishing the file (as a crash would leave it)."""


class Schema:
    """How the messages of one topic are encoded.

    Attributes:
        msgtype: Type name (``pkg/msg/Name`` for ROS types; any name for others).
        definition: Schema text or bytes (ros2msg for CDR); empty for schemaless messages.
        encoding: Schema encoding (``ros2msg``, ``jsonschema``, ``protobuf``...; '' for none).
        message_encoding: Message encoding (``cdr``, ``json``, ``protobuf``...).
        type_hash: RIHS01 hash of a ROS type, or ''.
        channel_metadata: MCAP channel metadata to keep (None: rosbag2's for ROS types).
    """

    __slots__ = ('channel_metadata', 'definition', 'encoding', 'message_encoding', 'msgtype', 'type_hash')

    def __init__(
        self,
        msgtype: str,
        definition: bytes,
        *,
        encoding: str = SCHEMA_ENCODING,
        message_encoding: str = MESSAGE_ENCODING,
        type_hash: str = '',
        channel_metadata: dict[str, str] | None = None,
    ) -> None:
        self.channel_metadata = channel_metadata
        self.msgtype = msgtype
        self.definition = definition
        self.encoding = encoding
        self.message_encoding = message_encoding
        self.type_hash = type_hash

    @classmethod
    def ros(cls, msgtype: str, msgdef: str | None = None, type_hash: str = '') -> Schema:
        """A ROS 2 CDR type; its definition is looked up in the type store when None."""
        if msgdef is None:
            msgdef, type_hash = msgdef_of(msgtype)
        return cls(msgtype, msgdef.encode(), type_hash=type_hash)

    @property
    def is_ros(self) -> bool:
        """True for ROS 2 CDR messages with a ros2msg definition."""
        return self.message_encoding == MESSAGE_ENCODING and self.encoding == SCHEMA_ENCODING


class PackedChunkIndexes:
    """The chunk indexes of an MCAP file being written, each held as its serialized record.

    An MCAP summary lists every chunk, so a writer holds one index per chunk until the
    footer. The ``mcap`` writer holds them as ``ChunkIndex`` objects with a dict of message
    index offsets: about 4 kB per chunk with 45 channels, 14.7 MB for an hour of the
    recorder's one-second chunks, which was the recorder's memory growth in the one-hour
    soak. The record those objects become in the summary is 10 bytes per channel and about 80
    more, about 0.5 kB, so this holds the records instead and the summary is written from
    them unchanged (a test compares the files byte for byte).

    It takes the place of the writer's list: ``append`` is all the writer does with it while
    writing, and ``finish`` iterates it and calls ``write(builder)`` on each item.
    """

    def __init__(self) -> None:
        self._records = bytearray()
        self._count = 0

    def append(self, index: ChunkIndex) -> None:
        """Keep one chunk's index record."""
        builder = RecordBuilder()
        index.write(builder)
        self._records += builder.end()  # type: ignore[no-untyped-call]  # mcap is untyped here
        self._count += 1

    def __len__(self) -> int:
        """Chunks indexed."""
        return self._count

    def __iter__(self) -> Iterator[PackedChunkIndexes]:
        """What the writer writes in turn: one item here, which writes every record."""
        if self._count:
            yield self

    def write(self, builder: RecordBuilder) -> None:
        """Append every chunk index record, in chunk order, to the summary being built."""
        builder.write(self._records)

    @property
    def nbytes(self) -> int:
        """Bytes held for the records."""
        return len(self._records)


#: Where ``mcap.writer.Writer`` (1.x) keeps its chunk indexes (a name-mangled private list).
_WRITER_CHUNK_INDEXES = '_Writer__chunk_indices'


def pack_chunk_indexes(writer: McapWriter) -> bool:
    """Make ``writer`` hold its chunk indexes packed; False (and left as it is) if it cannot.

    Only a fresh writer is changed, and only if its private list is where version 1.x keeps
    it: another version of ``mcap`` writes a correct file with the memory it needs.
    """
    held = getattr(writer, _WRITER_CHUNK_INDEXES, None)
    if not isinstance(held, list) or held:
        return False
    setattr(writer, _WRITER_CHUNK_INDEXES, PackedChunkIndexes())
    return True


class McapStorage:
    """One MCAP file written with the ``mcap`` package (chunk and data CRCs on)."""

    def __init__(self, folder: Path, file_name: str, chunk_size: int) -> None:
        self.file_name = file_name
        try:
            self._file: BinaryIO = (folder / file_name).open('xb')
        except OSError as err:
            msg = f'{folder}: cannot create bag: {err.strerror or err}'
            raise BagError(msg) from err
        self._mcap = McapWriter(
            self._file,
            chunk_size=chunk_size,
            compression=CompressionType.ZSTD,
            enable_crcs=True,
            enable_data_crcs=True,
        )
        pack_chunk_indexes(self._mcap)
        self._mcap.start(profile=PROFILE, library=f'railtwin-{__version__}')
        self._file.flush()
        self._schemas: dict[tuple[str, str, bytes], int] = {}
        self._channels: dict[str, int] = {}

    def add_topic(self, topic: str, schema: Schema) -> None:
        """Register the schema (once per distinct definition) and the channel."""
        schema_id = 0  # MCAP: schemaless messages have schema id 0
        if schema.definition or schema.encoding:
            key = (schema.msgtype, schema.encoding, schema.definition)
            if key not in self._schemas:
                self._schemas[key] = self._mcap.register_schema(
                    schema.msgtype, schema.encoding, schema.definition
                )
            schema_id = self._schemas[key]
        # rosbag2 stores the offered QoS as YAML in the channel metadata; none is known here.
        metadata = schema.channel_metadata
        if metadata is None:
            metadata = {'offered_qos_profiles': ''} if schema.is_ros else {}
        self._channels[topic] = self._mcap.register_channel(
            topic, schema.message_encoding, schema_id, metadata=metadata
        )

    def write(self, topic: str, log_time_ns: int, publish_time_ns: int, sequence: int, data: bytes) -> None:
        """Add one message to the chunk in progress."""
        self._mcap.add_message(self._channels[topic], log_time_ns, data, publish_time_ns, sequence=sequence)

    def flush(self) -> None:
        """Close the chunk in progress and flush the file."""
        self._mcap.flush()  # type: ignore[no-untyped-call]  # mcap is untyped here

    def close(self, summary: BagSummary) -> None:
        """Write the summary section, the footer and rosbag2's copy of the metadata."""
        text = dump_yaml(metadata_dict(summary))
        self._mcap.add_metadata('rosbag2', {'serialized_metadata': text})
        self._mcap.finish()  # type: ignore[no-untyped-call]  # mcap is untyped here
        self._file.close()

    def abort(self) -> None:
        """Close the file as it is (no summary, no footer)."""
        self._file.close()


class Sqlite3Storage:
    """One rosbag2 sqlite3 database written with rosbags (into ``folder``, which it creates)."""

    def __init__(self, folder: Path, file_name: str) -> None:
        self.file_name = file_name
        self._folder = folder
        self._writer = RosbagsWriter(folder, version=9, storage_plugin=StoragePlugin.SQLITE3)
        try:
            self._writer.open()
        except (OSError, WriterError) as err:
            msg = f'{folder}: cannot create bag: {err}'
            raise BagError(msg) from err
        self._connections: dict[str, Connection] = {}

    def add_topic(self, topic: str, schema: Schema) -> None:
        """Add a connection; sqlite3 bags hold ROS 2 CDR messages only."""
        if not schema.is_ros:
            msg = f'{self._folder}: sqlite3 bags hold CDR messages; {topic} is {schema.message_encoding}'
            raise BagError(msg)
        self._connections[topic] = self._writer.add_connection(
            topic,
            schema.msgtype,
            msgdef=schema.definition.decode(),
            rihs01=schema.type_hash,
            typestore=typestore(),
        )

    def write(self, topic: str, log_time_ns: int, publish_time_ns: int, sequence: int, data: bytes) -> None:
        """Insert one message (rosbag2's sqlite3 layout keeps only the receive time)."""
        del publish_time_ns, sequence
        self._writer.write(self._connections[topic], log_time_ns, data)

    def flush(self) -> None:
        """Nothing to do: rosbags commits the database when it is closed."""

    def close(self, summary: BagSummary) -> None:
        """Commit; name the database file as the bag (rosbags names it after the folder)."""
        for key, value in summary.custom_data.items():
            self._writer.set_custom_data(key, value)
        self._writer.close()
        made = self._folder / f'{self._folder.name}.db3'
        if made.name != self.file_name:
            made.rename(self._folder / self.file_name)

    def abort(self) -> None:
        """Leave the database as it is."""
