"""The CDR wire layout of ``railtwin_msgs/AccelBlock`` and its fast encoder.

The importer writes hundreds of thousands of blocks an hour; the generic serializer costs
about 50 us a block, this one under 10 us (the writers of the fields are made once, at import).

CDR (XCDR1 as ROS 2 writes it) is a 4-byte encapsulation header followed by the fields in
order, each aligned to its own size relative to the end of that header; a string is a
uint32 length (with its NUL) and the bytes, a sequence a uint32 count and the items.
:data:`ACCEL_BLOCK_LAYOUT` is that field order, written once: the encoder here and the
header peek (:mod:`railtwin.bag.peek`) both walk it, and the tests check it against the
message definition and the bytes against rosbags' and rclpy's serializers.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from railtwin.blocks import AccelBlock, stamp_from_parts, stamp_parts

#: The encapsulation header of little-endian plain CDR.
ENCAPSULATION = b'\x00\x01\x00\x00'

FieldKind = Literal['scalar', 'string', 'strings', 'sequence']


@dataclass(frozen=True)
class CdrField:
    """One field on the wire.

    Attributes:
        name: The field's path in the message (``header.stamp.sec``).
        kind: ``scalar`` (one value), ``string``, ``strings`` (a sequence of strings) or
            ``sequence`` (a sequence of fixed-size items).
        code: The struct code of the scalar or of the sequence's items.
    """

    name: str
    kind: FieldKind
    code: str = ''

    @property
    def size(self) -> int:
        """Size (and alignment) of the scalar or of one item (bytes)."""
        return struct.calcsize(self.code) if self.code else 0


#: ``railtwin_msgs/AccelBlock`` field by field (the ``std_msgs/Header`` flattened).
ACCEL_BLOCK_LAYOUT: tuple[CdrField, ...] = (
    CdrField('header.stamp.sec', 'scalar', 'i'),
    CdrField('header.stamp.nanosec', 'scalar', 'I'),
    CdrField('header.frame_id', 'string'),
    CdrField('sample_rate', 'scalar', 'd'),
    CdrField('first_sample_index', 'scalar', 'Q'),
    CdrField('channels', 'sequence', 'H'),
    CdrField('axes', 'strings'),
    CdrField('unavailable_channels', 'sequence', 'H'),
    CdrField('samples', 'sequence', 'f'),
)


Writer = Callable[[bytearray, Any], None]
_UINT32 = struct.Struct('<I')


def _pad(buf: bytearray, size: int) -> None:
    gap = (len(ENCAPSULATION) - len(buf)) % size
    if gap:
        buf += bytes(gap)


def _string(buf: bytearray, text: str) -> None:
    raw = text.encode()
    _pad(buf, 4)
    buf += _UINT32.pack(len(raw) + 1) + raw + b'\0'


def _writer(field: CdrField) -> Writer:
    """The function that appends one field's value (aligned) to a CDR buffer."""
    size = field.size
    if field.kind == 'string':
        return _string
    if field.kind == 'strings':

        def strings(buf: bytearray, value: Any) -> None:
            _pad(buf, 4)
            buf += _UINT32.pack(len(value))
            for text in value:
                _string(buf, text)

        return strings
    if field.kind == 'sequence':
        dtype = np.dtype('<' + field.code)

        def sequence(buf: bytearray, value: Any) -> None:
            items = np.ascontiguousarray(value, dtype=dtype).reshape(-1)
            _pad(buf, 4)
            buf += _UINT32.pack(items.size)
            if size > 4:  # noqa: PLR2004  # items of up to 4 bytes are aligned after the count
                _pad(buf, size)
            buf += items.tobytes()

        return sequence
    pack = struct.Struct('<' + field.code).pack

    def scalar(buf: bytearray, value: Any) -> None:
        _pad(buf, size)
        buf += pack(value)

    return scalar


#: One writer per field of :data:`ACCEL_BLOCK_LAYOUT`, made once.
_WRITERS = tuple(_writer(f) for f in ACCEL_BLOCK_LAYOUT)


def encode_block(block: AccelBlock) -> bytes:
    """CDR bytes of a block, identical to the generic serializer's."""
    sec, nanosec = stamp_parts(block.stamp_ns)
    values = (  # in the order of ACCEL_BLOCK_LAYOUT
        sec,
        nanosec,
        block.location,
        float(block.sample_rate),
        block.first_sample_index,
        block.channels,
        block.axes,
        block.unavailable_channels,
        block.samples,
    )
    buf = bytearray(ENCAPSULATION)
    for write, value in zip(_WRITERS, values, strict=True):
        write(buf, value)
    return bytes(buf)


# -- decoding ------------------------------------------------------------------------------------
#
# The analysis reads every block of a bag; rosbags' generic deserializer builds a message object
# of nested classes, from which the block is then copied out (about 15 us a block more than the
# walk below). The decoder walks ACCEL_BLOCK_LAYOUT by hand, little-endian only, and leaves the
# samples a view on the message bytes (as rosbags does). It returns None for anything it does not
# take for certain (big-endian CDR, a length past the end, a bad string, trailing bytes): the
# caller then asks rosbags, which stays the reference and gives the error. Offsets below are
# absolute (the encapsulation header included); alignment is relative to the end of that header.

