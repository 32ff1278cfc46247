"""``live_view``: watch a running twin session in a browser and in Foxglove or PlotJuggler.

Subscribes to the odometry, the analysis spectra (``/analysis/spectrum``, the spectra of one
band kept), ``/analysis/detections``, ``/diagnostics`` and the block streams of the
traced locations, and offers them three ways:

- a page on ``http://127.0.0.1:<port>/`` (core ``railtwin.live``): live speed, spectra per
  location for measured and twin, a time-scrolling spectrogram and the speed-frequency map of
  the watched channel, its waveform (min/max per pixel column), active findings, diagnostics;
- ROS topics a viewer plots without filters (the analysis's own per-channel spectra are
  analysis_node's ``split_spectra``):
  ``/view/<source>/<location>/trace`` (``geometry_msgs/Vector3Stamped``, m/s^2 per axis, one
  message per output sample: the acceleration low-passed and decimated to ``trace_rate``, see
  :class:`railtwin.live.traces.TraceDecimator`; NaN for an axis the stream does not carry),
  ``/view/<source>/spectrogram`` (``sensor_msgs/Image``, rgb8: x record time, newest at the
  right, y frequency upwards, 60 dB of viridis) and ``/view/speed_frequency_map`` (the same
  image of the measured speed-frequency map: x speed, y frequency);
- Foxglove's WebSocket protocol on ``ws://127.0.0.1:<foxglove_port>`` from Foxglove's own SDK:
  the same topics as JSON channels shaped like the ROS messages (so one layout's message paths
  serve a live session and the recorded bag), the spectra of the band one channel per channel
  named as the split topics (``/analysis/<source>/<location>/<axis>/<band>/spectrum``, made
  here from ``/analysis/spectrum``: the analysis pays for no extra topic), the images as
  ``foxglove.RawImage``, logged at their header stamps.

Nothing a client sends changes anything by default: the page is GET-only and the Foxglove
server is started without capabilities. ``foxglove_capabilities`` switches some on explicitly
(``parameters``: a client reads and sets this node's writable parameters, through the same
checks as ``ros2 param set``; ``time``: the server announces the node's clock); each is logged
as a warning. Both servers bind to 127.0.0.1; another ``host`` is explicit and logged as a
warning.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable
from typing import Any, cast

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from railtwin.analysis.config import HIGH_BAND, LOW_BAND
from railtwin.errors import RailtwinError
from railtwin.layout import load_layout
from railtwin.live.server import LiveServer, check_host
from railtwin.live.state import FindingUpdate, LiveState, SpectrumUpdate
from railtwin.live.traces import TraceDecimator
from railtwin.topics import (
    DETECTION_TOPIC,
    DETECTION_TYPE,
    DIAGNOSTICS_TOPIC,
    ODOMETRY_TYPE,
    SOURCES,
    SPECTRUM_TOPIC,
    SPECTRUM_TYPE,
    SPEED_MAP_TOPIC,
    VECTOR3_STAMPED_TYPE,
    accel_topic,
    odom_topic,
    spectrogram_topic,
    spectrum_topic,
    trace_topic,
)
from railtwin_msgs.msg import AccelBlock, Detection, Spectrum
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image

from railtwin_ros.lifecycle import run_node
from railtwin_ros.params import ParamSpec, declare, refusal
from railtwin_ros.qos import DIAGNOSTICS_QOS, LATCHED_QOS, stream_qos

MAP_TOPIC = SPEED_MAP_TOPIC
#: Spectra held for the page between two takes: one analysis poll's burst of the shown band at
#: 20x, both sources (0.25 s of wall time x 20 x 39 channels x 2 sources = 390), with margin.
SPECTRUM_DEPTH = 500
#: Locations traced by default: the ones the shipped layouts plot.
TRACED = ('floor/mid', 'floor/front', 'bogie1/frame', 'bogie1/axle1')
#: ``trace_locations`` value that traces every location of the layout (all 39 channels).
ALL = 'all'
#: Foxglove capabilities that can be switched on, and what each lets a client do.
CAPABILITIES = {
    'parameters': "read and set live_view's writable parameters (watch_channel)",
    'time': "receive the node's clock as the server time",
}


SPECS = (
    ParamSpec('host', '127.0.0.1', 'address of the page and the Foxglove server (loopback)', read_only=True),
    ParamSpec('port', 8642, 'HTTP port of the page (0: a free one, logged)', 0, 65535, read_only=True),
    ParamSpec(
        'foxglove_port', 8765, 'Foxglove WebSocket port (0: a free one; -1: off)', -1, 65535, read_only=True
    ),
    ParamSpec(
        'foxglove_capabilities',
        [''],
        f'what a Foxglove client may do (empty: nothing, read-only): {", ".join(CAPABILITIES)}',
        read_only=True,
    ),
    ParamSpec('watch_channel', 33, 'channel of the spectrogram, map and waveform (33: floor/mid z)', 1, 39),
    ParamSpec(
        'band',
        LOW_BAND.name,
        'analysis band whose spectra are shown',
        choices=(LOW_BAND.name, HIGH_BAND.name),
        read_only=True,
    ),
    ParamSpec(
        'trace_locations',
        list(TRACED),
        "locations with a /view/<source>/<location>/trace topic (['all']: every location; ['']: none)",
        read_only=True,
    ),
    ParamSpec(
        'trace_rate',
        50.0,
        'output rate of the traces (Hz of the record; anti-aliased below 0.4 x this)',
        minimum=1.0,
        maximum=2000.0,
        read_only=True,
    ),
    ParamSpec('image_period', 1.0, 'wall time between images (s)', minimum=0.1, read_only=True),
)


class LiveView(Node):
    """Serves the live page and Foxglove; publishes the viewer topics."""

    def __init__(self) -> None:
        super().__init__('live_view')
        p = declare(self, SPECS)
        warning = check_host(str(p['host']))
        if warning:
            self.get_logger().warning(warning)
        self._layout = load_layout()
        capabilities = [c for c in p['foxglove_capabilities'] if c]
        if bad := [c for c in capabilities if c not in CAPABILITIES]:
            known = ', '.join(CAPABILITIES)
            msg = f'parameter foxglove_capabilities: unknown {", ".join(bad)} (known: {known})'
            raise RailtwinError(msg)
        traced = [loc for loc in p['trace_locations'] if loc]
        if traced == [ALL]:
            traced = list(self._layout.locations)
        for loc in traced:
            self._layout.at(loc)  # an unknown location: one-line LayoutError
        self._traced = set(traced)
        self._trace_rate = float(p['trace_rate'])
        self.state = LiveState(int(p['watch_channel']))
        self._watch_place()
        self._trace_pubs: dict[tuple[str, str], Any] = {}
        self._decimators: dict[tuple[str, str], TraceDecimator] = {}
        self._block_subs: dict[tuple[str, str], Any] = {}
        self._map_pub = self.create_publisher(Image, MAP_TOPIC, 1)
        self._gram_pubs = {src: self.create_publisher(Image, spectrogram_topic(src), 1) for src in SOURCES}
        self._fox = (
            _Foxglove(self, str(p['host']), int(p['foxglove_port']), capabilities)
            if int(p['foxglove_port']) >= 0
            else None
        )
        for cap in capabilities:
            self.get_logger().warning(
                f'Foxglove capability {cap} switched on: a client may {CAPABILITIES[cap]}'
            )
        # Best effort: a viewer that falls behind drops spectra; it must never make the analysis
        # wait for its acknowledgements (a reliable reader that is slow holds a reliable writer).
        viewer_qos = QoSProfile(
            reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST, depth=SPECTRUM_DEPTH
        )
        self._band = str(p['band'])
        for source in SOURCES:
            self.create_subscription(Odometry, odom_topic(source), self._odom_cb(source), 10)
        # One topic for every band (rclpy of Jazzy has no content-filtered subscriptions): the
        # callback keeps the shown band, which costs a deserialisation of the others here, never
        # a writer per channel in the analysis.
        self.create_subscription(Spectrum, SPECTRUM_TOPIC, self._on_spectrum, viewer_qos)
        self.create_subscription(Detection, DETECTION_TOPIC, self._on_detection, LATCHED_QOS)
        self.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self._on_diagnostics, DIAGNOSTICS_QOS)
        for loc in sorted(self._traced | {self._layout.channel(self.state.watch_channel).location}):
            self._follow(loc)
        self.add_on_set_parameters_callback(self._on_set)
        self.add_post_set_parameters_callback(self._after_set)
        self.create_timer(
            float(p['image_period']), self._publish_images, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self.server = LiveServer(self.state.snapshot, str(p['host']), int(p['port']))
        self.server.start()
        fox = f'; Foxglove ws://{p["host"]}:{self._fox.port}' if self._fox else ''
        self.get_logger().info(f'live view on {self.server.url}{fox}')

    # -- parameters -------------------------------------------------------------------------

    def _watch_place(self) -> None:
        ch = self._layout.channel(self.state.watch_channel)
        self.state.place_watch(ch.location, ch.axis)

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        reason = refusal(SPECS, params)
        return SetParametersResult(successful=reason is None, reason=reason or '')

    def _after_set(self, params: list[Parameter]) -> None:
        if self._fox:
            self._fox.parameters_changed({p.name: p.value for p in params})
        for param in params:
            if param.name == 'watch_channel':
                self.state.watch(int(param.value))
                self._watch_place()
                self._follow(self._layout.channel(int(param.value)).location)

    # -- subscriptions ----------------------------------------------------------------------

    def _follow(self, location: str) -> None:
        """Subscribe to the blocks of a location (both sources), once."""
        qos = stream_qos('sensor_data')  # a viewer may drop blocks; the analysis never does
        for source in SOURCES:
            if (source, location) not in self._block_subs:
                self._block_subs[(source, location)] = self.create_subscription(
                    AccelBlock, accel_topic(source, location), self._block_cb(source, location), qos
                )

    def _odom_cb(self, source: str) -> Callable[[Odometry], None]:
        def on_odom(msg: Odometry) -> None:
            stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            self.state.on_speed(source, stamp, msg.twist.twist.linear.x)
            if self._fox and self._fox.wants(odom_topic(source)):
                v = msg.twist.twist.linear
                self._fox.log(
                    odom_topic(source),
                    {
                        'header': _header_json(msg.header),
                        'child_frame_id': msg.child_frame_id,
                        'pose': {'pose': {'position': {'x': msg.pose.pose.position.x}}},
                        'twist': {'twist': {'linear': {'x': v.x, 'y': v.y, 'z': v.z}}},
                    },
                    _ns(msg.header.stamp),
                    ODOMETRY_TYPE,
                )

        return on_odom

    def _on_spectrum(self, msg: Spectrum) -> None:
        if msg.band != self._band:
            return
        freqs = np.asarray(msg.frequencies, dtype=np.float32)
        amp = np.asarray(msg.amplitude, dtype=np.float32)
        stamp = _ns(msg.header.stamp)
        self.state.on_spectrum(
            SpectrumUpdate(
                msg.source, msg.header.frame_id, int(msg.channel), msg.axis, msg.speed, freqs, amp,
                msg.dominant_frequency, stamp * 1e-9,
            )
        )  # fmt: skip
        if self._fox:
            topic = spectrum_topic(msg.source, msg.header.frame_id, msg.axis, msg.band)
            if self._fox.wants(topic):
                self._fox.log(topic, _spectrum_json(msg, freqs, amp), stamp, SPECTRUM_TYPE)

    def _on_detection(self, msg: Detection) -> None:
        f = FindingUpdate(
            msg.source, msg.kind_name, msg.label, msg.state == Detection.STATE_ACTIVE, msg.frequency,
            msg.speed_min, msg.speed_max, msg.confidence, msg.summary,
        )  # fmt: skip
        self.state.on_finding(f)
        if self._fox:
            record = {
                'header': _header_json(msg.header),
                **{k: getattr(msg, k) for k in _DETECTION_FIELDS},
                'channels': [int(c) for c in msg.channels],
            }
            self._fox.log(DETECTION_TOPIC, record, _ns(msg.header.stamp), DETECTION_TYPE)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        statuses = []
        for status in msg.status:
            level = status.level[0] if isinstance(status.level, bytes) else int(status.level)
            self.state.on_diagnostic(status.name, level, status.message)
            statuses.append(
                {
                    'level': level,
                    'name': status.name,
                    'message': status.message,
                    'hardware_id': status.hardware_id,
                    'values': [{'key': kv.key, 'value': kv.value} for kv in status.values],
                }
            )
        if self._fox and statuses:
            record = {'header': _header_json(msg.header), 'status': statuses}
            self._fox.log(DIAGNOSTICS_TOPIC, record, None, 'diagnostic_msgs/msg/DiagnosticArray')

    def _block_cb(self, source: str, location: str) -> Callable[[AccelBlock], None]:
        key = (source, location)
        if location in self._traced:
            self._trace_pubs[key] = self.create_publisher(Vector3Stamped, trace_topic(source, location), 50)

        def on_block(msg: AccelBlock) -> None:
            n = len(msg.channels)
            if n == 0 or not msg.sample_rate > 0:
                return
            x = np.asarray(msg.samples, dtype=np.float32).reshape(-1, n)
            axes = [str(a) for a in msg.axes]
            t0 = _ns(msg.header.stamp) * 1e-9
            self.state.on_samples(source, location, axes, t0, float(msg.sample_rate), x)
            pub = self._trace_pubs.get(key)
            if pub is not None:
                self._trace(key, pub, msg, axes, t0, x)

        return on_block

    def _trace(  # noqa: PLR0917  # one block's parts, already unpacked by the caller
        self, key: tuple[str, str], pub: Any, msg: AccelBlock, axes: list[str], t0: float, x: Any
    ) -> None:
        dec = self._decimators.get(key)
        if dec is None or dec.rate != msg.sample_rate:
            dec = self._decimators[key] = TraceDecimator(float(msg.sample_rate), self._trace_rate)
        times, y = dec.add(int(msg.first_sample_index), t0, x)
        column = {a: i for i, a in enumerate(axes)}
        idx = [column.get(a) for a in ('x', 'y', 'z')]
        out = Vector3Stamped()
        out.header.frame_id = key[1]
        topic = trace_topic(*key)
        for t, row in zip(times.tolist(), y.tolist(), strict=True):
            ns = round(t * 1e9)
            out.header.stamp.sec, out.header.stamp.nanosec = divmod(ns, 1_000_000_000)
            vx, vy, vz = (row[i] if i is not None else math.nan for i in idx)
            out.vector.x, out.vector.y, out.vector.z = vx, vy, vz
            pub.publish(out)
            if self._fox and self._fox.wants(topic):  # shaped like Vector3Stamped, as the layouts read it
                record = {'header': _header_json(out.header), 'vector': {'x': vx, 'y': vy, 'z': vz}}
                self._fox.log(topic, record, ns, VECTOR3_STAMPED_TYPE)

    # -- images -----------------------------------------------------------------------------

    def _publish_images(self) -> None:
        images = [
            (spectrogram_topic(src), self.state.spectrogram_image(src), pub)
            for src, pub in self._gram_pubs.items()
        ]
        images.append((MAP_TOPIC, self.state.map_image('measured'), self._map_pub))
        stamp = self.get_clock().now()
        for topic, rgb, pub in images:
            if rgb is None:
                continue
            img = Image()
            img.header.stamp = stamp.to_msg()
            img.header.frame_id = topic.strip('/').replace('/', '_')
            img.height, img.width = int(rgb.shape[0]), int(rgb.shape[1])
            img.encoding = 'rgb8'
            img.step = img.width * 3
            img.data = rgb.tobytes()
            pub.publish(img)
            if self._fox:
                self._fox.image(topic, img.header.frame_id, rgb, stamp.nanoseconds)
        if self._fox:
            self._fox.tick(stamp.nanoseconds)

    def close(self) -> None:
        """Stop the page and the Foxglove server."""
        self.server.stop()
        if self._fox:
            self._fox.stop()


def _ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _header_json(header: Any) -> dict[str, Any]:
    return {
        'stamp': {'sec': int(header.stamp.sec), 'nsec': int(header.stamp.nanosec)},
        'frame_id': header.frame_id,
    }


#: Scalar fields of railtwin_msgs/Detection copied to Foxglove.
_DETECTION_FIELDS = (
    'kind', 'kind_name', 'label', 'state', 'source', 'frequency', 'wavelength', 'order', 'speed_min',
    'speed_max', 'confidence', 'evidence_windows', 'mode_kind', 'mode_frequency', 'summary',
)  # fmt: skip


def _spectrum_json(msg: Spectrum, freqs: Any, amp: Any) -> dict[str, Any]:
    """A Spectrum message as JSON, field for field (the PSD left out: the amplitude is drawn)."""
    return {
        'header': _header_json(msg.header),
        'source': msg.source,
        'channel': int(msg.channel),
        'axis': msg.axis,
        'band': msg.band,
        'window_length': msg.window_length,
        'frequency_resolution': msg.frequency_resolution,
        'speed': msg.speed,
        'decimated': bool(msg.decimated),
        'frequencies': freqs.tolist(),
        'amplitude': amp.tolist(),
        'dominant_frequency': msg.dominant_frequency,
        'dominant_amplitude': msg.dominant_amplitude,
        'wavelength': msg.wavelength,
        'rms': msg.rms,
    }


class _Foxglove:
    """Foxglove WebSocket server (foxglove-sdk) with one JSON channel per topic, made on first use.

    Started with the capabilities asked for only; ``parameters`` maps a client's get and set onto
    the node's own parameters (so ranges, read-only flags and the node's checks apply).
    """

    def __init__(self, node: Node, host: str, port: int, capabilities: list[str]) -> None:
        import foxglove  # noqa: PLC0415  # only when the Foxglove server is on
        from foxglove.websocket import Capability  # noqa: PLC0415

        caps = [{'parameters': Capability.Parameters, 'time': Capability.Time}[c] for c in capabilities]
        listener = _ParameterListener(node) if 'parameters' in capabilities else None
        try:
            self._server = foxglove.start_server(
                name='railtwin',
                host=host,
                port=port,
                capabilities=caps,
                server_listener=cast('Any', listener),
            )
        except Exception as err:  # the SDK raises its own error types
            msg = f'cannot start the Foxglove server on {host}:{port}: {err}'
            raise RailtwinError(msg) from err
        self._time = 'time' in capabilities
        self._parameters = 'parameters' in capabilities
        self._foxglove = foxglove
        self._channels: dict[str, Any] = {}
        self._images: dict[str, Any] = {}

    @property
    def port(self) -> int:
        return int(self._server.port)

    def wants(self, topic: str) -> bool:
        """Whether a message of ``topic`` is worth building.

        It is when its channel is not advertised yet or a client is subscribed to it; most of the
        time nobody is, and no JSON is made then.
        """
        ch = self._channels.get(topic)
        return ch is None or bool(ch.has_sinks())

    def log(self, topic: str, data: dict[str, Any], log_time_ns: int | None, ros_type: str) -> None:
        """A JSON message shaped like the ROS message.

        Its channel's schema bears the ROS type's name, so Foxglove's panels treat it as that type.
        """
        ch = self._channels.get(topic)
        if ch is None:
            schema = self._foxglove.Schema(
                name=ros_type, encoding='jsonschema', data=json.dumps(_schema(data)).encode()
            )
            ch = self._channels[topic] = self._foxglove.Channel(topic, message_encoding='json', schema=schema)
        ch.log(_finite(data), log_time=log_time_ns)

    def image(self, topic: str, frame_id: str, rgb: np.ndarray[Any, Any], log_time_ns: int) -> None:
        from foxglove.channels import RawImageChannel  # noqa: PLC0415
        from foxglove.messages import RawImage  # noqa: PLC0415

        ch = self._images.get(topic)
        if ch is None:
            ch = self._images[topic] = RawImageChannel(topic)
        h, w = rgb.shape[:2]
        ch.log(
            RawImage(frame_id=frame_id, width=w, height=h, encoding='rgb8', step=w * 3, data=rgb.tobytes()),
            log_time=log_time_ns,
        )

    def parameters_changed(self, values: dict[str, Any]) -> None:
        """Tell the clients subscribed to parameters (with the ``parameters`` capability)."""
        if self._parameters:
            from foxglove.websocket import Parameter as FoxParameter  # noqa: PLC0415

            self._server.publish_parameter_values(
                [
                    FoxParameter(k, value=list(v) if isinstance(v, list | tuple) else v)
                    for k, v in values.items()
                ]
            )

    def tick(self, now_ns: int) -> None:
        """Announce the server time (with the ``time`` capability)."""
        if self._time:
            self._server.broadcast_time(now_ns)

    def stop(self) -> None:
        self._server.stop()


class _ParameterListener:
    """Foxglove's parameter requests answered from, and applied to, the node's parameters."""

    def __init__(self, node: Node) -> None:
        self._node = node

    def _current(self, names: list[str]) -> list[Any]:
        from foxglove.websocket import Parameter as FoxParameter  # noqa: PLC0415

        wanted = names or sorted(self._node.get_parameters_by_prefix(''))
        out = []
        for name in wanted:
            if self._node.has_parameter(name):
                value = self._node.get_parameter(name).value
                out.append(
                    FoxParameter(name, value=list(value) if isinstance(value, list | tuple) else value)
                )
        return out

    def on_get_parameters(
        self, client: Any, param_names: list[str], request_id: str | None = None
    ) -> list[Any]:
        del client, request_id
        return self._current(param_names)

    def on_set_parameters(
        self, client: Any, parameters: list[Any], request_id: str | None = None
    ) -> list[Any]:
        """Each through ``Node.set_parameters``: descriptors, read-only flags and checks apply.

        The values after the request, refused ones unchanged, go back to the client.
        """
        del client, request_id
        names = [p.name for p in parameters]
        for p in parameters:
            if not self._node.has_parameter(p.name):
                continue
            value = p.get_value()
            current = self._node.get_parameter(p.name).value
            if isinstance(current, int) and isinstance(value, float) and value.is_integer():
                value = int(value)  # JSON does not tell 33 from 33.0
            result = self._node.set_parameters([Parameter(p.name, value=value)])[0]
            if not result.successful:
                self._node.get_logger().warning(f'Foxglove client: {p.name} refused: {result.reason}')
        return self._current(names)


def _finite(v: Any) -> Any:
    """NaN and infinities as null (JSON has none)."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_finite(x) for x in v]
    return v


def _schema(v: Any) -> dict[str, Any]:
    """A JSON schema of a record (from a first message), so Foxglove's panels offer its fields."""
    if isinstance(v, bool):
        return {'type': 'boolean'}
    if isinstance(v, int | float) or v is None:
        return {'type': ['number', 'null']}
    if isinstance(v, list):
        return {'type': 'array', 'items': _schema(v[0]) if v else {'type': ['number', 'null']}}
    if isinstance(v, dict):
        return {'type': 'object', 'properties': {k: _schema(x) for k, x in v.items()}}
    return {'type': 'string'}


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run railtwin_ros live_view``."""
    sys.exit(run_node(LiveView, args))
