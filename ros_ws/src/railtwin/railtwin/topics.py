"""Topic names, derived from the sensor layout (one source of truth).

Accelerometer blocks travel on ``/<source>/<location>/accel`` and vehicle odometry on
``/<source>/odom``, with ``source`` either ``measured`` (a recording) or ``sim`` (the twin).
The spectra of the analysis travel together on ``/analysis/spectrum`` (every source, channel
and band; each message names them), and, when analysis_node's ``split_spectra`` asks for it,
also one channel and band per topic, ``/analysis/<source>/<location>/<axis>/<band>/spectrum``
(e.g. ``/analysis/measured/floor/mid/z/low/spectrum``), so a viewer plots one without a filter.
"""

from __future__ import annotations

from typing import Literal, get_args

from railtwin.errors import RailtwinError
from railtwin.layout import Layout

Source = Literal['measured', 'sim']
SOURCES: tuple[Source, ...] = get_args(Source)

#: ROS message types of the topics (rosbag2 / rosbags spelling).
ACCEL_BLOCK_TYPE = 'railtwin_msgs/msg/AccelBlock'
ODOMETRY_TYPE = 'nav_msgs/msg/Odometry'
SPECTRUM_TYPE = 'railtwin_msgs/msg/Spectrum'
DETECTION_TYPE = 'railtwin_msgs/msg/Detection'
IMPULSE_TYPE = 'railtwin_msgs/msg/Impulse'
COMPARISON_TYPE = 'railtwin_msgs/msg/Comparison'

#: Topics of the analysis outputs (the per-channel spectra: :func:`spectrum_topic`).
SPECTRUM_TOPIC = '/analysis/spectrum'
DETECTION_TOPIC = '/analysis/detections'
#: One message per blow at a bogie or axle box (``analysis/impulses.py``).
IMPULSE_TOPIC = '/analysis/impulses'
COMPARISON_TOPIC = '/analysis/comparison'
#: Latched std_msgs/String (JSON): the twin's parameters identified online as they settle.
CALIBRATION_TOPIC = '/analysis/calibration'
DIAGNOSTICS_TOPIC = '/diagnostics'
CLOCK_TOPIC = '/clock'


def _check_source(source: str) -> Source:
    if source not in SOURCES:
        msg = f'unknown stream source {source!r} (expected one of {", ".join(SOURCES)})'
        raise RailtwinError(msg)
    return source


def accel_topic(source: str, location: str) -> str:
    """The block topic of one sensor location, e.g. ``/measured/floor/mid/accel``."""
    return f'/{_check_source(source)}/{location}/accel'


def odom_topic(source: str) -> str:
    """The odometry topic of a source, e.g. ``/sim/odom``."""
    return f'/{_check_source(source)}/odom'


def accel_topics(layout: Layout, source: str) -> dict[str, str]:
    """Block topic of every location of the layout, keyed by location, in layout order."""
    return {loc: accel_topic(source, loc) for loc in layout.locations}


def parse_accel_topic(topic: str) -> tuple[Source, str] | None:
    """Split a block topic into (source, location); None when it is not a block topic."""
    parts = topic.strip('/').split('/')
    if len(parts) < 3 or parts[-1] != 'accel' or parts[0] not in SOURCES:  # noqa: PLR2004
        return None
    return parts[0], '/'.join(parts[1:-1])


def spectrum_topic(source: str, location: str, axis: str, band: str) -> str:
    """The spectrum topic of one channel in one band, e.g. ``/analysis/sim/floor/mid/z/low/spectrum``."""
    return f'/analysis/{_check_source(source)}/{location}/{axis}/{band}/spectrum'


#: The viewer topics of ``live_view``: images of the live maps (sensor_msgs/Image, rgb8).
SPEED_MAP_TOPIC = '/view/speed_frequency_map'
VECTOR3_STAMPED_TYPE = 'geometry_msgs/msg/Vector3Stamped'
IMAGE_TYPE = 'sensor_msgs/msg/Image'


def trace_topic(source: str, location: str) -> str:
    """The decimated waveform of one location (Vector3Stamped), e.g. ``/view/measured/floor/mid/trace``."""
    return f'/view/{_check_source(source)}/{location}/trace'


def spectrogram_topic(source: str) -> str:
    """The spectrogram image of a source's watched channel, e.g. ``/view/sim/spectrogram``."""
    return f'/view/{_check_source(source)}/spectrogram'
