"""``/diagnostics`` without diagnostic_updater (not available here): statuses as plain data.

Nodes describe their health as :class:`Status` records (ROS-free: level, name, message, values);
:func:`to_array` turns them into a ``diagnostic_msgs/DiagnosticArray``. The level is a byte
in rclpy, so the class constants of ``DiagnosticStatus`` are used, never ints.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Literal

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.time import Time

Level = Literal['OK', 'WARN', 'ERROR', 'STALE']

_LEVELS = {
    'OK': DiagnosticStatus.OK,
    'WARN': DiagnosticStatus.WARN,
    'ERROR': DiagnosticStatus.ERROR,
    'STALE': DiagnosticStatus.STALE,
}


@dataclass(frozen=True)
class Status:
    """One diagnostic status.

    Attributes:
        level: OK, WARN, ERROR or STALE.
        name: ``<node>: <component>``, as diagnostic aggregators group them.
        message: One short sentence.
        values: Key-value details (numbers with their unit in the key).
        hardware_id: What the status is about (e.g. a sensor location).
    """

    level: Level
    name: str
    message: str
    values: Mapping[str, object] = field(default_factory=dict)
    hardware_id: str = ''


def to_array(statuses: Iterable[Status], stamp: Time) -> DiagnosticArray:
    """A ``DiagnosticArray`` of the statuses, stamped with the node's clock."""
    array = DiagnosticArray()
    array.header.stamp = stamp.to_msg()
    for s in statuses:
        msg = DiagnosticStatus()
        msg.level = _LEVELS[s.level]
        msg.name = s.name
        msg.message = s.message
        msg.hardware_id = s.hardware_id
        msg.values = [KeyValue(key=k, value=_text(v)) for k, v in s.values.items()]
        array.status.append(msg)
    return array


def level_name(level: bytes) -> Level:
    """The name of a received ``DiagnosticStatus.level``."""
    for name, value in _LEVELS.items():
        if value == level:
            return name  # type: ignore[return-value]  # keys of _LEVELS are Levels
    msg = f'unknown diagnostic level {level!r}'
    raise ValueError(msg)


def _text(value: object) -> str:
    if isinstance(value, float):
        return f'{value:.6g}'
    return str(value)