_STAMP_AND_LENGTH = struct.Struct('<iII')  # header.stamp.sec, .nanosec, frame_id's length
_RATE_AND_INDEX = struct.Struct('<dQ')
_HEAD = len(ENCAPSULATION)
_U16 = np.dtype('<u2')
_F32 = np.dtype('<f4')
#: rosbags accepts up to three bytes of padding after the last field.
_MAX_TRAILING = 3


class _RefusedError(Exception):
    """The bytes are not a message this decoder takes for certain (rosbags decides)."""


def _need(ok: bool) -> None:
    if not ok:
        raise _RefusedError


def _align(p: int, size: int) -> int:
    return p + (-(p - _HEAD) % size)


def _read_uint32(data: bytes | memoryview, p: int) -> int:
    _need(p + 4 <= len(data))
    return int(_UINT32.unpack_from(data, p)[0])


def _read_string(data: bytes | memoryview, p: int) -> tuple[str, int]:
    """The CDR string whose length field is at ``p`` (aligned), and the offset after it."""
    size = _read_uint32(data, p)
    end = p + 4 + size
    _need(size >= 1 and end <= len(data) and data[end - 1] == 0)
    try:
        return bytes(data[p + 4 : end - 1]).decode(), end
    except UnicodeDecodeError:
        raise _RefusedError from None


def _read_uint16s(data: bytes | memoryview, p: int) -> tuple[tuple[int, ...], int]:
    """A ``uint16[]`` whose count is at ``p`` (aligned), and the aligned offset after it."""
    count = _read_uint32(data, p)
    _need(p + 4 + 2 * count <= len(data))
    return tuple(np.frombuffer(data, _U16, count, p + 4).tolist()), _align(p + 4 + 2 * count, 4)


def string_at(data: bytes | memoryview, p: int) -> tuple[str, int] | None:
    """The CDR string whose length field is at ``p`` (aligned), and the offset after it; or None."""
    try:
        return _read_string(data, p)
    except _RefusedError:
        return None


_Middle = tuple[bytes, str, tuple[int, ...], tuple[str, ...], tuple[int, ...]]
#: The fields between ``first_sample_index`` and ``samples`` (channels, axes, unavailable
#: channels) are the same in every block of a stream: their parse is kept, keyed by the bytes of
#: ``frame_id`` (which fix their alignment), and reused while the bytes are the same.
_MIDDLES: dict[bytes, _Middle] = {}
_MAX_MIDDLES = 256


def decode_block(data: bytes | memoryview) -> dict[str, Any] | None:
    """The fields of a little-endian CDR ``AccelBlock``, or None when rosbags must decide.

    The keys are the keyword arguments of :func:`railtwin.bag.codec.block_from_fields`
    (except ``topic``); ``flat`` is a read-only view on ``data``.
    """
    try:
        return _decode_block(data)
    except _RefusedError:
        return None


def _decode_block(data: bytes | memoryview) -> dict[str, Any]:
    n = len(data)
    _need(n >= _HEAD + _STAMP_AND_LENGTH.size and data[0] == 0 and data[1] == 1)
    sec, nanosec, size = _STAMP_AND_LENGTH.unpack_from(data, _HEAD)
    frame_end = _HEAD + _STAMP_AND_LENGTH.size + size
    _need(frame_end <= n)
    key = bytes(data[_HEAD + 8 : frame_end])  # frame_id: its length field and its bytes
    p = _align(frame_end, 8)
    _need(p + _RATE_AND_INDEX.size <= n)
    rate, first = _RATE_AND_INDEX.unpack_from(data, p)
    p += _RATE_AND_INDEX.size
    known = _MIDDLES.get(key)
    if known is None or data[p : p + len(known[0])] != known[0]:
        known = _middle(data, key, p)
        if len(_MIDDLES) >= _MAX_MIDDLES:
            _MIDDLES.clear()
        _MIDDLES[key] = known
    middle, location, channels, axes, unavailable = known
    p += len(middle)  # at the samples' count
    count = _read_uint32(data, p)
    end = p + 4 + 4 * count
    _need(end <= n < end + _MAX_TRAILING + 1)
    return {
        'stamp_ns': stamp_from_parts(sec, nanosec),
        'location': location,
        'sample_rate': rate,
        'first_sample_index': first,
        'channels': channels,
        'axes': axes,
        'unavailable': unavailable,
        'flat': np.frombuffer(data, _F32, count, p + 4),
    }


def _middle(data: bytes | memoryview, key: bytes, start: int) -> _Middle:
    """frame_id (``key``) and the fields from ``channels`` to the samples' count, parsed."""
    location = _read_string(key, 0)[0]
    channels, p = _read_uint16s(data, start)
    count = _read_uint32(data, p)
    p += 4
    axes = []
    for _ in range(count):
        text, p = _read_string(data, _align(p, 4))
        axes.append(text)
    p = _align(p, 4)
    unavailable, p = _read_uint16s(data, p)
    return bytes(data[start:p]), location, channels, tuple(axes), unavailable
