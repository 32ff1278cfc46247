"""Decoding the three fields railtwin reads of a CDR ``nav_msgs/Odometry``, without rosbags.

A bag carries odometry at 50 Hz beside the blocks; the analysis takes the stamp, the
distance (``pose.pose.position.x``) and the speed (``twist.twist.linear.x``) of each. After
the two strings (``header.frame_id``, ``child_frame_id``) the message is fixed: the pose
(position, orientation: 7 float64), its covariance (36 float64), the twist (6 float64) and
its covariance (36 float64), float64 aligned to 8 bytes after the encapsulation header.
As for blocks (:func:`railtwin.bag.cdr_block.decode_block`), anything else (big-endian CDR,
a short message, a bad string) returns None and rosbags, the reference, decides.
"""

from __future__ import annotations

import struct

from railtwin.bag.cdr_block import ENCAPSULATION, string_at
from railtwin.blocks import stamp_from_parts
from railtwin.odometry import OdomSample

_HEAD = len(ENCAPSULATION)
_STAMP = struct.Struct('<iI')
_F64 = struct.Struct('<d')
#: Bytes from the pose's first float64 to the twist's first: pose (7) and covariance (36).
_TWIST_OFFSET = 8 * (7 + 36)
#: Bytes of the fixed part: the pose and the twist with their covariances (7 + 36 + 6 + 36).
_FIXED = 8 * (7 + 36 + 6 + 36)
_MAX_TRAILING = 3


def decode_odom(data: bytes | memoryview) -> OdomSample | None:
    """The sample of a little-endian CDR ``nav_msgs/Odometry``, or None when rosbags must decide."""
    n = len(data)
    if n < _HEAD + _STAMP.size or data[0] != 0 or data[1] != 1:
        return None
    sec, nanosec = _STAMP.unpack_from(data, _HEAD)
    got = string_at(data, _HEAD + _STAMP.size)
    if got is None:
        return None
    got = string_at(data, got[1] + (-(got[1] - _HEAD) % 4))
    if got is None:
        return None
    p = got[1] + (-(got[1] - _HEAD) % 8)
    if p + _FIXED > n or p + _FIXED + _MAX_TRAILING < n:
        return None
    return OdomSample(
        stamp_ns=stamp_from_parts(sec, nanosec),
        distance=_F64.unpack_from(data, p)[0],
        speed=_F64.unpack_from(data, p + _TWIST_OFFSET)[0],
    )
