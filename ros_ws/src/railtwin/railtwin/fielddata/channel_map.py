"""A channel map: which column of a DAQ export is which layout channel, and in what units.

DAQ exports name their channels after the DAQ (``AI 3``, ``Untitled 7``, ``Axlebox_L_Z``),
not after the test layout. A map (YAML, or a two-column CSV ``source,channel``) says::

    time: Time                 # the column/variable/channel holding time (s); or
    rate_hz: 12800             # the rate of a file without time (or let the file say it)
    speed: {column: Speed, units: km/h}        # km/h (default) or m/s
    distance: {column: Odo}                    # m
    tacho: {column: Tacho, pulses_per_rev: 60, wheel_radius_m: 0.43}   # speed from pulses
    speed_file: {file: gps.csv, time: UTC, latitude: Lat, longitude: Lon, offset_s: 0.0}
    channels:
      AI0: 1                                   # source name -> layout channel
      "Axle box 1 Y": {channel: 2, units: volts, sensitivity_mv_per_g: 20.1, polarity: -1}

A CSV map has the header ``source,channel``; its channel column holds a layout channel or
one of the roles ``time``, ``speed_kmh``, ``speed_mps``, ``distance_m``.
``speed_file`` takes speed from a log of its own (:mod:`railtwin.fielddata.speed_file`; keys
``file`` (relative to the map), ``time``, ``speed``, ``units``, ``distance``, ``latitude``,
``longitude``, ``offset_s``); it replaces ``speed``, ``distance`` and ``tacho``.
Source names match case-insensitively, with any group prefix (``Group/Channel``) or not.
Per channel: ``units`` (volts, mV, g, m/s2; default the ``--units`` option),
``sensitivity_mv_per_g`` (for volts and mV; default the layout's signed sensitivity),
``polarity`` (+1 or -1, multiplies the value). Without a map the names of the bundled
format are used: ``time_s``, ``speed_kmh``, ``distance_m``, ``ch01`` .. ``ch39``.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from railtwin.fielddata.errors import FieldDataError
from railtwin.fielddata.table import DISTANCE, SPEED, TIME, channel_number
from railtwin.layout import STANDARD_GRAVITY, Layout
from railtwin.text import printable, read_text_file
from railtwin.units import KMH_PER_MPS

CHANNEL_UNITS = ('volts', 'mV', 'g', 'm/s2')
SPEED_UNITS = {'km/h': 1.0, 'm/s': KMH_PER_MPS}
#: The roles a CSV map may give instead of a channel number.
_CSV_ROLES = {'time': 'time', 'speed_kmh': 'speed_kmh', 'speed_mps': 'speed_mps', 'distance_m': 'distance_m'}
_TOP_KEYS = {'time', 'rate_hz', 'speed', 'distance', 'tacho', 'speed_file', 'channels'}
_SPEED_FILE_KEYS = {'file', 'time', 'speed', 'units', 'distance', 'latitude', 'longitude', 'offset_s'}
_CHANNEL_KEYS = {'channel', 'units', 'sensitivity_mv_per_g', 'polarity'}


@dataclass(frozen=True)
class ChannelSpec:
    """One mapped channel.

    Attributes:
        source: Source name as written in the map.
        channel: Layout channel number.
        units: Units of the source values; None: the ``--units`` option.
        sensitivity_mv_per_g: Signed sensitivity for volts/mV; None: the layout's.
        polarity: +1 or -1.
    """

    source: str
    channel: int
    units: str | None = None
    sensitivity_mv_per_g: float | None = None
    polarity: float = 1.0

    def factor(self, layout: Layout, default_units: str) -> float:
        """Factor from the source value to m/s^2."""
        units = self.units or default_units
        if units in {'volts', 'mV'}:
            volts = 1.0 if units == 'volts' else 1e-3
            if self.sensitivity_mv_per_g is None:
                return self.polarity * layout.channel(self.channel).volts_to_mps2(volts)
            return self.polarity * volts * 1000.0 / self.sensitivity_mv_per_g * STANDARD_GRAVITY
        return self.polarity * (STANDARD_GRAVITY if units == 'g' else 1.0)


@dataclass(frozen=True)
class Tacho:
    """Speed from a pulse channel: v = 2 pi r / (pulses_per_rev * pulse period)."""

    column: str
    pulses_per_rev: float
    wheel_radius_m: float


@dataclass(frozen=True)
class SpeedFileSpec:
    """Where the speed of a recording comes from when it is in a file of its own.

    Attributes:
        path: The log (CSV).
        time: Its time column (s); None: ``time_s``, ``time`` or ``t``.
        speed: Its speed column; None: ``speed_kmh`` or ``speed_mps`` if present.
        speed_units: ``km/h`` or ``m/s``.
        distance: Its distance column (m); None: ``distance_m`` if present.
        latitude: Its latitude column (degrees); None: ``latitude`` or ``lat`` if present.
        longitude: Its longitude column (degrees); None: ``longitude``, ``lon`` or ``lng``.
        offset_s: Added to the log's times to put them on the recording's stamps (s).
    """

    path: Path
    time: str | None = None
    speed: str | None = None
    speed_units: str = 'km/h'
    distance: str | None = None
    latitude: str | None = None
    longitude: str | None = None
    offset_s: float = 0.0


@dataclass(frozen=True)
class ChannelMap:
    """A parsed map (see the module doc); ``source`` names the map file for messages."""

    channels: tuple[ChannelSpec, ...]
    time: str | None = None
    rate_hz: float | None = None
    speed: str | None = None
    speed_factor: float = 1.0  # to km/h
    distance: str | None = None
    tacho: Tacho | None = None
    speed_file: SpeedFileSpec | None = None
    source: str = 'default map'
    explicit: bool = field(default=True)


def default_map(names: list[str]) -> ChannelMap:
    """The bundled naming: ``time_s``, ``speed_kmh``, ``distance_m``, ``chNN``."""
    short = {_short(n): n for n in names}
    channels = tuple(
        ChannelSpec(name, number) for name in names if (number := channel_number(_short(name))) is not None
    )
    return ChannelMap(
        channels=channels,
        time=short.get(TIME),
        speed=short.get(SPEED),
        distance=short.get(DISTANCE),
        explicit=False,
    )


def _short(name: str) -> str:
    return name.rsplit('/', 1)[-1].strip().lower()


def find(names: list[str], wanted: str, where: str) -> str:
    """The source name matching ``wanted`` (case-insensitive; with or without group prefix)."""
    w = wanted.strip().lower()
    exact = [n for n in names if n.strip().lower() == w]
    if exact:
        return exact[0]
    short = [n for n in names if _short(n) == w]
    if len(short) == 1:
        return short[0]
    shown = printable(', '.join(names[:12]) + (', ...' if len(names) > 12 else ''), 200)  # noqa: PLR2004
    what = 'is ambiguous' if short else 'is not in the file'
    msg = f'{where}: {printable(wanted)!s} {what} (it holds: {shown})'
    raise FieldDataError(msg)


def load_map(path: Path | str) -> ChannelMap:
    """Read a map file (YAML, or CSV with the columns ``source,channel``).

    Raises:
        FieldDataError: Unreadable file, unknown keys, bad values; the message names them.
    """
    path = Path(path)
    text = read_text_file(path, 'the channel map', FieldDataError)
    if path.suffix.lower() == '.csv':
        return _csv_map(path, text)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        msg = f'{path}: not a YAML channel map: {printable(" ".join(str(err).split()), 200)}'
        raise FieldDataError(msg) from None
    if not isinstance(data, dict):
        msg = f'{path}: a channel map is a mapping with a channels: section'
        raise FieldDataError(msg)
    return _yaml_map(path, data)


def _csv_map(path: Path, text: str) -> ChannelMap:
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or [c.strip().lower() for c in rows[0][:2]] != ['source', 'channel']:
        msg = f'{path}:1: a CSV channel map starts with the header source,channel'
        raise FieldDataError(msg)
    specs = []
    roles: dict[str, str] = {}
    for k, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        if len(row) < 2:  # noqa: PLR2004
            msg = f'{path}:{k}: expected source,channel'
            raise FieldDataError(msg)
        name, target = row[0].strip(), row[1].strip()
        if target.lower() in _CSV_ROLES:
            roles[_CSV_ROLES[target.lower()]] = name
        else:
            specs.append(ChannelSpec(name, _channel(target, f'{path}:{k}')))
    return ChannelMap(
        channels=tuple(specs),
        time=roles.get('time'),
        speed=roles.get('speed_kmh') or roles.get('speed_mps'),
        speed_factor=SPEED_UNITS['m/s'] if 'speed_mps' in roles else 1.0,
        distance=roles.get('distance_m'),
        source=str(path),
    )


def _channel(value: object, where: str) -> int:
    text = str(value).strip()
    number = channel_number(text) if not text.isdigit() else int(text)
    if number is None or isinstance(value, bool):
        msg = f'{where}: channel {printable(text)} is not a channel number (1..39 or ch01..ch39)'
        raise FieldDataError(msg)
    return number


def _number(value: object, where: str, *, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        msg = f'{where}: {printable(str(value))} is not a number'
        raise FieldDataError(msg)
    if positive and not value > 0:
        msg = f'{where}: {value} must be > 0'
        raise FieldDataError(msg)
    return float(value)


def _column(value: object, where: str) -> tuple[str, dict[str, Any]]:
    if isinstance(value, str):
        return value, {}
    if isinstance(value, dict) and isinstance(value.get('column'), str):
        return value['column'], value
    msg = f'{where}: expected a column name or {{column: NAME, ...}}'
    raise FieldDataError(msg)


def _yaml_map(path: Path, data: dict[str, Any]) -> ChannelMap:
    if unknown := sorted(set(map(str, data)) - _TOP_KEYS):
        expected = ', '.join(sorted(_TOP_KEYS))
        msg = f'{path}: unknown key(s) {printable(", ".join(unknown))} (expected {expected})'
        raise FieldDataError(msg)
    chans = data.get('channels')
    if not isinstance(chans, dict) or not chans:
        msg = f'{path}: channels: must map source names to layout channels'
        raise FieldDataError(msg)
    specs = [_channel_spec(path, str(name), value) for name, value in chans.items()]
    speed, speed_factor = None, 1.0
    if 'speed' in data:
        speed, opts = _column(data['speed'], f'{path}: speed')
        units = opts.get('units', 'km/h')
        if units not in SPEED_UNITS:
            msg = f'{path}: speed units {printable(str(units))} (expected km/h or m/s)'
            raise FieldDataError(msg)
        speed_factor = SPEED_UNITS[units]
    distance = _column(data['distance'], f'{path}: distance')[0] if 'distance' in data else None
    tacho = None
    if 'tacho' in data:
        column, opts = _column(data['tacho'], f'{path}: tacho')
        tacho = Tacho(
            column,
            _number(opts.get('pulses_per_rev'), f'{path}: tacho: pulses_per_rev'),
            _number(opts.get('wheel_radius_m'), f'{path}: tacho: wheel_radius_m'),
        )
    speed_file = _speed_file(path, data['speed_file']) if 'speed_file' in data else None
    if sum(x is not None for x in (speed, distance, tacho, speed_file)) > 1:
        msg = f'{path}: give one of speed, distance, tacho and speed_file'
        raise FieldDataError(msg)
    time = data.get('time')
    if time is not None and not isinstance(time, str):
        msg = f'{path}: time: expected a column name'
        raise FieldDataError(msg)
    rate = _number(data['rate_hz'], f'{path}: rate_hz') if 'rate_hz' in data else None
    return ChannelMap(
        channels=tuple(specs),
        time=time,
        rate_hz=rate,
        speed=speed,
        speed_factor=speed_factor,
        distance=distance,
        tacho=tacho,
        speed_file=speed_file,
        source=str(path),
    )


def _speed_file(path: Path, value: object) -> SpeedFileSpec:
    """``speed_file:``: a log of its own; ``file`` relative to the map's folder."""
    where = f'{path}: speed_file'
    if not isinstance(value, dict) or not isinstance(value.get('file'), str):
        msg = f'{where}: expected {{file: LOG.csv, time: NAME, speed: NAME, ...}}'
        raise FieldDataError(msg)
    if unknown := sorted(set(map(str, value)) - _SPEED_FILE_KEYS):
        expected = ', '.join(sorted(_SPEED_FILE_KEYS))
        msg = f'{where}: unknown key(s) {printable(", ".join(unknown))} (expected {expected})'
        raise FieldDataError(msg)
    names = {}
    for key in ('time', 'speed', 'distance', 'latitude', 'longitude'):
        if key in value and not isinstance(value[key], str):
            msg = f'{where}: {key}: expected a column name'
            raise FieldDataError(msg)
        names[key] = value.get(key)
    units = value.get('units', 'km/h')
    if units not in SPEED_UNITS:
        msg = f'{where}: units {printable(str(units))} (expected km/h or m/s)'
        raise FieldDataError(msg)
    offset = _number(value['offset_s'], f'{where}: offset_s', positive=False) if 'offset_s' in value else 0.0
    log = Path(value['file'])
    return SpeedFileSpec(
        path=log if log.is_absolute() else path.parent / log,
        speed_units=str(units),
        offset_s=offset,
        **names,
    )


