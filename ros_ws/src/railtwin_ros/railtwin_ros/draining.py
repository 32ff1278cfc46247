"""Subscriptions that take every queued message of a topic at once, within a time budget.

rclpy's executor takes one message per ready subscription per wait, and rebuilds its wait set in
between. A node that subscribes to topics of different rates (0.1 s blocks beside 50 Hz
odometry) then drains its fastest topic no faster than its waits go round: profiled at 10x,
analysis_node spent 40 % of its time in the executor and fell behind on odometry alone, which
under the reliable KEEP_ALL profile holds the replay back (back-pressure) to about real time.
Taking what is already queued in the same callback gives each message, not each topic, its
turn, and saves a wait per message; the budget bounds how long other callbacks (timers) wait.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription

#: Wall time (s) one callback may spend taking queued messages of its topic before it hands the
#: executor back: 10 ms keeps a 0.25 s poll timer on time while a backlog is taken.
DRAIN_BUDGET_S = 0.01


def subscribe_draining(  # create_subscription's own arguments
    node: Node,
    msg_type: Any,  # any message class
    topic: str,
    callback: Callable[[Any], None],
    qos: QoSProfile,
    *,
    raw: bool = False,
    budget_s: float = DRAIN_BUDGET_S,
) -> Subscription:
    """``node.create_subscription`` whose callback also takes the topic's queued messages."""
    holder: list[Subscription] = []

    def on_message(msg: Any) -> None:  # any message class
        callback(msg)
        take_queued(holder[0], callback, until=time.perf_counter() + budget_s)

    holder.append(node.create_subscription(msg_type, topic, on_message, qos, raw=raw))
    return holder[0]


def take_queued(
    sub: Subscription,
    callback: Callable[[Any], None],
    *,
    until: float = math.inf,
    most: int | None = None,
) -> int:
    """Pass the messages ``sub`` already holds to ``callback``; returns how many were taken.

    Stops when none is left, after ``most`` messages, or once ``time.perf_counter()`` passes
    ``until``, whichever comes first.
    """
    taken = 0
    while (most is None or taken < most) and time.perf_counter() < until:
        with sub.handle:
            got = sub.handle.take_message(sub.msg_type, sub.raw)
        if got is None:
            break
        callback(got[0])
        taken += 1
    return taken
