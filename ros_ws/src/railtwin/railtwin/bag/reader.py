"""Reading bags with the definitions they embed: rosbag2, bare MCAP and ROS 1 files.

A rosbag2 folder (MCAP or sqlite3), a bare ``.mcap`` or ``.db3`` file (as ``ros2 bag info
FILE`` takes it), or a ROS 1 ``.bag`` file.

Topics whose messages cannot be decoded are skipped with a note, the rest is read:
service-event topics (``.../srv/..._Event``: rosbag2 records service calls beside topics,
and their definitions hold a request and a response that a message parser refuses) and
types whose definition is missing, unparsable, or whose hash does not match it.

What the bag says is checked before it is believed: ``metadata.yaml`` must name every topic
with a valid ROS name and a type, and (MCAP) list the topics the file holds, since rosbags
finds a topic's messages through the name in ``metadata.yaml`` and a topic the file does not
hold under that name would read as empty. Chunk CRCs are checked on every read (by rosbags'
MCAP reader); a CRC mismatch, a damaged compressed chunk or a cut record is a
:class:`~railtwin.errors.BagError` naming the bag, never data.
"""

from __future__ import annotations

import io
import re
import sqlite3
import struct
import sys
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Schema, Statistics
from mcap.stream_reader import StreamReader
from mcap.summary import Summary
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.rosbag2 import Reader as Reader2
from rosbags.rosbag2 import ReaderError
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.base import TypesysError

from railtwin.bag.cdr_block import decode_block
from railtwin.bag.cdr_odom import decode_odom
from railtwin.bag.codec import block_from_fields, block_from_msg, odom_from_msg
from railtwin.bag.metadata import METADATA_NAME
from railtwin.bag.typestore import typestore
from railtwin.blocks import AccelBlock
from railtwin.errors import BagError
from railtwin.odometry import OdomSample
from railtwin.text import printable
from railtwin.topics import ACCEL_BLOCK_TYPE, ODOMETRY_TYPE

if sys.version_info >= (3, 14):  # the zstd module rosbags decompresses chunks with
    from compression import zstd
else:
    from backports import zstd

_READ_ERRORS = (
    AnyReaderError,
    ReaderError,
    OSError,
    ValueError,
    KeyError,
    IndexError,
    TypeError,
    AssertionError,
    TypesysError,
    sqlite3.Error,
    struct.error,
    zstd.ZstdError,
    RuntimeError,  # lz4.frame reports a damaged frame so
    # A damaged length field makes rosbags read (allocate) past the file: one clear error.
    MemoryError,
    OverflowError,
)

#: A ROS 2 topic name (absolute or relative): tokens of letters, digits and '_' joined by '/'.
_TOPIC_NAME = re.compile(r'/?[A-Za-z_~][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*')


def _one_line(err: BaseException) -> str:
    text = printable(' '.join(str(err).split()), 300)
    return text or type(err).__name__


#: Why a topic whose type hash disagrees with its stored definition is left out.
HASH_MISMATCH = 'its type hash does not match its definition'


@dataclass(frozen=True)
class SkippedTopic:
    """A topic the reader leaves out, and why."""

    topic: str
    msgtype: str
    reason: str

    def note(self) -> str:
        """One line for the user."""
        return f'skipped {printable(self.topic)} ({printable(self.msgtype)}): {self.reason}'


