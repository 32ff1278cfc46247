"""Writing rosbag2 bags (MCAP or sqlite3) with embedded message definitions.

A bag is written under a temporary name beside the target and renamed only when it
was closed without an error, so that an interrupted run never leaves a complete-looking
bag behind.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from types import TracebackType
from typing import Literal, Self

from rosbags.interfaces import Connection
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer, WriterError

from railtwin.bag.cdr_block import encode_block
from railtwin.bag.codec import odom_to_msg, serialize
from railtwin.bag.typestore import typestore
from railtwin.blocks import AccelBlock
from railtwin.errors import BagError
from railtwin.odometry import OdomSample
from railtwin.topics import ACCEL_BLOCK_TYPE, ODOMETRY_TYPE

Storage = Literal['mcap', 'sqlite3']
_PLUGINS: dict[Storage, StoragePlugin] = {
    'mcap': StoragePlugin.MCAP,
    'sqlite3': StoragePlugin.SQLITE3,
}


def partial_path(path: Path) -> Path:
    """The temporary name a bag is written under before it is complete."""
    return path.with_name(f'.{path.name}.partial')


class BagWriter:
    """Context manager that writes a rosbag2 bag and publishes it only when complete.

    Args:
        path: Target bag folder; must not exist.
        storage: ``mcap`` (default, zstd-compressed chunks) or ``sqlite3``.
    """

    def __init__(self, path: Path | str, *, storage: Storage = 'mcap') -> None:
        self.path = Path(path)
        if storage not in _PLUGINS:
            msg = f'{self.path}: unknown storage {storage!r} (expected mcap or sqlite3)'
            raise BagError(msg)
        if self.path.exists():
            msg = f'{self.path}: exists already, not overwriting'
            raise BagError(msg)
        self.storage: Storage = storage
        self._tmp = partial_path(self.path)
        self._writer: Writer | None = None
        self._connections: dict[str, Connection] = {}
        self.counts: dict[str, int] = {}
        self._files: dict[str, str] = {}

    def __enter__(self) -> Self:
        """Open the temporary bag."""
        if self._tmp.exists():
            shutil.rmtree(self._tmp)
        writer = Writer(self._tmp, version=9, storage_plugin=_PLUGINS[self.storage])
        if self.storage == 'mcap':
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        try:
            writer.open()
        except (OSError, WriterError) as err:
            msg = f'{self.path}: cannot create bag: {err}'
            raise BagError(msg) from err
        self._writer = writer
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close; rename to the target name only when no error occurred."""
        writer, self._writer = self._writer, None
        if writer is None:
            return
        if exc_type is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
            return
        try:
            writer.close()
        except (OSError, WriterError) as err:
            shutil.rmtree(self._tmp, ignore_errors=True)
            msg = f'{self.path}: cannot finish bag: {err}'
            raise BagError(msg) from err
        # rosbags names the storage file after the folder; keep the target's name.
        for item in self._tmp.iterdir():
            if item.name.startswith(self._tmp.name):
                item.rename(self._tmp / item.name.replace(self._tmp.name, self.path.name, 1))
        for name, text in self._files.items():
            (self._tmp / name).write_text(text, encoding='utf-8')
        metadata = self._tmp / 'metadata.yaml'
        metadata.write_text(
            metadata.read_text(encoding='utf-8').replace(self._tmp.name, self.path.name),
            encoding='utf-8',
        )
        self._tmp.rename(self.path)

    def set_metadata(self, key: str, value: str) -> None:
        """Store a key-value pair in the bag's ``custom_data``."""
        self._require().set_custom_data(key, value)

    def add_file(self, name: str, text: str) -> None:
        """Put a text file (e.g. ``quality.json``) into the bag folder when it is completed."""
        if '/' in name or name in {'', '.', '..', 'metadata.yaml'} or name.endswith(('.mcap', '.db3')):
            msg = f'{self.path}: {name!r} is not a file name the bag folder can take'
            raise BagError(msg)
        self._files[name] = text

    def write_raw(self, topic: str, msgtype: str, timestamp_ns: int, data: bytes) -> None:
        """Write one serialized message (CDR) with its receive time (ns)."""
        writer = self._require()
        conn = self._connections.get(topic)
        if conn is None:
            conn = writer.add_connection(topic, msgtype, typestore=typestore())
            self._connections[topic] = conn
            self.counts[topic] = 0
        elif conn.msgtype != msgtype:
            msg = f'{self.path}: topic {topic} is {conn.msgtype}, not {msgtype}'
            raise BagError(msg)
        writer.write(conn, timestamp_ns, data)
        self.counts[topic] += 1

    def write_block(self, topic: str, block: AccelBlock) -> None:
        """Write a block, stamped with the time of its first sample."""
        self.write_raw(topic, ACCEL_BLOCK_TYPE, block.stamp_ns, encode_block(block))

    def write_odom(self, topic: str, odom: OdomSample) -> None:
        """Write one odometry sample."""
        self.write_raw(topic, ODOMETRY_TYPE, odom.stamp_ns, serialize(odom_to_msg(odom), ODOMETRY_TYPE))

    def _require(self) -> Writer:
        if self._writer is None:
            msg = f'{self.path}: bag is not open'
            raise BagError(msg)
        return self._writer
