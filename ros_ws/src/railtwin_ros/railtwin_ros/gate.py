"""Hold a stream back until its subscribers are there, so that nobody misses its start.

DDS discovery takes from milliseconds to seconds on a loaded machine; a fixed start delay is
either too long or, now and then, too short, and a recorder that matches late loses the first
blocks of the twin. A :class:`SubscriberGate` opens when every watched topic has the wanted
number of subscribers, or when its timeout runs out, with one warning naming the topics that
are still short. On a node's own publishers it counts the DDS matches themselves
(``Publisher.get_subscription_count``), elsewhere the subscriptions in the ROS graph.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

from rclpy.node import Node
from rclpy.publisher import Publisher

_NAMED = 3  # topics named in the warning; the rest are counted


class SubscriberGate:
    """Opens once every watched topic has its wanted number of subscribers, or at the timeout.

    Args:
        node: The node that waits (for the warning).
        wanted: Subscribers wanted per topic; empty opens at once.
        count: Subscribers a topic has now.
        timeout_s: Longest wait (wall time from now); then the gate opens anyway.
    """

    def __init__(
        self, node: Node, wanted: Mapping[str, int], count: Callable[[str], int], timeout_s: float
    ) -> None:
        self._node = node
        self._wanted = dict(wanted)
        self._count = count
        self._deadline = time.monotonic() + timeout_s
        self._open = not self._wanted

    @classmethod
    def on_publishers(
        cls, node: Node, publishers: Mapping[str, Publisher], minimum: int, timeout_s: float
    ) -> SubscriberGate:
        """A gate on a node's own publishers: ``minimum`` matched subscriptions on each (0: open)."""
        wanted = dict.fromkeys(publishers, minimum) if minimum > 0 else {}
        return cls(node, wanted, lambda topic: publishers[topic].get_subscription_count(), timeout_s)

    def short(self) -> dict[str, int]:
        """Watched topics with fewer subscribers than wanted, and how many they have."""
        have = {topic: self._count(topic) for topic in self._wanted}
        return {topic: n for topic, n in have.items() if n < self._wanted[topic]}

    def is_open(self) -> bool:
        """True once the subscribers are there or the wait has timed out (and stays True)."""
        if self._open:
            return True
        short = self.short()
        if short and time.monotonic() < self._deadline:
            return False
        if short:
            named = [f'{t} ({n} of {self._wanted[t]})' for t, n in list(short.items())[:_NAMED]]
            rest = len(short) - len(named)
            shown = ', '.join(named) + (f' and {rest} more' if rest > 0 else '')
            self._node.get_logger().warning(f'too few subscribers on {shown}; starting anyway')
        self._open = True
        return True
