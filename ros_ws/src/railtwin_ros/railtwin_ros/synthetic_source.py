"""``synthetic_source``: publish a SYNTHETIC test stream on the layout's block topics.

A test-signal generator in the spirit of ``ros2 topic pub``: every channel of every chosen
location carries a sine of known frequency and amplitude, at the layout's sample rate, in
blocks, at a chosen multiple of real time, with odometry at a constant speed. It exists to
check transport (loss, order, stamps, throughput) with known answers; it is not a model.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from nav_msgs.msg import Odometry
from railtwin.blocks import AccelBlock, columns_of, sample_stamp_ns
from railtwin.layout import load_layout
from railtwin.odometry import OdomSample
from railtwin.topics import SOURCES, accel_topic, odom_topic
from railtwin_msgs.msg import AccelBlock as AccelBlockMsg
from rclpy.node import Node

from railtwin_ros.backpressure import publish_held, wait_delivered
from railtwin_ros.convert import block_to_msg, odom_to_msg
from railtwin_ros.gate import SubscriberGate
from railtwin_ros.lifecycle import finish, run_node
from railtwin_ros.params import ParamSpec, declare
from railtwin_ros.qos import STREAM_QOS, stream_qos

SPECS = (
    ParamSpec('source', 'sim', 'stream source of the topics', choices=SOURCES, read_only=True),
    ParamSpec('locations', [''], 'layout locations to publish (empty: all)', read_only=True),
    ParamSpec('sample_rate', 2000.0, 'sampling rate (Hz)', minimum=1.0, maximum=100000.0, read_only=True),
    ParamSpec('block_size', 100, 'samples per block', minimum=1, maximum=100000, read_only=True),
    ParamSpec('frequency', 3.5, 'sine frequency of every channel (Hz)', minimum=0.0, read_only=True),
    ParamSpec('amplitude', 1.0, 'sine amplitude (m/s^2)', minimum=0.0, read_only=True),
    ParamSpec('speed', 5.5556, 'constant vehicle speed of the odometry (m/s)', minimum=0.0, read_only=True),
    ParamSpec('rate', 1.0, 'publishing speed as a multiple of real time', minimum=0.01, maximum=1000.0),
    ParamSpec('duration', 0.0, 'stream length (s of signal); 0 publishes until stopped', minimum=0.0),
    ParamSpec('qos', 'reliable', 'QoS of the block topics', choices=STREAM_QOS, read_only=True),
    ParamSpec('start_delay', 0.5, 'wall time before the first block, for discovery (s)', minimum=0.0),
    ParamSpec(
        'min_subscribers',
        0,
        'after the delay, also wait until each block topic has this many matched subscribers; 0: no wait',
        minimum=0,
        read_only=True,
    ),
    ParamSpec('wait_timeout', 30.0, 'longest wait for min_subscribers (s); then start anyway', minimum=0.0),
)


class SyntheticSource(Node):
    """Publishes sine blocks on ``/<source>/<location>/accel`` and odometry on ``/<source>/odom``."""

    def __init__(self) -> None:
        super().__init__('synthetic_source')
        p = declare(self, SPECS)
        layout = load_layout()
        self._locations = [loc for loc in p['locations'] if loc] or list(layout.locations)
        self._columns = {loc: columns_of(layout, loc) for loc in self._locations}
        self._rate_hz = float(p['sample_rate'])
        self._block = int(p['block_size'])
        self._freq = float(p['frequency'])
        self._amp = float(p['amplitude'])
        self._speed = float(p['speed'])
        self._speedup = float(p['rate'])
        self._total = round(float(p['duration']) * self._rate_hz) or None
        qos = stream_qos(p['qos'])
        self._pubs = {
            loc: self.create_publisher(AccelBlockMsg, accel_topic(p['source'], loc), qos)
            for loc in self._locations
        }
        self._odom = self.create_publisher(Odometry, odom_topic(p['source']), qos)
        streams = {accel_topic(p['source'], loc): pub for loc, pub in self._pubs.items()}
        self._gate = SubscriberGate.on_publishers(
            self, streams, int(p['min_subscribers']), float(p['wait_timeout'])
        )
        self._not_before = time.monotonic() + float(p['start_delay'])
        self._start_ns = 0
        self._index = 0
        self._t0: float | None = None
        self.create_timer(0.005, self._tick)
        self.get_logger().info(
            f'SYNTHETIC sine {self._freq} Hz on {len(self._pubs)} locations at {self._speedup}x real time'
        )

    def _tick(self) -> None:
        if self._t0 is None:
            if time.monotonic() < self._not_before or not self._gate.is_open():
                return
            self._t0, self._start_ns = time.monotonic(), time.time_ns()
        due = int((time.monotonic() - self._t0) * self._rate_hz * self._speedup)
        while self._index + self._block <= due:
            if self._total is not None and self._index >= self._total:
                self.get_logger().info(f'published {self._index} samples per location; done')
                wait_delivered(self, [*self._pubs.values(), self._odom])
                finish(self)
                return
            self._publish_block()

    def _publish_block(self) -> None:
        idx = self._index
        n = self._block if self._total is None else min(self._block, self._total - idx)
        t = (idx + np.arange(n)) / self._rate_hz
        wave = (self._amp * np.sin(2 * np.pi * self._freq * t)).astype(np.float32)
        stamp = sample_stamp_ns(self._start_ns, idx, self._rate_hz)
        for loc, pub in self._pubs.items():
            chans, axes = self._columns[loc]
            block = AccelBlock(
                stamp_ns=stamp,
                location=loc,
                sample_rate=self._rate_hz,
                first_sample_index=idx,
                channels=chans,
                axes=axes,
                samples=np.repeat(wave[:, None], len(chans), axis=1),
            )
            publish_held(self, pub, block_to_msg(block))
        odom = OdomSample(stamp, self._speed * idx / self._rate_hz, self._speed)
        publish_held(self, self._odom, odom_to_msg(odom))
        self._index = idx + n


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run railtwin_ros synthetic_source``."""
    sys.exit(run_node(SyntheticSource, args))
