"""Conversion between core records and rosbags message objects, and CDR bytes."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from railtwin.bag.typestore import typestore
from railtwin.blocks import AccelBlock, stamp_from_parts, stamp_parts
from railtwin.errors import BagError
from railtwin.layout import AXES
from railtwin.odometry import BASE_FRAME, ODOM_FRAME, OdomSample
from railtwin.topics import ACCEL_BLOCK_TYPE, ODOMETRY_TYPE


def _stamp(ns: int) -> Any:
    sec, nanosec = stamp_parts(ns)
    return typestore().types['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec)


def _header(ns: int, frame_id: str) -> Any:
    return typestore().types['std_msgs/msg/Header'](stamp=_stamp(ns), frame_id=frame_id)


def stamp_to_ns(stamp: Any) -> int:
    """Nanoseconds of a ``builtin_interfaces/Time`` (rosbags' or rclpy's)."""
    return stamp_from_parts(stamp.sec, stamp.nanosec)


def block_to_msg(block: AccelBlock) -> Any:
    """A rosbags ``railtwin_msgs/msg/AccelBlock`` object of a block."""
    cls = typestore().types[ACCEL_BLOCK_TYPE]
    return cls(
        header=_header(block.stamp_ns, block.location),
        sample_rate=float(block.sample_rate),
        first_sample_index=int(block.first_sample_index),
        channels=np.asarray(block.channels, dtype=np.uint16),
        axes=list(block.axes),
        unavailable_channels=np.asarray(block.unavailable_channels, dtype=np.uint16),
        samples=np.ascontiguousarray(block.samples, dtype=np.float32).reshape(-1),
    )


def block_from_msg(msg: Any, *, topic: str = '') -> AccelBlock:
    """The block of a deserialized ``AccelBlock`` message (rosbags or rclpy object).

    Raises:
        BagError: The message is not self-consistent; the topic is named.
    """
    return block_from_fields(
        stamp_ns=stamp_to_ns(msg.header.stamp),
        location=str(msg.header.frame_id),
        sample_rate=float(msg.sample_rate),
        first_sample_index=int(msg.first_sample_index),
        channels=tuple(int(c) for c in msg.channels),
        axes=tuple(str(a) for a in msg.axes),
        unavailable=tuple(int(c) for c in msg.unavailable_channels),
        flat=np.asarray(msg.samples, dtype=np.float32),
        topic=topic,
    )


def block_from_fields(
    *,
    stamp_ns: int,
    location: str,
    sample_rate: float,
    first_sample_index: int,
    channels: tuple[int, ...],
    axes: tuple[str, ...],
    unavailable: tuple[int, ...],
    flat: npt.NDArray[np.float32],
    topic: str = '',
) -> AccelBlock:
    """The block of an ``AccelBlock`` message's fields, checked as :func:`block_from_msg` does.

    Both decoders (rosbags' and :func:`railtwin.bag.cdr_block.decode_block`) end here, so
    that a message is refused for the same reasons whichever decoded it.

    Raises:
        BagError: The fields are not self-consistent; the topic is named.
    """
    bad = [a for a in axes if a not in AXES]
    if bad:
        raise BagError(f'{topic}: block has unknown axis labels {bad}')
    n_cols = len(channels)
    if n_cols == 0 or flat.size % n_cols:
        raise BagError(f'{topic}: {flat.size} samples do not fill {n_cols} columns')
    return AccelBlock(
        stamp_ns=stamp_ns,
        location=location,
        sample_rate=sample_rate,
        first_sample_index=first_sample_index,
        channels=channels,
        axes=axes,  # type: ignore[arg-type]  # checked against AXES above
        samples=flat.reshape(-1, n_cols),
        unavailable_channels=unavailable,
    )


def odom_to_msg(odom: OdomSample) -> Any:
    """A rosbags ``nav_msgs/msg/Odometry`` object (x = distance, vx = speed)."""
    t = typestore().types
    pose = t['geometry_msgs/msg/Pose'](
        position=t['geometry_msgs/msg/Point'](x=float(odom.distance), y=0.0, z=0.0),
        orientation=t['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0),
    )
    twist = t['geometry_msgs/msg/Twist'](
        linear=t['geometry_msgs/msg/Vector3'](x=float(odom.speed), y=0.0, z=0.0),
        angular=t['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
    )
    cov = np.zeros(36, dtype=np.float64)
    return t[ODOMETRY_TYPE](
        header=_header(odom.stamp_ns, ODOM_FRAME),
        child_frame_id=BASE_FRAME,
        pose=t['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=cov),
        twist=t['geometry_msgs/msg/TwistWithCovariance'](twist=twist, covariance=cov.copy()),
    )


def odom_from_msg(msg: Any) -> OdomSample:
    """The odometry sample of a deserialized ``nav_msgs/Odometry``."""
    return OdomSample(
        stamp_ns=stamp_to_ns(msg.header.stamp),
        distance=float(msg.pose.pose.position.x),
        speed=float(msg.twist.twist.linear.x),
    )


def serialize(msg: Any, msgtype: str) -> bytes:
    """CDR bytes of a rosbags message object."""
    return bytes(typestore().serialize_cdr(msg, msgtype))


def deserialize(data: bytes | memoryview, msgtype: str) -> Any:
    """A rosbags message object from CDR bytes."""
    return typestore().deserialize_cdr(data, msgtype)
