"""Fast CDR encoding of ``railtwin_msgs/AccelBlock``.

The importer writes hundreds of thousands of blocks an hour; the generic serializer costs
about 50 us a block, this one about 4 us.

The layout is that of :mod:`railtwin.bag.peek` (XCDR1 little endian, each field aligned
to its size after the 4-byte encapsulation header); the tests check the bytes against
rosbags' serializer.
"""

from __future__ import annotations

import struct

import numpy as np

from railtwin.blocks import NS_PER_S, AccelBlock

_HEADER = b'\x00\x01\x00\x00'


def _pad(buf: bytearray, size: int) -> None:
    buf.extend(b'\0' * (-(len(buf) - len(_HEADER)) % size))


def encode_block(block: AccelBlock) -> bytes:
    """CDR bytes of a block, identical to the generic serializer's."""
    sec, nanosec = divmod(block.stamp_ns, NS_PER_S)
    loc = block.location.encode()
    buf = bytearray(_HEADER)
    buf += struct.pack('<iII', sec, nanosec, len(loc) + 1)
    buf += loc + b'\0'
    _pad(buf, 8)
    buf += struct.pack('<dQ', float(block.sample_rate), block.first_sample_index)
    buf += struct.pack('<I', len(block.channels))
    buf += np.asarray(block.channels, dtype='<u2').tobytes()
    _pad(buf, 4)
    buf += struct.pack('<I', len(block.axes))
    for axis in block.axes:
        _pad(buf, 4)
        text = axis.encode()
        buf += struct.pack('<I', len(text) + 1) + text + b'\0'
    _pad(buf, 4)
    buf += struct.pack('<I', len(block.unavailable_channels))
    buf += np.asarray(block.unavailable_channels, dtype='<u2').tobytes()
    _pad(buf, 4)
    buf += struct.pack('<I', block.samples.size)
    buf += np.ascontiguousarray(block.samples, dtype='<f4').tobytes()
    return bytes(buf)
