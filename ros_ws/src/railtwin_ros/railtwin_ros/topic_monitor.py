"""``topic_monitor``: receive block streams and account for every sample.

The twin's ``ros2 topic hz`` for block streams: subscribes to the block topics of a source
(all layout locations by default), counts blocks and samples per topic, lost and repeated
samples from ``first_sample_index``, and stamps that disagree with the sample rate. It prints
one status line per second and, at the end, a JSON summary on stdout (and to ``summary_path``).
It ends after ``expect_samples`` samples per topic, after ``timeout`` s without data once data
has arrived, or on Ctrl-C / SIGTERM.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from railtwin.blocks import sample_stamp_ns
from railtwin.continuity import ContinuityTracker
from railtwin.layout import load_layout
from railtwin.topics import SOURCES, accel_topic
from railtwin_msgs.msg import AccelBlock as AccelBlockMsg
from rclpy.node import Node

from railtwin_ros.convert import time_ns
from railtwin_ros.draining import PolledIntake
from railtwin_ros.lifecycle import finish, run_node
from railtwin_ros.params import ParamSpec, declare
from railtwin_ros.qos import STREAM_QOS, stream_qos

#: Largest disagreement between a block stamp and first stamp + index / rate (ns).
STAMP_TOLERANCE_NS = 1000

SPECS = (
    ParamSpec('source', 'sim', 'stream source to monitor', choices=SOURCES, read_only=True),
    ParamSpec(
        'topics', [''], 'block topics to monitor (empty: every layout location of the source)', read_only=True
    ),
    ParamSpec('qos', 'reliable', 'QoS of the subscriptions', choices=STREAM_QOS, read_only=True),
    ParamSpec('expect_samples', 0, 'end after this many samples on every topic (0: no limit)', minimum=0),
    ParamSpec(
        'timeout', 0.0, 'end after this long without data once data has arrived (s; 0: never)', minimum=0.0
    ),
    ParamSpec('summary_path', '', 'also write the JSON summary to this file', read_only=True),
    ParamSpec('quiet', default=False, description='no status lines, only the summary'),
    ParamSpec(
        'slow_ms', 0.0, 'test aid: busy time per received block (ms), to make a slow subscriber', minimum=0.0
    ),
    ParamSpec(
        'slow_until', 0, 'test aid: be slow only while the stream index is below this (0: always)', minimum=0
    ),
)


class TopicMonitor(Node):
    """Counts blocks, samples, losses and stamp errors per block topic."""

    def __init__(self) -> None:
        super().__init__('topic_monitor')
        p = declare(self, SPECS)
        topics = [t for t in p['topics'] if t] or [
            accel_topic(p['source'], loc) for loc in load_layout().locations
        ]
        self._expect = int(p['expect_samples'])
        self._timeout = float(p['timeout'])
        self._summary_path = str(p['summary_path'])
        self._quiet = bool(p['quiet'])
        self._slow_s = float(p['slow_ms']) / 1000.0
        self._slow_until = int(p['slow_until'])
        self._tracker = ContinuityTracker()
        self._stamp_errors: dict[str, int] = dict.fromkeys(topics, 0)
        self._first: dict[str, tuple[int, int, float]] = {}
        self._last_rx = 0.0
        self._first_rx = 0.0
        self._t_start = time.monotonic()
        self._printed = 0
        qos = stream_qos(p['qos'])
        intake = PolledIntake(self)
        for topic in topics:
            intake.subscribe(AccelBlockMsg, topic, self._callback(topic), qos)
        self.create_timer(0.2, self._tick)

    def _callback(self, topic: str) -> Callable[[AccelBlockMsg], None]:
        return lambda msg: self._on_block(topic, msg)

    def _on_block(self, topic: str, msg: AccelBlockMsg) -> None:
        n = len(msg.samples) // max(len(msg.channels), 1)
        idx = int(msg.first_sample_index)
        self._tracker.add(topic, idx, n)
        stamp = time_ns(msg.header.stamp)
        first = self._first.setdefault(topic, (stamp, idx, float(msg.sample_rate)))
        expected = sample_stamp_ns(first[0], idx - first[1], first[2])
        if abs(stamp - expected) > STAMP_TOLERANCE_NS:
            self._stamp_errors[topic] += 1
        self._last_rx = time.monotonic()
        self._first_rx = self._first_rx or self._last_rx
        if self._slow_s and (not self._slow_until or idx < self._slow_until):
            time.sleep(self._slow_s)

    def _tick(self) -> None:
        now = time.monotonic()
        if not self._quiet and now - self._t_start >= self._printed + 1:
            self._printed += 1
            s = self._tracker.streams
            sys.stderr.write(
                f'[topic_monitor] {len(s)} topics, {sum(x.blocks for x in s.values())} blocks, '
                f'{self._tracker.lost_samples} lost samples\n'
            )
        streams = self._tracker.streams
        if (
            self._expect
            and len(streams) == len(self._stamp_errors)
            and all(x.samples >= self._expect for x in streams.values())
        ) or (self._timeout and self._last_rx and now - self._last_rx > self._timeout):
            finish(self)

    def summary(self) -> dict[str, Any]:
        """Counts per topic and in total."""
        per_topic = self._tracker.summary()
        for topic, errors in self._stamp_errors.items():
            per_topic.setdefault(topic, {'blocks': 0, 'samples': 0, 'lost_samples': 0})['stamp_errors'] = (
                errors
            )
        return {
            'topics': per_topic,
            'lost_samples': self._tracker.lost_samples,
            'stamp_errors': sum(self._stamp_errors.values()),
            'silent_topics': sorted(t for t in self._stamp_errors if t not in self._tracker.streams),
            # Wall time from the first to the last block received: the span a rate is sustained.
            'receive_wall_s': round(self._last_rx - self._first_rx, 4),
        }

    def close(self) -> None:
        """Print and store the summary."""
        text = json.dumps(self.summary(), indent=2)
        sys.stdout.write(text + '\n')
        sys.stdout.flush()
        if self._summary_path:
            Path(self._summary_path).write_text(text + '\n', encoding='utf-8')


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run railtwin_ros topic_monitor``."""
    sys.exit(run_node(TopicMonitor, args))
