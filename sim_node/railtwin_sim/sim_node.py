"""``sim_node``: the twin running beside the recorded run, on the same clock and speed.

Publishes ``/sim/<location>/accel`` for the 13 layout locations (channels the model does not
predict are listed as unavailable, never filled) and ``/sim/odom``, from the streaming
simulator of :mod:`railtwin.twin`. The speed follows an odometry topic (``/measured/odom`` of a
replay) or a profile given as parameters. Time is the node's ROS clock: wall time, or with
``use_sim_time`` the ``/clock`` of a replay, so the twin's blocks carry stamps on the recorded
timeline, sample-aligned, at any replay rate; when the clock stops the twin waits. Time steps
are events: following odometry, a step back in its stamps (a replay looped) or a forward gap
longer than ``max_gap`` (a replay skipped a gap in the recording) starts a new stream at index
0, and the twin never runs ahead of the odometry it has (by more than one block), so it never
simulates a gap at the last speed; with a profile, the clock going back or jumping a gap does
the same. Each restart is logged and counted in ``/diagnostics``.

Every preset parameter is a ROS parameter ``model.<key>`` (unit and source in its descriptor);
a change is validated in the on-set callback (refused with the reason) and takes effect at the
next block without a gap in the sample index. ``/diagnostics`` reports the node's state.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from railtwin.blocks import NS_PER_S, samples_to_ns
from railtwin.errors import RailtwinError
from railtwin.follow import MAX_GAP_S, BlockClock, BlockSlot, OdometrySpeed
from railtwin.layout import load_layout
from railtwin.topics import CALIBRATION_TOPIC, DIAGNOSTICS_TOPIC, accel_topic, odom_topic
from railtwin.twin import Twin, speed_profile
from railtwin_msgs.msg import AccelBlock as AccelBlockMsg
from railtwin_ros.backpressure import publish_held, wait_delivered
from railtwin_ros.convert import block_to_msg, odom_from_msg, odom_to_msg
from railtwin_ros.diagnostics import Level, Status, to_array
from railtwin_ros.draining import PolledIntake
from railtwin_ros.gate import SubscriberGate
from railtwin_ros.lifecycle import finish, run_node
from railtwin_ros.params import ParamSpec, declare, refusal
from railtwin_ros.qos import DIAGNOSTICS_QOS, LATCHED_QOS, STREAM_QOS, stream_qos
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String

if TYPE_CHECKING:
    from railtwin.dynamics.nonlinear.route import Route

MODEL_PREFIX = 'model.'


SPECS = (
    ParamSpec('preset', 'suspended_monorail', 'vehicle preset (name or TOML path)', read_only=True),
    ParamSpec('set', [''], 'start-up what-ifs as key=value (preset keys)', read_only=True),
    ParamSpec(
        'route_file',
        '',
        "route (CSV distance_m,curvature_per_m,cant_rad) in place of the preset's curve ('' for "
        "the preset's; nonlinear presets only)",
        read_only=True,
    ),
    ParamSpec(
        'sample_rate', 2000.0, 'output sampling rate (Hz)', minimum=1.0, maximum=20000.0, read_only=True
    ),
    ParamSpec(
        'block_size',
        200,
        'samples per published block (0.1 s at 2 kHz)',
        minimum=1,
        maximum=20000,
        read_only=True,
    ),
    ParamSpec(
        'speed_source',
        'odometry',
        'speed from odometry or a profile',
        choices=('odometry', 'profile'),
        read_only=True,
    ),
    ParamSpec(
        'odom_topic', '/measured/odom', 'odometry followed when speed_source is odometry', read_only=True
    ),
    ParamSpec(
        'profile', 'constant', 'speed profile kind', choices=('constant', 'ramp', 'steps'), read_only=True
    ),
    ParamSpec('speed_kmh', 20.0, 'constant speed, or ramp start (km/h)', minimum=0.0, read_only=True),
    ParamSpec('end_speed_kmh', 30.0, 'ramp end speed (km/h)', minimum=0.0, read_only=True),
    ParamSpec('ramp_duration', 0.0, 'ramp length, or ramps between steps (s)', minimum=0.0, read_only=True),
    ParamSpec(
        'steps_kmh', [10.0, 15.0, 20.0, 25.0, 30.0], 'speeds of the steps profile (km/h)', read_only=True
    ),
    ParamSpec('step_duration', 20.0, 'length of each step (s)', minimum=0.0, read_only=True),
    ParamSpec('duration', 0.0, 'with a profile: stop after this much signal (s); 0 runs on', minimum=0.0),
    ParamSpec(
        'start_delay', 1.0, 'with a profile: wall time before the stream, for discovery (s)', minimum=0.0
    ),
    ParamSpec(
        'max_gap',
        MAX_GAP_S,
        'a forward step in time longer than this is a gap: the twin restarts across it (s)',
        minimum=0.01,
        read_only=True,
    ),
    ParamSpec(
        'seed', 0, 'seed of the random parts (irregularity phases, sensor noise)', minimum=0, read_only=True
    ),
    ParamSpec(
        'min_subscribers',
        0,
        'start the stream (and, following, subscribe to the odometry) only when each accelerometer'
        ' topic has this many matched subscribers, so that none misses its start; 0: no wait',
        minimum=0,
        read_only=True,
    ),
    ParamSpec(
        'wait_timeout',
        30.0,
        'longest wait for min_subscribers (s); then start anyway',
        minimum=0.0,
        read_only=True,
    ),
    ParamSpec('qos', 'reliable', 'QoS of the published streams', choices=STREAM_QOS, read_only=True),
    ParamSpec(
        'adopt_calibration',
        default=False,
        description='adopt the settled values on /analysis/calibration at the next block',
        read_only=True,
    ),
    ParamSpec(
        'tick_period', 0.02, 'wall time between checks for due blocks (s)', minimum=0.001, read_only=True
    ),
    ParamSpec(
        'diagnostics_period', 1.0, 'wall time between /diagnostics messages (s)', minimum=0.1, read_only=True
    ),
)


class SimNode(Node):
    """The twin on ROS 2."""

    def __init__(self) -> None:
        super().__init__('sim_node')
        p = declare(self, SPECS)
        layout = load_layout()
        self._twin = Twin(
            p['preset'],
            [s for s in p['set'] if s],
            layout=layout,
            sample_rate=p['sample_rate'],
            seed=p['seed'],
            # Calibration identifies the out-of-roundness per axle: hold it in that form.
            per_axle=bool(p['adopt_calibration']),
            route=_route(p['route_file']),
        )
        self._declare_model_parameters()
        self.add_on_set_parameters_callback(self._on_set)
        self._clock_blocks = BlockClock(
            float(p['sample_rate']), int(p['block_size']), max_gap_s=float(p['max_gap'])
        )
        # Following, the twin may run ahead of the newest odometry by one block at most.
        self._hold_ns = samples_to_ns(int(p['block_size']), float(p['sample_rate']))
        self._follow = p['speed_source'] == 'odometry'
        self._odometry = OdometrySpeed(max_gap_s=float(p['max_gap']))
        self._profile = (
            None
            if self._follow
            else speed_profile(
                p['profile'],
                speed_kmh=p['speed_kmh'],
                end_kmh=p['end_speed_kmh'],
                ramp_s=p['ramp_duration'],
                steps_kmh=p['steps_kmh'],
                step_s=p['step_duration'],
            )
        )
        self._end_index = round(p['duration'] * p['sample_rate']) or None
        self._not_before = time.monotonic() + float(p['start_delay'])
        qos = stream_qos(p['qos'])
        self._pubs = {
            loc: self.create_publisher(AccelBlockMsg, accel_topic('sim', loc), qos)
            for loc in layout.locations
        }
        self._odom_pub = self.create_publisher(Odometry, odom_topic('sim'), qos)
        self._diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAGNOSTICS_QOS)
        streams = {accel_topic('sim', loc): pub for loc, pub in self._pubs.items()}
        # Following, the odometry subscription itself waits behind the gate: a replay that waits
        # for its subscriber then starts only once the twin's own listeners are matched.
        self._gate: SubscriberGate | None = SubscriberGate.on_publishers(
            self, streams, int(p['min_subscribers']), float(p['wait_timeout'])
        )
        self._qos = qos
        self._odom_topic = p['odom_topic']
        # Odometry is taken by the tick itself (reliable streams), not a wake-up per message.
        self._intake = PolledIntake(self, period_s=None)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(float(p['tick_period']), self._tick, clock=steady)
        self.create_timer(float(p['diagnostics_period']), self._publish_diagnostics, clock=steady)
        if p['adopt_calibration']:
            self.create_subscription(String, CALIBRATION_TOPIC, self._on_calibration, LATCHED_QOS)
        self._stats = {'blocks': 0, 'compute_s': 0.0}
        self._window = (time.monotonic(), time.process_time(), 0)
        self._state = 'waiting for subscribers' if p['min_subscribers'] else self._waiting_state()
        source = f'following {p["odom_topic"]}' if self._follow else f'{p["profile"]} profile'
        self.get_logger().info(
            f'twin {self._twin.preset.name}, {source}, blocks of {p["block_size"]} samples'
        )

    # -- parameters ---------------------------------------------------------------

    def _declare_model_parameters(self) -> None:
        for param in self._twin.parameters:
            desc = ParameterDescriptor(description=f'{param.unit}; source: {param.source}')
            if param.choices:
                desc.additional_constraints = f'one of: {", ".join(param.choices)}'
            elif param.check != 'any':
                desc.additional_constraints = str(param.check)
            value = param.value if isinstance(param.value, str) else float(param.value)
            self.declare_parameter(MODEL_PREFIX + param.key, value, desc)

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        # One validation for every change, as at start-up: the node's own parameters against
        # their specs, the model's through the twin (the same check as `railtwin ... --set`).
        # Nothing is applied unless the whole set is accepted.
        reason = refusal(SPECS, params)
        if reason is not None:
            return SetParametersResult(successful=False, reason=reason)
        changes = {
            p.name.removeprefix(MODEL_PREFIX): p.value for p in params if p.name.startswith(MODEL_PREFIX)
        }
        if changes:
            try:
                self._twin.apply(changes)
            except RailtwinError as err:
                return SetParametersResult(successful=False, reason=str(err))
            self.get_logger().info(f'what-if at the next block: {changes}')
        for param in params:
            if param.name == 'duration':
                self._end_index = round(param.value * self._clock_blocks.sample_rate) or None
        return SetParametersResult(successful=True)

    def _on_calibration(self, msg: String) -> None:
        """Identified values: set as model.<key> parameters (validated; applied at the next block)."""
        try:
            changes = dict(json.loads(msg.data).get('changes', {}))
        except (ValueError, AttributeError) as err:
            self.get_logger().warning(f'{CALIBRATION_TOPIC}: not a calibration record: {err}')
            return
        known = {p.key for p in self._twin.parameters}
        params = [
            Parameter(MODEL_PREFIX + k, value=float(v) if not isinstance(v, str) else v)
            for k, v in changes.items()
            if k in known
        ]
        if params:
            results = self.set_parameters(params)
            refused = [r.reason for r in results if not r.successful]
            if refused:
                self.get_logger().warning(f'calibration not adopted: {"; ".join(refused)}')
            else:
                self.get_logger().info(f'calibration adopted at the next block: {changes}')

    # -- streaming ----------------------------------------------------------------

    def _on_odom(self, msg: Odometry) -> None:
        odom = odom_from_msg(msg)
        last = self._odometry.last_stamp_ns
        if not self._odometry.add(odom):
            assert last is not None
            step = odom.stamp_ns - last
            what = 'went back in time' if step < 0 else f'jumped {step / NS_PER_S:.1f} s forward (a gap)'
            self.get_logger().info(f'{self._odom_topic} {what}: restarting the twin')
            # The new first sample is kept: it is the origin of the new stream.
            self._twin.restart()
            self._clock_blocks.restart(gap=step > 0)

    def _waiting_state(self) -> str:
        return 'waiting for odometry' if self._follow else 'waiting for the clock'

    def _gate_open(self) -> bool:
        if self._gate is None:
            return True
        if not self._gate.is_open():
            return False
        self._gate = None
        self._state = self._waiting_state()
        if self._follow:
            self._intake.subscribe(Odometry, self._odom_topic, self._on_odom, self._qos)
        return True

    def _origin(self, now_ns: int) -> int | None:
        if self._follow:
            return self._odometry.first_stamp_ns
        return now_ns if time.monotonic() >= self._not_before else None

    def _tick(self) -> None:
        if not self._gate_open():
            return
        self._intake.take()  # the odometry that has arrived, before the due blocks are made
        now = self.get_clock().now().nanoseconds
        if now <= 0:
            return  # use_sim_time and no /clock yet
        # Following, the odometry's own stamps say when the run restarts (one restart per loop
        # of a replay, whichever of /clock and the odometry arrives first); with a profile, the clock.
        if not self._follow and (step := self._clock_blocks.jumped(now)) is not None:
            what = 'went back' if step == 'back' else 'jumped forward past a gap'
            self.get_logger().info(f'clock {what}: restarting the twin')
            self._twin.restart()
        if self._clock_blocks.origin_ns is None:
            origin = self._origin(now)
            if origin is None:
                return
            self._clock_blocks.start(origin)
            self._state = 'running'
        started = time.perf_counter()
        newest = self._odometry.last_stamp_ns
        horizon = min(now, newest + self._hold_ns) if self._follow and newest is not None else now
        for slot in self._clock_blocks.due(horizon):
            if self._end_index is not None and slot.first_index >= self._end_index:
                self.get_logger().info(f'profile finished after {slot.first_index} samples')
                wait_delivered(self, [*self._pubs.values(), self._odom_pub])
                finish(self)
                return
            self._publish(slot)
        self._stats['compute_s'] += time.perf_counter() - started

    def _publish(self, slot: BlockSlot) -> None:
        if self._follow:
            speeds = self._odometry.speeds(self._clock_blocks.stamps(slot))
        else:
            assert self._profile is not None
            speeds = np.asarray(self._profile.speed_at(slot.times_s), dtype=np.float64)
        out = self._twin.step(slot, speeds)
        for loc, block in out.blocks.items():
            publish_held(self, self._pubs[loc], block_to_msg(block))
        publish_held(self, self._odom_pub, odom_to_msg(out.odom))
        self._stats['blocks'] += 1

    # -- monitoring ---------------------------------------------------------------

    def _publish_diagnostics(self) -> None:
        wall0, cpu0, index0 = self._window
        wall, cpu, index = time.monotonic(), time.process_time(), self._clock_blocks.next_index
        self._window = (wall, cpu, index)
        signal_s = (index - index0) / self._clock_blocks.sample_rate if index >= index0 else 0.0
        rtf = signal_s / (wall - wall0) if wall > wall0 else 0.0
        level: Level = 'OK' if self._state == 'running' else 'WARN'
        status = Status(
            level=level,
            name='sim_node: twin',
            message=self._state,
            hardware_id=self._twin.preset.name,
            values={
                'preset': self._twin.preset.name,
                'real_time_factor': rtf,
                'cpu_share_of_one_core': (cpu - cpu0) / (wall - wall0) if wall > wall0 else 0.0,
                'samples_published': index,
                'blocks_published': self._stats['blocks'],
                'restarts': self._clock_blocks.restarts,
                'time_gaps': self._clock_blocks.gaps,
                'what_ifs_applied': self._twin.changes,
                'overrides': ', '.join(f'{p.key}={p.value}' for p in self._twin.parameters if p.overridden)
                or 'none',
            },
        )
        self._diag_pub.publish(to_array([status], self.get_clock().now()))


def _route(path: str) -> Route | None:
    """The route file's route, or None (the nonlinear dynamics are imported only for one)."""
    if not path:
        return None
    from railtwin.dynamics.nonlinear.route import Route  # noqa: PLC0415  # numba

    return Route.from_csv(Path(path))


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run railtwin_sim sim_node``."""
    sys.exit(run_node(SimNode, args))