class _TolerantReader(AnyReader):
    """rosbags' AnyReader that leaves out the connections it cannot decode instead of failing.

    It overrides ``_open`` of rosbags 0.11 (pinned): the same steps, with one definition
    parsed at a time so that a bad one costs its own topic only.
    """

    skipped: list[SkippedTopic]

    def _open(self) -> None:
        assert self.stack
        for reader in self.readers:
            self.stack.enter_context(reader)
        self.skipped = []
        typs: dict[str, Any] = {}
        kept = []
        connections = [c for r in self.readers for c in r.connections]
        for conn in connections:
            if '/srv/' in conn.msgtype or conn.msgtype.endswith('_Event'):
                self.skipped.append(SkippedTopic(conn.topic, conn.msgtype, 'a service-event topic'))
                continue
            try:
                found = self._definition(conn)
            except (TypesysError, ValueError, AssertionError, KeyError) as err:
                reason = f'its type definition cannot be parsed ({printable(type(err).__name__)})'
                self.skipped.append(SkippedTopic(conn.topic, conn.msgtype, reason))
                continue
            if not found:
                self.skipped.append(SkippedTopic(conn.topic, conn.msgtype, 'no definition of its type'))
                continue
            typs.update(found)
            kept.append(conn)
        store = get_typestore(Stores.EMPTY)
        store.register(typs)
        usable = []
        for conn in kept:
            if conn.digest and self.is2 and store.hash_rihs01(conn.msgtype) != conn.digest:
                self.skipped.append(SkippedTopic(conn.topic, conn.msgtype, HASH_MISMATCH))
                continue
            usable.append(conn)
        self.connections = usable
        self.typestore = store

    def _definition(self, conn: Any) -> dict[str, Any]:
        fmt = conn.msgdef.format
        if fmt == MessageDefinitionFormat.MSG:
            return dict(get_types_from_msg(conn.msgdef.data, conn.msgtype))
        if fmt == MessageDefinitionFormat.IDL:
            sep = '=' * 80 + '\n'
            out: dict[str, Any] = {}
            parts = conn.msgdef.data.split(sep)[1:] if conn.msgdef.data.startswith(f'{sep}IDL: ') else None
            for part in parts if parts is not None else [conn.msgdef.data]:
                out.update(get_types_from_idl(part.split('\n', 1)[1] if parts is not None else part))
            return out
        # no definition stored (older rosbag2 bags): the default type store's, if it knows the type
        return self._known(conn.msgtype)

    def _known(self, msgtype: str) -> dict[str, Any]:
        store = self.default_typestore
        if store is None or msgtype not in store.fielddefs:
            return {}
        out: dict[str, Any] = {}
        todo = [msgtype]
        while todo:  # the type and every type it is made of
            name = todo.pop()
            if name in out or name not in store.fielddefs:
                continue
            out[name] = store.fielddefs[name]
            todo.extend(_nested(store.fielddefs[name]))
        return out


def _nested(fielddef: Any) -> list[str]:
    names: list[str] = []

    def walk(desc: Any) -> None:
        if isinstance(desc, tuple | list):
            for item in desc:
                walk(item)
        elif isinstance(desc, str) and '/' in desc:
            names.append(desc)

    walk(fielddef)
    return names


