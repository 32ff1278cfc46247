"""A streaming rosbag2 MCAP writer on the ``mcap`` package: chunked, zstd, CRCs on.

Layout of what it writes (a rosbag2 bag folder)::

    <folder>/<name>.mcap     profile ros2; schemas ros2msg with every dependency
    <folder>/metadata.yaml   written by close(), so rosbags/AnyReader read the folder

Chunks are closed when they reach ``chunk_size`` bytes or when ``flush_interval`` seconds
have passed since the last flush (checked on every write), and the file is flushed to the
operating system then, so a process killed with SIGKILL loses at most the chunk in
progress; ``railtwin bag recover`` salvages the rest. Every chunk carries the CRC32 of its
uncompressed records and the data section its CRC, so corruption is detected on reading.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import BinaryIO, Self

from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.typesys.base import TypesysError

from railtwin import __version__
from railtwin.bag.metadata import BagSummary, TopicInfo, dump_yaml, metadata_dict, write_metadata
from railtwin.bag.typestore import typestore
from railtwin.errors import BagError

#: Default chunk size (bytes, uncompressed) and flush interval (s).
CHUNK_SIZE = 1024 * 1024
FLUSH_INTERVAL_S = 1.0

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


class McapBagWriter:
    """Writes one rosbag2 MCAP bag folder message by message.

    Args:
        folder: Bag folder to create; must not exist (its parent must).
        file_name: Name of the ``.mcap`` file (default ``<folder name>.mcap``).
        chunk_size: Close a chunk when its uncompressed records exceed this (bytes).
        flush_interval: Close the chunk and flush the file at least this often (s); None
            to flush only by size.
        clock: Monotonic time source (s) for the flush interval; injectable for tests.
    """

    def __init__(
        self,
        folder: Path | str,
        *,
        file_name: str | None = None,
        chunk_size: int = CHUNK_SIZE,
        flush_interval: float | None = FLUSH_INTERVAL_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.folder = Path(folder)
        self.file_name = file_name or f'{self.folder.name}.mcap'
        if chunk_size < 1:
            msg = f'{self.folder}: chunk size {chunk_size} must be >= 1 byte'
            raise BagError(msg)
        self.chunk_size = chunk_size
        self.flush_interval = flush_interval
        self._clock = clock
        self._file: BinaryIO | None = None
        self._mcap: McapWriter | None = None
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._topics: dict[str, TopicInfo] = {}
        self.counts: dict[str, int] = {}
        self.custom_data: dict[str, str] = {}
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self._last_flush = 0.0
        self.flushes = 0

    @property
    def mcap_path(self) -> Path:
        """Path of the ``.mcap`` file."""
        return self.folder / self.file_name

    def open(self) -> None:
        """Create the folder and the MCAP file and write its header."""
        try:
            self.folder.mkdir()
            self._file = self.mcap_path.open('xb')
        except OSError as err:
            msg = f'{self.folder}: cannot create bag: {err.strerror or err}'
            raise BagError(msg) from err
        self._mcap = McapWriter(
            self._file,
            chunk_size=self.chunk_size,
            compression=CompressionType.ZSTD,
            enable_crcs=True,
            enable_data_crcs=True,
        )
        self._mcap.start(profile=PROFILE, library=f'railtwin-{__version__}')
        self._file.flush()
        self._last_flush = self._clock()

    def __enter__(self) -> Self:
        """Open the bag."""
        self.open()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close cleanly (also after an error: what was written stays readable)."""
        self.close()

    def add_topic(self, topic: str, msgtype: str, *, msgdef: str | None = None, type_hash: str = '') -> int:
        """Register a topic (idempotent); returns its MCAP channel id.

        Args:
            topic: Topic name.
            msgtype: Message type, e.g. ``sensor_msgs/msg/Imu``.
            msgdef: Full ros2msg definition; looked up in the type store when None.
            type_hash: RIHS01 hash that goes with ``msgdef``.

        Raises:
            BagError: The topic exists with another type, or the type is unknown.
        """
        known = self._channels.get(topic)
        if known is not None:
            if known[1] != msgtype:
                msg = f'{self.folder}: topic {topic} is {known[1]}, not {msgtype}'
                raise BagError(msg)
            return known[0]
        writer = self._require()
        if msgdef is None:
            msgdef, type_hash = msgdef_of(msgtype)
        schema_id = self._schemas.get(msgtype)
        if schema_id is None:
            schema_id = writer.register_schema(msgtype, SCHEMA_ENCODING, msgdef.encode())
            self._schemas[msgtype] = schema_id
        # rosbag2 stores the offered QoS as YAML in the channel metadata; none is known here.
        channel_id = writer.register_channel(
            topic, MESSAGE_ENCODING, schema_id, metadata={'offered_qos_profiles': ''}
        )
        self._channels[topic] = (channel_id, msgtype)
        self._topics[topic] = TopicInfo(topic, msgtype, type_hash, 0)
        self.counts[topic] = 0
        return channel_id

    def write(
        self,
        topic: str,
        msgtype: str,
        log_time_ns: int,
        data: bytes | memoryview,
        *,
        publish_time_ns: int | None = None,
    ) -> None:
        """Write one CDR message.

        Args:
            topic: Topic name (registered on first use).
            msgtype: Message type.
            log_time_ns: Receive (log) time (ns); the bag's time order.
            data: CDR bytes.
            publish_time_ns: Publish time (ns); ``log_time_ns`` when None.
        """
        known = self._channels.get(topic)
        channel_id = known[0] if known is not None and known[1] == msgtype else self.add_topic(topic, msgtype)
        writer = self._require()
        pub = log_time_ns if publish_time_ns is None else publish_time_ns
        writer.add_message(channel_id, log_time_ns, bytes(data), pub, sequence=self.counts[topic])
        self.counts[topic] += 1
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns, log_time_ns)
        self.end_ns = log_time_ns if self.end_ns is None else max(self.end_ns, log_time_ns)
        if self.flush_interval is not None and self._clock() - self._last_flush >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Close the chunk in progress and hand everything to the operating system."""
        writer = self._require()
        writer.flush()  # type: ignore[no-untyped-call]  # mcap is untyped here
        self.flushes += 1
        self._last_flush = self._clock()

    def set_metadata(self, key: str, value: str) -> None:
        """Store a key-value pair in ``custom_data`` (written at close)."""
        self.custom_data[str(key)] = str(value)

    def summary(self) -> BagSummary:
        """What ``metadata.yaml`` will say."""
        topics = tuple(
            TopicInfo(t.name, t.msgtype, t.type_hash, self.counts[t.name]) for t in self._topics.values()
        )
        return BagSummary(
            file_name=self.file_name,
            storage='mcap',
            start_ns=self.start_ns or 0,
            end_ns=self.end_ns or 0,
            topics=topics,
            custom_data=dict(self.custom_data),
        )

    def close(self) -> None:
        """Finish the MCAP file (summary, footer) and write ``metadata.yaml``."""
        writer, self._mcap = self._mcap, None
        file, self._file = self._file, None
        if writer is None or file is None:
            return
        summary = self.summary()
        # rosbag2 keeps a copy of its metadata inside the file, as MCAP metadata 'rosbag2'.
        text = dump_yaml(metadata_dict(summary))
        try:
            writer.add_metadata('rosbag2', {'serialized_metadata': text})
            writer.finish()  # type: ignore[no-untyped-call]  # mcap is untyped here
            file.close()
            write_metadata(self.folder, summary)
        except OSError as err:
            msg = f'{self.folder}: cannot finish bag: {err.strerror or err}'
            raise BagError(msg) from err

    def abort(self) -> None:
        """Stop without a summary (the file stays as a crash would leave it)."""
        file, self._file = self._file, None
        self._mcap = None
        if file is not None:
            file.close()

    def _require(self) -> McapWriter:
        if self._mcap is None:
            msg = f'{self.folder}: bag is not open'
            raise BagError(msg)
        return self._mcap
