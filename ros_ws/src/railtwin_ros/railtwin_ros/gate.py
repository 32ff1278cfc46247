"""Hold a stream back until its subscribers are matched, so that nobody misses its start.

DDS discovery takes from milliseconds to seconds on a loaded machine; a fixed start delay is
either too long or, now and then, too short, and a recorder that matches late loses the first
blocks of the twin. A :class:`SubscriberGate` opens when every publisher it watches has at least
the wanted number of matched subscriptions (``Publisher.get_subscription_count``, the DDS match
itself, not the graph), or when its timeout runs out, with one warning naming the streams that
are still short.
"""

from __future__ import annotations

import time
from collections.abc import Mapping

from rclpy.node import Node
from rclpy.publisher import Publisher

_NAMED = 3  # topics named in the warning; the rest are counted


class SubscriberGate:
    """Opens once every watched publisher has ``minimum`` matched subscribers, or at the timeout.

    Args:
        node: The node that owns the publishers (for the warning).
        publishers: The watched publishers by topic.
        minimum: Matched subscriptions wanted on each; 0 opens at once.
        timeout_s: Longest wait (wall time); then the gate opens anyway.
    """

    def __init__(
        self, node: Node, publishers: Mapping[str, Publisher], minimum: int, timeout_s: float
    ) -> None:
        self._node = node
        self._publishers = dict(publishers)
        self._minimum = minimum
        self._deadline = time.monotonic() + timeout_s
        self._open = minimum <= 0

    def short(self) -> list[str]:
        """Watched topics with fewer matched subscribers than wanted."""
        return [t for t, pub in self._publishers.items() if pub.get_subscription_count() < self._minimum]

    def is_open(self) -> bool:
        """True once the subscribers are there or the wait has timed out (and stays True)."""
        if self._open:
            return True
        short = self.short()
        if short and time.monotonic() < self._deadline:
            return False
        if short:
            rest = len(short) - _NAMED
            shown = ', '.join(short[:_NAMED]) + (f' and {rest} more' if rest > 0 else '')
            self._node.get_logger().warning(
                f'fewer than {self._minimum} subscriber(s) on {shown}; starting anyway'
            )
        self._open = True
        return True
