"""Conversion between core records and rclpy messages (the only place that knows both)."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from railtwin.blocks import NS_PER_S, AccelBlock
from railtwin.errors import RailtwinError
from railtwin.layout import AXES
from railtwin.odometry import BASE_FRAME, ODOM_FRAME, OdomSample
from railtwin_msgs.msg import AccelBlock as AccelBlockMsg


def time_msg(ns: int) -> Time:
    """A ``builtin_interfaces/Time`` of nanoseconds."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def time_ns(stamp: Time) -> int:
    """Nanoseconds of a ``builtin_interfaces/Time``."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def block_to_msg(block: AccelBlock) -> AccelBlockMsg:
    """The ``railtwin_msgs/AccelBlock`` of a core block (numpy arrays, no copies to lists)."""
    msg = AccelBlockMsg()
    msg.header.stamp = time_msg(block.stamp_ns)
    msg.header.frame_id = block.location
    msg.sample_rate = float(block.sample_rate)
    msg.first_sample_index = int(block.first_sample_index)
    msg.channels = np.asarray(block.channels, dtype=np.uint16)
    msg.axes = list(block.axes)
    msg.unavailable_channels = np.asarray(block.unavailable_channels, dtype=np.uint16)
    msg.samples = np.ascontiguousarray(block.samples, dtype=np.float32).reshape(-1)
    return msg


def block_from_msg(msg: AccelBlockMsg, *, topic: str = '') -> AccelBlock:
    """The core block of a received ``AccelBlock`` message.

    Raises:
        RailtwinError: The message is not self-consistent (names the topic).
    """
    channels = tuple(int(c) for c in msg.channels)
    axes = tuple(str(a) for a in msg.axes)
    if any(a not in AXES for a in axes):
        text = f'{topic}: block has unknown axis labels {list(axes)}'
        raise RailtwinError(text)
    flat = np.asarray(msg.samples, dtype=np.float32)
    if not channels or flat.size % len(channels):
        text = f'{topic}: {flat.size} samples do not fill {len(channels)} columns'
        raise RailtwinError(text)
    return AccelBlock(
        stamp_ns=time_ns(msg.header.stamp),
        location=msg.header.frame_id,
        sample_rate=float(msg.sample_rate),
        first_sample_index=int(msg.first_sample_index),
        channels=channels,
        axes=axes,  # type: ignore[arg-type]  # checked against AXES above
        samples=flat.reshape(-1, len(channels)),
        unavailable_channels=tuple(int(c) for c in msg.unavailable_channels),
    )


def odom_to_msg(odom: OdomSample) -> Odometry:
    """A ``nav_msgs/Odometry``: pose.position.x = distance (m), twist.linear.x = speed (m/s)."""
    msg = Odometry()
    msg.header.stamp = time_msg(odom.stamp_ns)
    msg.header.frame_id = ODOM_FRAME
    msg.child_frame_id = BASE_FRAME
    msg.pose.pose.position.x = float(odom.distance)
    msg.pose.pose.orientation.w = 1.0
    msg.twist.twist.linear.x = float(odom.speed)
    return msg


def odom_from_msg(msg: Odometry) -> OdomSample:
    """The core odometry sample of a ``nav_msgs/Odometry``."""
    return OdomSample(
        stamp_ns=time_ns(msg.header.stamp),
        distance=float(msg.pose.pose.position.x),
        speed=float(msg.twist.twist.linear.x),
    )