class BagReader:
    """Context manager over one rosbag2 bag folder.

    Raises:
        BagError: The bag is missing, broken, or holds messages that cannot be decoded;
            the message names the bag.
    """

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self._reader: AnyReader | None = None
        self._meta: dict[str, Any] | None = None
        self._span: tuple[int, int] | None = None
        #: What the reader noticed and worked around (one line each), beside :attr:`skipped`.
        self.notes: list[str] = []

    def __enter__(self) -> Self:
        """Open the bag."""
        self._meta = None
        self._span = None
        self.notes = []
        if not self.path.exists():
            msg = f'{self.path}: no such bag'
            raise BagError(msg)
        if self.path.is_dir() and not (self.path / METADATA_NAME).exists():
            hint = (
                ' (an interrupted recording? try: railtwin bag recover)'
                if any(self.path.glob('*.mcap'))
                else ''
            )
            msg = f'{self.path}: bag folder has no {METADATA_NAME}{hint}'
            raise BagError(msg)
        if self.path.is_dir():
            self._check_metadata()
        else:
            _check_bag_file(self.path)
        try:
            reader = _TolerantReader([self.path], default_typestore=typestore())
            if not reader.is2 and self.path.is_dir():
                # AnyReader takes any path ending in .bag for a ROS 1 bag file; a folder is rosbag2.
                reader.is2 = True
                reader.readers = [Reader2(self.path)]
            reader.open()
        except _READ_ERRORS as err:
            msg = f'{self.path}: cannot open bag: {_one_line(err)}'
            raise BagError(msg) from err
        self._reader = reader
        try:
            self._check_mcap_channels()
        except BagError:
            self.__exit__(None, None, None)
            raise
        return self

    def _bad_metadata(self, problem: str) -> BagError:
        return BagError(f'{self.path}: cannot open bag: {METADATA_NAME}: {problem}')

    def _metadata(self) -> dict[str, Any]:
        """The ``rosbag2_bagfile_information`` mapping, parsed once per open."""
        if self._meta is not None:
            return self._meta
        try:
            info = yaml.safe_load((self.path / METADATA_NAME).read_text(encoding='utf-8')) or {}
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
            raise self._bad_metadata(_one_line(err)) from err
        inner = info.get('rosbag2_bagfile_information') if isinstance(info, dict) else None
        if not isinstance(inner, dict):
            msg = 'not rosbag2 metadata (no rosbag2_bagfile_information mapping)'
            raise self._bad_metadata(msg)
        self._meta = inner
        return inner

    def _check_metadata(self) -> None:
        """Every topic of ``metadata.yaml`` has a valid name, a type and a count."""
        topics = self._metadata().get('topics_with_message_count')
        if not isinstance(topics, list):
            msg = 'topics_with_message_count is not a list'
            raise self._bad_metadata(msg)
        for k, entry in enumerate(topics):
            topic = entry.get('topic_metadata') if isinstance(entry, dict) else None
            name = topic.get('name') if isinstance(topic, dict) else None
            if not isinstance(name, str) or not _TOPIC_NAME.fullmatch(name):
                msg = f'topic {k + 1}: {name!r} is not a valid ROS topic name'
                raise self._bad_metadata(msg)
            if not isinstance(topic, dict) or not isinstance(topic.get('type'), str) or not topic['type']:
                msg = f'topic {k + 1} ({name}): no message type'
                raise self._bad_metadata(msg)
            count = entry.get('message_count')
            if isinstance(count, bool) or not isinstance(count, int) or count < 0:
                msg = f'topic {k + 1} ({name}): message_count {count!r} is not a count'
                raise self._bad_metadata(msg)

    def _check_mcap_channels(self) -> None:
        """The topics of ``metadata.yaml`` with messages are the channels of the MCAP file(s)."""
        if not self.path.is_dir():
            return  # a bare file has no metadata.yaml to disagree with
        if self._metadata().get('storage_identifier') != 'mcap':
            return
        listed = {c.topic for c in self._require().connections if c.msgcount}
        held: set[str] = set()
        file_types: dict[str, str] = {}
        counts_held: dict[str, int] = {}
        span: list[int] = []
        for path in sorted(self.path.glob('*.mcap')):
            summary = read_summary(path)
            if summary is None or summary.statistics is None:
                return  # no summary to compare with (rosbags reads such files by scanning)
            counts = summary.statistics.channel_message_counts
            if summary.statistics.message_count:
                span += [summary.statistics.message_start_time, summary.statistics.message_end_time]
            for c in summary.channels.values():
                if counts.get(c.id, 0):
                    held.add(c.topic)
                    counts_held[c.topic] = counts_held.get(c.topic, 0) + counts[c.id]
                    schema = summary.schemas.get(c.schema_id)
                    file_types[c.topic] = schema.name if schema is not None else ''
        held -= self._checked_skips(file_types)
        if listed != held:
            extra, missing = sorted(listed - held), sorted(held - listed)
            parts = (
                [f'lists {", ".join(map(repr, extra))} that the file does not hold'] if extra else []
            ) + ([f'omits {", ".join(map(repr, missing))} that the file holds'] if missing else [])
            raise self._bad_metadata(f'does not match the MCAP file: {"; ".join(parts)}')
        self._check_counts_and_span(counts_held, span)

    def _check_counts_and_span(self, held: dict[str, int], span: list[int]) -> None:
        """metadata.yaml's counts must be the MCAP file's; its time span yields to the file's.

        Start and duration are taken from the files' statistics: rosbag2's own test bags
        disagree with their metadata.yaml on them.
        """
        reader = self._require()
        self._check_counts(reader.connections, held, exact=True)
        if not span:
            return
        self._span = (min(span), max(span))
        # rosbags: start_time from starting_time, end_time = start + duration + 1 (exclusive).
        listed = (int(reader.start_time), int(reader.end_time) - 1)
        if listed != self._span:
            self.notes.append(
                f'{METADATA_NAME}: starting_time and duration say {listed[0]}..{listed[1]} ns, the '
                f"messages span {self._span[0]}..{self._span[1]} ns: the messages' span is used"
            )

    def _checked_skips(self, file_types: dict[str, str]) -> set[str]:
        """The skipped topics, once each is shown to be a skip and not damage of metadata.yaml.

        A topic left out on purpose (service events, types without a definition) is no mismatch
        with the file, but only when metadata.yaml names the type the file holds and its type
        hash agrees with the definition: a type or hash damaged in metadata.yaml must not turn
        a readable topic into a skipped one (exit 0 with a stream missing).
        """
        for skip in self.skipped:
            if skip.reason == HASH_MISMATCH or file_types.get(skip.topic, skip.msgtype) != skip.msgtype:
                held = printable(file_types.get(skip.topic, 'nothing'), 120)
                msg = (
                    f'topic {printable(skip.topic, 120)}: its type {printable(skip.msgtype, 120)} or '
                    f'type_description_hash does not match what the file holds ({held})'
                )
                raise self._bad_metadata(msg)
        return {skip.topic for skip in self.skipped}

    @property
    def skipped(self) -> list[SkippedTopic]:
        """Topics left out because their messages cannot be decoded."""
        return list(getattr(self._require(), 'skipped', []))

    @property
    def is_ros1(self) -> bool:
        """True for a ROS 1 bag."""
        return not self._require().is2

    def __exit__(self, *exc: object) -> None:
        """Close the bag."""
        if self._reader is not None:
            self._reader.close()
            self._reader = None

    @property
    def topics(self) -> dict[str, str]:
        """Message type of every topic in the bag."""
        return {c.topic: c.msgtype for c in self._require().connections}

    @property
    def message_counts(self) -> dict[str, int]:
        """Number of messages on every topic."""
        counts: dict[str, int] = {}
        for c in self._require().connections:
            counts[c.topic] = counts.get(c.topic, 0) + c.msgcount
        return counts

    @property
    def custom_data(self) -> dict[str, str]:
        """The ``custom_data`` key-value pairs stored in the bag's ``metadata.yaml``."""
        self._require()
        if not self.path.is_dir() or not (self.path / METADATA_NAME).is_file():
            return {}
        custom = self._metadata().get('custom_data')
        return {str(k): str(v) for k, v in custom.items()} if isinstance(custom, dict) else {}

    @property
    def start_ns(self) -> int:
        """Receive time of the first message (ns)."""
        reader = self._require()
        return self._span[0] if self._span is not None else int(reader.start_time)

    @property
    def end_ns(self) -> int:
        """Receive time of the last message (ns)."""
        reader = self._require()
        if self._span is not None:
            return self._span[1]
        # rosbags reports the end as an exclusive bound (last time + 1 ns)
        return max(int(reader.start_time), int(reader.end_time) - 1)

    def raw_messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, str, int, bytes]]:
        """(topic, msgtype, receive time ns, CDR bytes) in time order, streamed from the file."""
        reader = self._require()
        wanted = None if topics is None else set(topics)
        if wanted is not None and (missing := wanted - set(self.topics)):
            msg = f'{self.path}: no topic {", ".join(sorted(missing))} in the bag'
            raise BagError(msg)
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        read: dict[str, int] = {}
        try:
            for conn, timestamp, raw in reader.messages(connections=conns):
                read[conn.topic] = read.get(conn.topic, 0) + 1
                yield conn.topic, conn.msgtype, timestamp, raw
        except _READ_ERRORS as err:
            msg = f'{self.path}: cannot read messages: {_one_line(err)}'
            raise BagError(msg) from err
        self._check_counts(conns, read, exact=False)

    def _check_counts(self, conns: Iterable[Any], found: dict[str, int], *, exact: bool) -> None:
        """The message counts ``metadata.yaml`` lists per topic are what the storage file gives.

        On open (``exact``) against the MCAP file's statistics: readers report counts from
        metadata.yaml, and a damaged count there would be an answer that differs from the data
        with exit 0. After a read (not ``exact``, topics of ``found`` only) fewer messages than
        listed is an error, never a silently short read: rosbags finds a topic's messages
        through the connections metadata.yaml describes, and rosbag2's own talker test bags,
        whose storage files describe their topics otherwise (other offered QoS, other topic
        ids), read as empty through it.
        """
        listed: dict[str, int] = {}
        for c in conns:
            listed[c.topic] = listed.get(c.topic, 0) + c.msgcount
        wrong = sorted(t for t, n in listed.items() if (got := found.get(t, 0)) < n or (exact and got != n))
        if wrong:
            t = wrong[0]
            msg = (
                f'{self.path}: the bag lists {listed[t]} messages on {printable(t, 120)} but its file gave '
                f'{found.get(t, 0)} ({METADATA_NAME} and the storage file disagree about the topic?)'
                + (f'; {len(wrong) - 1} more topic(s) disagree' if len(wrong) > 1 else '')
            )
            raise BagError(msg)

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, str, int, Any]]:
        """(topic, msgtype, receive time ns, message) in time order."""
        reader = self._require()
        for topic, msgtype, timestamp, raw in self.raw_messages(topics):
            yield topic, msgtype, timestamp, self._deserialize(reader, raw, topic, msgtype)

    def records(
        self, topics: Iterable[str] | None = None, *, reference: bool = False
    ) -> Iterator[tuple[str, str, int, AccelBlock | OdomSample]]:
        """(topic, msgtype, receive time ns, block or odometry sample) in time order.

        Every topic read must be ``AccelBlock`` or ``nav_msgs/Odometry``. Where the bag's
        definition of the type is railtwin's (same type hash) the CDR bytes are decoded
        straight into the block or sample (:mod:`railtwin.bag.cdr_block`,
        :mod:`railtwin.bag.cdr_odom`); anything that decoder does not take, and every message
        with ``reference``, goes through rosbags' deserializer, which gives the same records.

        Raises:
            BagError: A topic of another type, or a message that cannot be decoded.
        """
        reader = self._require()
        names = list(self.topics) if topics is None else list(topics)
        fast = {t: not reference and self._fast(t) for t in (ACCEL_BLOCK_TYPE, ODOMETRY_TYPE)}
        for topic, msgtype, timestamp, raw in self.raw_messages(names):
            where = f'{self.path}:{topic}'
            record: AccelBlock | OdomSample | None = None
            if msgtype == ACCEL_BLOCK_TYPE:
                fields = decode_block(raw) if fast[msgtype] else None
                if fields is not None:
                    record = block_from_fields(**fields, topic=where)
                else:
                    record = block_from_msg(self._deserialize(reader, raw, topic, msgtype), topic=where)
            elif msgtype == ODOMETRY_TYPE:
                record = decode_odom(raw) if fast[msgtype] else None
                if record is None:
                    record = odom_from_msg(self._deserialize(reader, raw, topic, msgtype))
            else:
                text = f'{self.path}: topic {topic} is {msgtype}, not {ACCEL_BLOCK_TYPE} or {ODOMETRY_TYPE}'
                raise BagError(text)
            yield topic, msgtype, timestamp, record

    def _fast(self, msgtype: str) -> bool:
        """True when the bag defines ``msgtype`` as railtwin does (CDR, same type hash)."""
        reader = self._require()
        if not reader.is2:  # ROS 1 bytes are not CDR
            return False
        try:
            return bool(reader.typestore.hash_rihs01(msgtype) == typestore().hash_rihs01(msgtype))
        except (KeyError, TypesysError):
            return False

    def _deserialize(self, reader: AnyReader, raw: bytes, topic: str, msgtype: str) -> Any:
        try:
            return reader.deserialize(raw, msgtype)
        except _READ_ERRORS as err:
            text = f'{self.path}: cannot decode a {msgtype} message on {topic}: {err}'
            raise BagError(text) from err

    def blocks(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, AccelBlock]]:
        """(topic, block) of every ``AccelBlock`` message, in time order."""
        names = (
            [t for t, ty in self.topics.items() if ty == ACCEL_BLOCK_TYPE] if topics is None else list(topics)
        )
        for topic, _, _, record in self._typed(names, ACCEL_BLOCK_TYPE):
            assert isinstance(record, AccelBlock)
            yield topic, record

    def odometry(self, topic: str) -> Iterator[OdomSample]:
        """Odometry samples of one topic, in time order."""
        for _, _, _, record in self._typed([topic], ODOMETRY_TYPE):
            assert isinstance(record, OdomSample)
            yield record

    def _typed(
        self, topics: list[str], msgtype: str
    ) -> Iterator[tuple[str, str, int, AccelBlock | OdomSample]]:
        """:meth:`records` of topics that must all be of ``msgtype``."""
        for topic in topics:
            if (held := self.topics.get(topic)) is not None and held != msgtype:
                text = f'{self.path}: topic {topic} is {held}, not {msgtype}'
                raise BagError(text)
        return self.records(topics)

    def _require(self) -> AnyReader:
        if self._reader is None:
            msg = f'{self.path}: bag is not open'
            raise BagError(msg)
        return self._reader


