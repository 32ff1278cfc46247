"""``replay``: play a rosbag2 bag (MCAP or sqlite3) as topics, the twin's ``ros2 bag play``.

The ROS-free :class:`railtwin.bag.player.Player` schedules the messages with the timing of the
recorded stamps; this node publishes them as they fall due (serialized, no decoding), publishes
the bag time on ``/clock`` between them, and offers the controls of ``ros2 bag play``:
services ``~/pause``, ``~/resume``, ``~/toggle_paused`` (std_srvs/Trigger) and ``~/set_rate``
(railtwin_msgs/SetRate); the ``rate`` parameter can be changed while playing too. It ends by
itself at the end of the bag unless ``loop`` is set.

Bags of other systems play as they are: every topic of a message type installed here. A topic
whose type is not installed (rclpy needs its class to publish) and the topics the bag reader
leaves out (service events, types without a definition) are skipped with a warning each; a
bag with nothing left to play, or a named topic that cannot be played, is one error line.

A gap in the recording longer than ``max_gap`` seconds is skipped (logged as a warning, the
clock jumps across it) unless ``keep_gaps`` is set, in which case the replay waits it out in
wall time as the recording did.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

from railtwin.bag.player import DEFAULT_CLOCK_HZ, Player, PlayerOptions
from railtwin.blocks import NS_PER_S
from railtwin.errors import RailtwinError
from railtwin.follow import MAX_GAP_S
from railtwin.text import printable
from railtwin_msgs.srv import SetRate
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.utilities import ok
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from railtwin_ros.backpressure import publish_held, wait_delivered
from railtwin_ros.convert import time_msg
from railtwin_ros.gate import SubscriberGate
from railtwin_ros.lifecycle import finish, run_node
from railtwin_ros.msgtypes import message_class
from railtwin_ros.params import ParamSpec, declare
from railtwin_ros.qos import CLOCK_QOS, STREAM_QOS, stream_qos

SPECS = (
    ParamSpec('bag', '', 'bag folder to play (MCAP or sqlite3 rosbag2)', read_only=True),
    ParamSpec('rate', 1.0, 'playback rate, a multiple of real time', minimum=1e-3, maximum=1000.0),
    ParamSpec('loop', default=False, description='start again at the end of the bag', read_only=True),
    ParamSpec('start_offset', 0.0, 'start this many seconds into the bag (s)', minimum=0.0, read_only=True),
    ParamSpec('topics', [''], 'topics to play (empty: all)', read_only=True),
    ParamSpec('remap', [''], 'output names, each "from:=to"', read_only=True),
    ParamSpec(
        'clock',
        DEFAULT_CLOCK_HZ,
        'publish the bag time on /clock at this rate (Hz of wall time; 0: off)',
        minimum=0.0,
    ),
    ParamSpec('start_paused', default=False, description='begin paused (~/resume starts)', read_only=True),
    ParamSpec(
        'delay', 1.0, 'wall time to wait before playing, for discovery (s)', minimum=0.0, read_only=True
    ),
    ParamSpec(
        'wait_for_subscribers',
        [''],
        'after the delay, also wait until each of these topics has a subscriber (/topic:N: N of them)',
        read_only=True,
    ),
    ParamSpec('wait_timeout', 30.0, 'longest wait for those subscribers (s); then play anyway', minimum=0.0),
    ParamSpec('qos', 'reliable', 'QoS of the played topics', choices=STREAM_QOS, read_only=True),
    ParamSpec(
        'max_gap',
        MAX_GAP_S,
        'a step in bag time longer than this is a gap: skipped, the clock jumps across it (s)',
        minimum=0.01,
        read_only=True,
    ),
    ParamSpec(
        'keep_gaps', default=False, description='wait through gaps in wall time instead', read_only=True
    ),
)


def _remaps(items: list[str]) -> dict[str, str]:
    out = {}
    for item in (i for i in items if i):
        src, sep, dst = item.partition(':=')
        if not sep or not src or not dst:
            msg = f'parameter remap: {item!r} is not of the form from:=to'
            raise RailtwinError(msg)
        out[src] = dst
    return out


def _wanted(item: str) -> tuple[str, int]:
    """``/topic`` (one subscriber) or ``/topic:N`` (at least N subscribers)."""
    topic, sep, count = item.partition(':')
    if not sep:
        return topic, 1
    if not count.isdigit() or int(count) < 1:
        msg = f'parameter wait_for_subscribers: {item!r} is not /topic or /topic:N with N >= 1'
        raise RailtwinError(msg)
    return topic, int(count)


class ReplayNode(Node):
    """Publishes the messages of a bag on time, and its clock."""

    def __init__(self) -> None:
        super().__init__('replay')
        p = declare(self, SPECS)
        if not p['bag']:
            msg = 'parameter bag: give the bag folder to play, e.g. -p bag:=bags/reference_suspended_monorail'
            raise RailtwinError(msg)
        options = PlayerOptions(
            topics=tuple(t for t in p['topics'] if t) or None,
            remap=_remaps(p['remap']),
            start_offset=float(p['start_offset']),
            rate=float(p['rate']),
            loop=bool(p['loop']),
            start_paused=bool(p['start_paused']),
            clock_rate=float(p['clock']),
            max_gap=float(p['max_gap']),
            keep_gaps=bool(p['keep_gaps']),
        )
        self._player = Player(p['bag'], options)
        for skip in self._player.skipped:
            self.get_logger().warning(f'{skip.note()}: not played')
        qos = stream_qos(p['qos'])
        self._pubs: dict[str, Any] = {}
        unplayable: list[str] = []
        for topic, msgtype in self._player.topics.items():
            if options.topics is not None and topic not in options.topics:
                continue
            try:
                cls = message_class(msgtype)
            except RailtwinError as err:
                if options.topics is not None:  # asked for by name: it must play
                    msg = f'{p["bag"]}: topic {printable(topic)}: {err}'
                    raise RailtwinError(msg) from None
                self.get_logger().warning(f'skipped {printable(topic)}: {err}: not played')
                unplayable.append(topic)
                continue
            out = options.remap.get(topic, topic)
            self._pubs[out] = self.create_publisher(cls, out, qos)
        if unplayable:
            self._player.leave_out(unplayable)
        if not self._pubs:
            held = ', '.join(sorted({printable(t, 80) for t in self._player.topics.values()})) or 'no topic'
            msg = f'{p["bag"]}: nothing to play: no topic of an installed message type ({held})'
            raise RailtwinError(msg)
        self._clock_pub = self.create_publisher(Clock, '/clock', CLOCK_QOS)
        self.create_service(Trigger, '~/pause', self._pause)
        self.create_service(Trigger, '~/resume', self._resume)
        self.create_service(Trigger, '~/toggle_paused', self._toggle)
        self.create_service(SetRate, '~/set_rate', self._set_rate)
        self.add_on_set_parameters_callback(self._on_set)
        self.published = 0
        self.gaps = 0
        self._thread = threading.Thread(target=self._play, daemon=True)
        self._gate = SubscriberGate(
            self,
            dict(_wanted(t) for t in p['wait_for_subscribers'] if t),
            self._subscribers,
            float(p['delay']) + float(p['wait_timeout']),
        )
        self._not_before = time.monotonic() + float(p['delay'])
        self._start_timer = self.create_timer(0.05, self._start)
        self.get_logger().info(
            f'playing {p["bag"]}: {len(self._pubs)} topics at {options.rate}x'
            + (' (paused)' if options.start_paused else '')
        )

    def _start(self) -> None:
        if time.monotonic() < self._not_before or not self._gate.is_open():
            return
        self._start_timer.cancel()
        self._thread.start()

    def _subscribers(self, topic: str) -> int:
        # A played topic counts its DDS matches; any other topic its subscribers in the graph.
        pub = self._pubs.get(topic)
        return pub.get_subscription_count() if pub is not None else self.count_subscribers(topic)

    def _play(self) -> None:
        try:
            for event in self._player.play():
                if event.kind == 'message':
                    if held := publish_held(self, self._pubs[event.topic], event.data):
                        self._player.held(held)
                    self.published += 1
                elif event.kind == 'clock':
                    self._clock_pub.publish(Clock(clock=time_msg(event.stamp_ns)))
                elif event.kind == 'gap':
                    self._on_gap(event.log_ns, event.stamp_ns)
                else:
                    self.get_logger().info(f'loop {event.iteration}: back to the start of the bag')
        except RailtwinError as err:
            self.get_logger().error(str(err))
            finish(self, 2)
            return
        except Exception:
            if ok():
                raise
            return  # a publish cut short by the shutdown (SIGINT/SIGTERM while playing)
        self.get_logger().info(f'end of bag: {self.published} messages published')
        wait_delivered(self, self._pubs.values())
        finish(self)

    def _on_gap(self, before_ns: int, after_ns: int) -> None:
        self.gaps += 1
        self.get_logger().warning(
            f'gap of {(after_ns - before_ns) / NS_PER_S:.1f} s in the bag after '
            f'{(before_ns - self._player.start_ns) / NS_PER_S:.3f} s: skipped, the clock jumps across it'
            ' (keep_gaps:=true waits it out)'
        )
        self._clock_pub.publish(Clock(clock=time_msg(after_ns)))

    def _pause(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self._player.pause()
        res.success, res.message = True, 'paused'
        return res

    def _resume(self, _req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        self._player.resume()
        res.success, res.message = True, 'playing'
        return res

    def _toggle(self, req: Trigger.Request, res: Trigger.Response) -> Trigger.Response:
        return self._resume(req, res) if self._player.paused else self._pause(req, res)

    def _set_rate(self, req: SetRate.Request, res: SetRate.Response) -> SetRate.Response:
        try:
            self._player.set_rate(req.rate)
        except RailtwinError as err:
            res.success, res.message = False, str(err)
        else:
            res.success, res.message = True, f'rate {req.rate}'
        return res

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        for param in params:
            if param.name == 'rate':
                reason = SPECS[1].check(param.value)
                if reason is not None:
                    return SetParametersResult(successful=False, reason=reason)
                self._player.set_rate(float(param.value))
        return SetParametersResult(successful=True)

    def close(self) -> None:
        """Stop the player thread."""
        self._player.stop()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run railtwin_ros replay``."""
    sys.exit(run_node(ReplayNode, args))
