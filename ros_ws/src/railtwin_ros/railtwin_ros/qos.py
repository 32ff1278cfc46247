"""QoS profiles of railtwin topics, chosen on purpose.

- ``reliable`` (default for block streams): RELIABLE, KEEP_LAST with a deep queue, VOLATILE.
  Replay comparison needs every block; a deep queue absorbs bursts when a replay runs faster
  than real time, and reliability makes loss visible only as back-pressure, never as holes.
- ``sensor_data``: BEST_EFFORT, KEEP_LAST, shallow; the usual profile of live sensor drivers, for
  monitoring where the newest data matters more than completeness. Loss shows up as gaps in
  ``first_sample_index``, which the consumers count.
- ``/clock`` (publisher): RELIABLE, KEEP_LAST 1. rclpy's time source subscribes BEST_EFFORT,
  other tools RELIABLE; a reliable publisher serves both, and depth 1 never queues old time.
- ``/diagnostics``: RELIABLE, KEEP_LAST 10 (what diagnostic aggregators expect).
- Analysis outputs: RELIABLE, TRANSIENT_LOCAL for detections (late joiners see the active
  findings), VOLATILE for spectra.
"""

from __future__ import annotations

from typing import Literal, get_args

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

StreamQos = Literal['reliable', 'sensor_data']
STREAM_QOS: tuple[StreamQos, ...] = get_args(StreamQos)

#: Queue depth of reliable block streams (blocks): 20 s of 0.1 s blocks at 1x, 1 s at 20x. A deep
#: queue lets a briefly starved subscriber catch up instead of losing blocks (about 1 kB each).
RELIABLE_DEPTH = 200


def stream_qos(kind: str, depth: int = RELIABLE_DEPTH) -> QoSProfile:
    """QoS of accelerometer block and odometry streams."""
    if kind == 'reliable':
        return QoSProfile(
            reliability=ReliabilityPolicy.RELIABLE,
            history=HistoryPolicy.KEEP_LAST,
            depth=depth,
            durability=DurabilityPolicy.VOLATILE,
        )
    if kind == 'sensor_data':
        return qos_profile_sensor_data
    msg = f'unknown stream QoS {kind!r} (expected one of {", ".join(STREAM_QOS)})'
    raise ValueError(msg)


CLOCK_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1)
DIAGNOSTICS_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10
)
LATCHED_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=50,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