#: The first line of a Git LFS pointer file (a repository checked out without its LFS content).
LFS_POINTER = b'version https://git-lfs.github.com/spec/v1'
#: First bytes of the bag files read here, and the suffix rosbags picks the reader by.
_BAG_MAGIC = {b'\x89MCAP0\r\n': '.mcap', b'SQLite format 3\x00': '.db3', b'#ROSBAG V2.0': '.bag'}


def _check_bag_file(path: Path) -> None:
    """A bag file must be what its suffix says (rosbags chooses its reader by the suffix)."""
    with path.open('rb') as f:
        head = f.read(16)
    kind = next((suffix for magic, suffix in _BAG_MAGIC.items() if head.startswith(magic)), None)
    if head.startswith(LFS_POINTER[:16]):
        msg = f'{path}: a Git LFS pointer, not the file itself (its content was never fetched: git lfs pull)'
        raise BagError(msg)
    if kind is None:
        msg = f'{path}: not a bag (neither a rosbag2 folder, an MCAP, a sqlite3 nor a ROS 1 bag file)'
        raise BagError(msg)
    if path.suffix.lower() != kind:
        named = printable(path.suffix) or 'without a suffix'
        msg = f'{path}: holds a {kind} bag but is named {named}: name it *{kind}'
        raise BagError(msg)
    if kind == '.mcap':
        read_summary(path)


