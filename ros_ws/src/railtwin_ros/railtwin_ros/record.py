"""``record``: write chosen topics to an MCAP bag (the twin's ``ros2 bag record``).

Subscriptions take the serialized messages (``raw=True``), in rounds of the node's intake
(:class:`railtwin_ros.draining.PolledIntake`, 20 a second: a message's log time is the node
clock when its round took it, at most a round after it arrived), and hand them to the core
:class:`railtwin.bag.recorder.Recorder`, which writes chunked, zstd-compressed MCAP with CRCs
and the full message definitions, flushes a chunk every second, and counts lost, repeated and
out-of-order blocks from ``first_sample_index``. SIGINT and SIGTERM close the bag cleanly and
print the summary as JSON; after a ``kill -9``, ``railtwin bag recover`` salvages the bag.
"""

from __future__ import annotations

import json
import sys
from typing import Any

from railtwin.bag.recorder import Recorder
from railtwin.bag.writer import FLUSH_INTERVAL_S
from railtwin.errors import RailtwinError
from railtwin.layout import load_layout
from railtwin.topics import ACCEL_BLOCK_TYPE, ODOMETRY_TYPE, SOURCES, accel_topic, odom_topic
from rclpy.node import Node

from railtwin_ros.draining import PolledIntake
from railtwin_ros.lifecycle import run_node
from railtwin_ros.msgtypes import message_class
from railtwin_ros.params import ParamSpec, declare
from railtwin_ros.qos import STREAM_QOS, stream_qos

SPECS = (
    ParamSpec('output', '', 'bag folder to create (must not exist)', read_only=True),
    ParamSpec(
        'topics', [''], 'topics to record (empty: the block and odometry topics of "sources")', read_only=True
    ),
    ParamSpec('sources', ['sim'], 'stream sources recorded when "topics" is empty', read_only=True),
    ParamSpec('qos', 'reliable', 'QoS of the subscriptions', choices=STREAM_QOS, read_only=True),
    ParamSpec('discovery_period', 0.5, 'how often topics of unknown type are looked up (s)', minimum=0.05),
)


class RecordNode(Node):
    """Records topics into an MCAP bag through the core recorder."""

    def __init__(self) -> None:
        super().__init__('record')
        p = declare(self, SPECS)
        if not p['output']:
            msg = 'parameter output: give the bag folder to write, e.g. -p output:=out/run1'
            raise RailtwinError(msg)
        bad = [s for s in p['sources'] if s not in SOURCES]
        if bad:
            msg = f'parameter sources: unknown source(s) {", ".join(bad)}'
            raise RailtwinError(msg)
        wanted = [t for t in p['topics'] if t]
        if not wanted:
            for source in p['sources']:
                wanted += [accel_topic(source, loc) for loc in load_layout().locations]
                wanted.append(odom_topic(source))
        self._recorder = Recorder(p['output'], metadata={'recorded_by': 'railtwin_ros/record'})
        self._qos = stream_qos(p['qos'])
        self._pending = set(wanted)
        self._intake = PolledIntake(self)
        self._subs: dict[str, Any] = {}
        for topic in wanted:
            known = _known_type(topic)
            if known:
                self._subscribe(topic, known)
        self.create_timer(float(p['discovery_period']), self._discover)
        # Without new messages no write checks the flush interval: the last blocks before a
        # pause or the end of a stream would stay in memory until the node stops.
        self.create_timer(FLUSH_INTERVAL_S / 4, self._recorder.flush_if_due)
        self.get_logger().info(f'recording {len(wanted)} topics to {p["output"]}')

    def _subscribe(self, topic: str, msgtype: str) -> None:
        cls = message_class(msgtype)

        def on_message(data: bytes) -> None:
            self._recorder.write(topic, msgtype, self.get_clock().now().nanoseconds, data)

        self._subs[topic] = self._intake.subscribe(cls, topic, on_message, self._qos, raw=True)
        self._pending.discard(topic)

    def _discover(self) -> None:
        if not self._pending:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self._pending and types:
                self._subscribe(topic, types[0])

    def close(self) -> None:
        """Close the bag and print the summary."""
        summary = self._recorder.close()
        if summary.get('lost_blocks'):
            self.get_logger().warning(
                f'lost {summary["lost_blocks"]} blocks ({summary["lost_samples"]} samples)'
            )
        sys.stdout.write(json.dumps(summary) + '\n')
        sys.stdout.flush()


def _known_type(topic: str) -> str | None:
    if topic.endswith('/accel'):
        return ACCEL_BLOCK_TYPE
    if topic.endswith('/odom'):
        return ODOMETRY_TYPE
    return None


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run railtwin_ros record``."""
    sys.exit(run_node(RecordNode, args))
