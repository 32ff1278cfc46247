"""Subscriptions that take every queued message of a topic at once, within a time budget.

Two forms: a callback that also takes what its topic has queued (:func:`subscribe_draining`),
and a timer that takes from many topics in rounds (:class:`PolledIntake`).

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

from rclpy.callback_groups import CallbackGroup
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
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


#: Wall time (s) between two rounds of a :class:`PolledIntake`: 20 rounds a second. At 1x the
#: demo's analysis_node receives about 560 messages a second on 54 topics, one executor wake-up
#: each when every message is a callback; a round takes what has arrived since the last one.
INTAKE_PERIOD_S = 0.05
#: Wall time (s) one round may spend before it hands the executor back (the node's own timers).
INTAKE_BUDGET_S = 0.1


class _NeverExecuted(CallbackGroup):
    """A callback group whose entities the executor leaves out of its wait sets."""

    def can_execute(self, entity: object) -> bool:
        del entity
        return False

    def beginning_execution(self, entity: object) -> bool:
        del entity
        return False

    def ending_execution(self, entity: object) -> None:
        del entity


class PolledIntake:
    """Stream subscriptions that a timer of the node takes from, instead of a wake-up per message.

    An executor wake-up costs far more than taking a message: it rebuilds its wait set of every
    subscription and timer of the node, waits, and dispatches one callback. With a wake-up per
    message, the demo's analysis_node spent 0.37-0.41 CPU-s per second of data at 1x (make
    bench), a fifth of that at 10x where the draining callbacks found messages queued; taking in
    rounds, 0.21 at 1x in the same trial (most of the rest was waking for /clock). The intake's
    subscriptions belong to a callback group the executor never runs, so DDS keeps their
    messages in the reader's history until a round of the intake's timer takes them all; the
    reliable KEEP_ALL profile loses nothing meanwhile (a full history holds the publisher back).

    Only RELIABLE KEEP_ALL subscriptions are polled: a KEEP_LAST reader (``sensor_data``) would
    drop what overflows its depth between two rounds, so those stay draining callbacks.
    Subscriptions made with ``first=True`` (odometry), polled or draining, are taken before the
    others in each round and by :meth:`take_first`, so that blocks find the speed that arrived
    with them.
    """

    def __init__(
        self, node: Node, period_s: float | None = INTAKE_PERIOD_S, budget_s: float = INTAKE_BUDGET_S
    ) -> None:
        """Rounds every ``period_s`` of wall time; ``None``: only when the node calls :meth:`take`."""
        self._node = node
        self._budget_s = budget_s
        self._group = _NeverExecuted()
        self._first: list[tuple[Subscription, Callable[[Any], None]]] = []
        self._rest: list[tuple[Subscription, Callable[[Any], None]]] = []
        self._start = 0
        self.rounds = 0
        if period_s is not None:
            node.create_timer(period_s, self.take, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def subscribe(  # create_subscription's own arguments
        self,
        msg_type: Any,  # any message class
        topic: str,
        callback: Callable[[Any], None],
        qos: QoSProfile,
        *,
        raw: bool = False,
        first: bool = False,
    ) -> Subscription:
        """Subscribe ``callback`` to ``topic``: polled if ``qos`` is reliable KEEP_ALL, else draining."""
        polled = qos.reliability == ReliabilityPolicy.RELIABLE and qos.history == HistoryPolicy.KEEP_ALL
        if polled:
            sub = self._node.create_subscription(
                msg_type, topic, callback, qos, raw=raw, callback_group=self._group
            )
            (self._first if first else self._rest).append((sub, callback))
        else:
            sub = subscribe_draining(self._node, msg_type, topic, callback, qos, raw=raw)
            if first:  # still taken first by rounds and by take_first
                self._first.append((sub, callback))
        return sub

    def take_first(self, most: int | None = None) -> int:
        """Only what the ``first`` topics hold (at most ``most`` of each); returns how many.

        For a node that needs them before it handles a message of another topic (analysis_node:
        the odometry that has arrived, before a block is analysed).
        """
        return sum(take_queued(sub, cb, most=most) for sub, cb in self._first)

    def take(self) -> int:
        """One round: every queued message, the ``first`` topics first; returns how many.

        The other topics are taken from where the last round began plus one, so that a round cut
        short by the budget does not always leave the same topics for later.
        """
        until = time.perf_counter() + self._budget_s
        taken = sum(take_queued(sub, cb, until=until) for sub, cb in self._first)
        n = len(self._rest)
        for i in range(n):
            sub, cb = self._rest[(self._start + i) % n]
            taken += take_queued(sub, cb, until=until)
        self._start = (self._start + 1) % n if n else 0
        self.rounds += 1
        return taken
