"""The sensor layout: the single source of truth for channels, locations and axes.

The layout file is a CSV (``#`` starts a comment line) with the columns
``channel, location, axis, direction, sensitivity_mv_per_g, inferred, description``.
The bundled file is the 39-channel test layout of seed 002, Table 2.

Sensitivity sign convention: the sign is the mounting polarity. A negative value means the
sensor axis points against the vehicle axis, so that
``a [m/s^2] = U [V] * 1000 / S [mV/g] * g0``.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Literal, get_args

from railtwin.errors import LayoutError
from railtwin.text import read_text_file

Axis = Literal['x', 'y', 'z']
AXES: tuple[Axis, ...] = get_args(Axis)

#: Physical direction of each vehicle axis (REP 103 body frame: x forward, y left, z up).
DIRECTIONS: dict[Axis, str] = {'x': 'longitudinal', 'y': 'lateral', 'z': 'vertical'}

#: Standard acceleration of gravity (m/s^2), used to convert g and mV/g.
STANDARD_GRAVITY = 9.80665

COLUMNS = (
    'channel',
    'location',
    'axis',
    'direction',
    'sensitivity_mv_per_g',
    'inferred',
    'description',
)

_BUNDLED = 'layout_39ch.csv'


@dataclass(frozen=True)
class Channel:
    """One accelerometer channel of the test layout.

    Attributes:
        number: Test-layout channel number (1-based).
        location: Sensor location, e.g. ``bogie1/axle1``.
        axis: Vehicle axis of the channel.
        direction: Physical direction (longitudinal, lateral or vertical).
        sensitivity_mv_per_g: Signed sensitivity (mV/g); the sign is the mounting polarity.
        inferred: True where the entry is not in the published table but inferred.
        description: The position in words.
    """

    number: int
    location: str
    axis: Axis
    direction: str
    sensitivity_mv_per_g: float
    inferred: bool
    description: str

    def volts_to_mps2(self, volts: float) -> float:
        """Convert a reading in volts to acceleration along the vehicle axis (m/s^2)."""
        return volts * 1000.0 / self.sensitivity_mv_per_g * STANDARD_GRAVITY


@dataclass(frozen=True)
class Layout:
    """An ordered, validated set of channels grouped by location."""

    channels: tuple[Channel, ...]
    source: str

    @property
    def locations(self) -> tuple[str, ...]:
        """Sensor locations in order of their first channel."""
        return tuple(dict.fromkeys(ch.location for ch in self.channels))

    def channel(self, number: int) -> Channel:
        """The channel with this test-layout number."""
        for ch in self.channels:
            if ch.number == number:
                return ch
        msg = f'{self.source}: no channel {number} in the layout'
        raise LayoutError(msg)

    def at(self, location: str) -> tuple[Channel, ...]:
        """The channels of one location, in layout order."""
        found = tuple(ch for ch in self.channels if ch.location == location)
        if not found:
            msg = f'{self.source}: no location {location!r} in the layout'
            raise LayoutError(msg)
        return found

    def find(self, location: str, axis: Axis) -> Channel | None:
        """The channel of a location and axis, or None where the layout has none."""
        for ch in self.channels:
            if ch.location == location and ch.axis == axis:
                return ch
        return None

    def to_records(self) -> list[dict[str, object]]:
        """The layout as plain records (for JSON)."""
        return [
            {
                'channel': ch.number,
                'location': ch.location,
                'axis': ch.axis,
                'direction': ch.direction,
                'sensitivity_mv_per_g': ch.sensitivity_mv_per_g,
                'inferred': ch.inferred,
                'description': ch.description,
            }
            for ch in self.channels
        ]


def load_layout(path: Path | str | None = None) -> Layout:
    """Load and validate a layout file; the bundled 39-channel layout when ``path`` is None.

    Raises:
        LayoutError: The file is missing, unreadable or malformed; the message names the
            file and the line.
    """
    if path is None:
        text = resources.files('railtwin.data').joinpath(_BUNDLED).read_text(encoding='utf-8')
        return parse_layout(text, source=_BUNDLED)
    path = Path(path)
    return parse_layout(read_text_file(path, 'layout file', LayoutError), source=str(path))


def parse_layout(text: str, *, source: str) -> Layout:
    """Parse layout CSV text; ``source`` names the input in error messages."""
    lines = [(n, line) for n, line in enumerate(text.splitlines(), start=1)]
    body = [(n, line) for n, line in lines if line.strip() and not line.lstrip().startswith('#')]
    if not body:
        msg = f'{source}: layout file has no header and no channels'
        raise LayoutError(msg)
    header_no, header_line = body[0]
    header = [h.strip() for h in next(csv.reader(io.StringIO(header_line)))]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        msg = f'{source}:{header_no}: header lacks column(s) {", ".join(missing)}'
        raise LayoutError(msg)
    channels: list[Channel] = []
    seen: dict[int, int] = {}
    seen_axis: dict[tuple[str, str], int] = {}
    for line_no, line in body[1:]:
        ch = _parse_row(line, header, source=f'{source}:{line_no}')
        if ch.number in seen:
            msg = f'{source}:{line_no}: duplicate channel {ch.number} (first on line {seen[ch.number]})'
            raise LayoutError(msg)
        key = (ch.location, ch.axis)
        if key in seen_axis:
            msg = (
                f'{source}:{line_no}: location {ch.location} has axis {ch.axis} twice '
                f'(first on line {seen_axis[key]})'
            )
            raise LayoutError(msg)
        seen[ch.number] = line_no
        seen_axis[key] = line_no
        channels.append(ch)
    if not channels:
        msg = f'{source}: layout file has a header but no channels'
        raise LayoutError(msg)
    return Layout(channels=tuple(sorted(channels, key=lambda c: c.number)), source=source)


def _parse_row(line: str, header: list[str], *, source: str) -> Channel:
    cells = [c.strip() for c in next(csv.reader(io.StringIO(line)))]
    if len(cells) != len(header):
        msg = f'{source}: expected {len(header)} fields, found {len(cells)}'
        raise LayoutError(msg)
    row = dict(zip(header, cells, strict=True))
    for name in COLUMNS:
        if name != 'description' and not row[name]:
            msg = f'{source}: field {name!r} is empty'
            raise LayoutError(msg)
    number = _parse_int(row['channel'], 'channel', source)
    if number < 1:
        msg = f'{source}: channel number {number} must be >= 1'
        raise LayoutError(msg)
    axis = row['axis']
    if axis not in AXES:
        msg = f'{source}: unknown axis {axis!r} (expected one of {", ".join(AXES)})'
        raise LayoutError(msg)
    if row['direction'] != DIRECTIONS[axis]:
        msg = f'{source}: direction {row["direction"]!r} does not match axis {axis} ({DIRECTIONS[axis]})'
        raise LayoutError(msg)
    location = row['location']
    if location.startswith('/') or location.endswith('/') or ' ' in location:
        msg = f'{source}: location {location!r} is not a relative topic name'
        raise LayoutError(msg)
    sensitivity = _parse_float(row['sensitivity_mv_per_g'], 'sensitivity_mv_per_g', source)
    if sensitivity == 0.0:
        msg = f'{source}: sensitivity_mv_per_g must not be zero'
        raise LayoutError(msg)
    inferred = row['inferred'].lower()
    if inferred not in {'true', 'false'}:
        msg = f'{source}: inferred must be true or false, not {row["inferred"]!r}'
        raise LayoutError(msg)
    return Channel(
        number=number,
        location=location,
        axis=axis,
        direction=row['direction'],
        sensitivity_mv_per_g=sensitivity,
        inferred=inferred == 'true',
        description=row['description'],
    )


def _parse_int(text: str, name: str, source: str) -> int:
    try:
        return int(text)
    except ValueError:
        msg = f'{source}: {name} {text!r} is not an integer'
        raise LayoutError(msg) from None


def _parse_float(text: str, name: str, source: str) -> float:
    try:
        value = float(text)
    except ValueError:
        msg = f'{source}: {name} {text!r} is not a number'
        raise LayoutError(msg) from None
    if not math.isfinite(value):
        msg = f'{source}: {name} {text!r} is not finite'
        raise LayoutError(msg)
    return value
