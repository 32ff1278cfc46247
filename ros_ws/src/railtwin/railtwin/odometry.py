"""Vehicle odometry along the track: the core's form of ``nav_msgs/Odometry``.

On the wire ``pose.pose.position.x`` is the distance along the track (m) and
``twist.twist.linear.x`` the speed (m/s), in the ``odom`` frame with the vehicle body
frame ``base_link`` as child (REP 103/105).
"""

from __future__ import annotations

from dataclasses import dataclass

ODOM_FRAME = 'odom'
BASE_FRAME = 'base_link'


@dataclass(frozen=True)
class OdomSample:
    """Position and speed of the vehicle at one instant.

    Attributes:
        stamp_ns: Time (ns).
        distance: Distance along the track (m).
        speed: Speed along the track (m/s).
    """

    stamp_ns: int
    distance: float
    speed: float
