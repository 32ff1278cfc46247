"""Diagnostic status of a location or a detector (the levels of diagnostic_msgs/DiagnosticStatus)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Literal

StatusLevel = Literal['OK', 'WARN', 'ERROR', 'STALE']


@dataclass(frozen=True)
class Status:
    """A level, one line saying why, and key-value details (the unit in the key)."""

    level: StatusLevel
    message: str
    values: Mapping[str, int | float | str] = field(default_factory=dict)
