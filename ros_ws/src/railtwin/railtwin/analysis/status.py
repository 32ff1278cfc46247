"""Diagnostic status of a location or a detector (the levels of diagnostic_msgs/DiagnosticStatus)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

StatusLevel = Literal['OK', 'WARN', 'ERROR', 'STALE']


@dataclass(frozen=True)
class Status:
    """A level and one line saying why."""

    level: StatusLevel
    message: str