#: The MCAP footer record (opcode, length, summary start, summary offset start, summary CRC)
#: and the closing magic: the last 37 bytes of a finished file.
_FOOTER = struct.Struct('<BQQQI')
_FOOTER_OPCODE = 0x02
_MAGIC_LEN = 8


def read_summary(path: Path) -> Summary | None:
    """The summary section of a finished MCAP file, read once and checked against its footer.

    Chunk CRCs cover the messages; the summary (schemas, channels, statistics, indexes), which
    readers take the message definitions and counts from, has its own CRC in the footer. A file
    without a footer (still being written) or without a summary is None, and a summary without
    a CRC (0) is read unchecked: both are left to the reader.

    Raises:
        BagError: The footer points outside the file, the CRC does not match, or the summary
            cannot be parsed; the message names the file.
    """
    with path.open('rb') as f:
        size = f.seek(0, 2)
        if size < _FOOTER.size + 2 * _MAGIC_LEN:
            return None
        f.seek(size - _MAGIC_LEN - _FOOTER.size)
        opcode, length, start, _offsets, crc = _FOOTER.unpack(f.read(_FOOTER.size))
        if opcode != _FOOTER_OPCODE or length != _FOOTER.size - 9 or not start:
            return None
        if start >= size - _MAGIC_LEN - _FOOTER.size:
            msg = f'{path}: damaged MCAP footer: the summary starts at byte {start} of {size}'
            raise BagError(msg)
        f.seek(start)
        section = f.read(size - start)  # the summary, the footer and the closing magic
    # The CRC covers the summary section and the footer up to the CRC field itself.
    if crc and zlib.crc32(section[: -_MAGIC_LEN - 4]) != crc:
        msg = f'{path}: damaged MCAP summary (schemas, channels, statistics): its CRC does not match'
        raise BagError(msg)
    summary = Summary()
    try:
        for record in StreamReader(io.BytesIO(section), skip_magic=True).records:
            if isinstance(record, Statistics):
                summary.statistics = record
            elif isinstance(record, Schema):
                summary.schemas[record.id] = record
            elif isinstance(record, Channel):
                summary.channels[record.id] = record
    except (McapError, ValueError, struct.error, EOFError) as err:
        msg = f'{path}: cannot read the MCAP summary: {_one_line(err)}'
        raise BagError(msg) from err
    return summary