def _channel_spec(path: Path, name: str, value: object) -> ChannelSpec:
    """One entry of ``channels:``: a channel number, or a mapping with units and the like."""
    where = f'{path}: channels: {printable(name)}'
    if not isinstance(value, dict):
        return ChannelSpec(name, _channel(value, where))
    if unknown := sorted(set(map(str, value)) - _CHANNEL_KEYS):
        expected = ', '.join(sorted(_CHANNEL_KEYS))
        msg = f'{where}: unknown key(s) {printable(", ".join(unknown))} (expected {expected})'
        raise FieldDataError(msg)
    units = value.get('units')
    if units is not None and units not in CHANNEL_UNITS:
        msg = f'{where}: units {printable(str(units))} (expected one of {", ".join(CHANNEL_UNITS)})'
        raise FieldDataError(msg)
    sens = value.get('sensitivity_mv_per_g')
    polarity = value.get('polarity', 1)
    if polarity not in {1, -1}:
        msg = f'{where}: polarity must be 1 or -1'
        raise FieldDataError(msg)
    return ChannelSpec(
        name,
        _channel(value.get('channel'), where),
        units=units,
        sensitivity_mv_per_g=None if sens is None else _nonzero(sens, where),
        polarity=float(polarity),
    )


def _nonzero(value: object, where: str) -> float:
    number = _number(value, f'{where}: sensitivity_mv_per_g', positive=False)
    if number == 0:
        msg = f'{where}: sensitivity_mv_per_g must not be 0'
        raise FieldDataError(msg)
    return number


def starting_map(names: list[str], layout: Layout) -> str:
    """A map to start from for a file holding ``names``: the known names filled in."""
    guess = default_map(names)
    lines = [
        '# railtwin channel map (railtwin import --map-file THIS FILE): source name -> layout channel.',
        '# Fill in the layout channel of every source you want; delete the others.',
        f'# Layout channels: 1..{max(c.number for c in layout.channels)} (railtwin layout).',
    ]
    lines.append(f'time: {_q(guess.time)}' if guess.time else '# time: NAME      # or: rate_hz: 2000')
    lines.append(
        f'speed: {{column: {_q(guess.speed)}, units: km/h}}'
        if guess.speed
        else '# speed: {column: NAME, units: km/h}'
    )
    lines.append('channels:')
    known = {c.source: c.channel for c in guess.channels}
    roles = {guess.time, guess.speed, guess.distance}
    for name in names:
        if name in roles:
            continue
        channel = known.get(name)
        lines.append(f'  {_q(name)}: {channel}' if channel else f'  # {_q(name)}: CHANNEL')
    return '\n'.join(lines) + '\n'


def _q(name: str | None) -> str:
    return '"' + (name or '').replace('\\', '\\\\').replace('"', '\\"') + '"'
