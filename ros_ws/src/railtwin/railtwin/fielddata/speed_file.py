"""Speed from a separate file: a speed or distance log, or a GNSS track, with its own time base.

Test trains often log speed apart from the vibration DAQ: a tachometer or odometer logger,
the train's own speed recorder, or a GNSS receiver. Such a log is a CSV file (the delimiters
and decimal commas of :mod:`railtwin.fielddata.csv_table`) with a time column and one of:

- speed (``speed_kmh``, or ``speed_mps``; with a map any column and ``units: km/h | m/s``);
- distance along the track (``distance_m``);
- speed and distance both;
- a GNSS track, ``latitude``/``longitude`` (or ``lat``/``lon``; degrees): its path length by
  the haversine steps of :mod:`railtwin.fielddata.track_odometry`, the speed differentiated
  from it by the importer (noted in the quality report: GNSS noise adds length at standstill).

Time base: the log's times (s), plus ``offset_s``, are compared with the stamps of the
recording, ``--start-time`` plus its time column. So a log in the same relative time as the
DAQ needs nothing, and a log in UTC epoch seconds needs ``--start-time`` = the epoch of the
DAQ's time zero. Between the log's samples speed and distance are interpolated linearly at
every sample time of the recording; outside the log's span there is none (NaN: no odometry
there, counted by the quality check), never an extrapolation. A log whose span does not
overlap the recording at all is an error.

Memory: the log is read whole; a speed log is small beside the vibration file (an hour at
100 Hz is 360,000 rows, a few MB), and the recording itself stays streamed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from railtwin.fielddata.channel_map import SPEED_UNITS, SpeedFileSpec, find
from railtwin.fielddata.csv_table import delimiter_of, has_decimal_comma, is_number, read_header, split_fields
from railtwin.fielddata.errors import FieldDataError
from railtwin.fielddata.table import CarriesOdometry, RowChunk
from railtwin.fielddata.track_odometry import haversine
from railtwin.fielddata.validate import TimeOrder
from railtwin.text import printable

F64 = npt.NDArray[np.float64]

#: Column names found without a map (lower case), in order of preference.
TIME_NAMES = ('time_s', 'time', 't')
SPEED_NAMES = {'speed_kmh': 'km/h', 'speed_mps': 'm/s'}
DISTANCE_NAMES = ('distance_m',)
LATITUDE_NAMES = ('latitude', 'lat')
LONGITUDE_NAMES = ('longitude', 'lon', 'lng')


@dataclass(frozen=True)
class SpeedLog(CarriesOdometry):
    """A speed log read into memory, ready to give every row of a recording its speed.

    Attributes:
        source: The log, for messages.
        t_s: Sample times on the recording's stamps (s), increasing.
        speed_kmh: Speed at those times (km/h), or None.
        distance_m: Distance along the track at those times (m; of a GNSS track, its path
            length), or None.
        kind: What the log holds: ``speed``, ``distance``, ``speed and distance`` or ``GNSS``.
    """

    source: str
    t_s: F64
    speed_kmh: F64 | None
    distance_m: F64 | None
    kind: str

    def describe(self) -> str:
        """One line for the quality report."""
        return (
            f'{self.kind} from {self.source}: {self.t_s.size} samples over {self.t_s[0]:.6g}..'
            f'{self.t_s[-1]:.6g} s, interpolated at the sample times (none outside that span)'
        )


def read_speed_file(spec: SpeedFileSpec) -> SpeedLog:
    """Read a speed log (see the module doc).

    Raises:
        FieldDataError: An unreadable file, no usable columns, text in a number column, fewer
            than two timed samples, or times that go back; the message names the file.
    """
    path = spec.path
    if not path.is_file():
        msg = f'{path}: no such speed file'
        raise FieldDataError(msg)
    header, first = read_header(path)
    delimiter = delimiter_of(header)
    names = [n.strip().strip('"').strip("'").strip() for n in split_fields(header, delimiter)]
    if any(is_number(n) for n in names):
        msg = f'{path}:1: the first row is numbers, not a header'
        raise FieldDataError(msg)
    where = f'{path} (speed file)'
    time = _pick(names, spec.time, TIME_NAMES, where)
    if time is None:
        msg = f'{where}: no time column (name it time_s, time or t, or give time: in the map)'
        raise FieldDataError(msg)
    speed = _pick(names, spec.speed, tuple(SPEED_NAMES), where)
    units = spec.speed_units if spec.speed else SPEED_NAMES.get((speed or '').lower(), 'km/h')
    if units not in SPEED_UNITS:
        msg = f'{where}: speed units {printable(units)} (expected km/h or m/s)'
        raise FieldDataError(msg)
    distance = _pick(names, spec.distance, DISTANCE_NAMES, where)
    lat = _pick(names, spec.latitude, LATITUDE_NAMES, where)
    lon = _pick(names, spec.longitude, LONGITUDE_NAMES, where)
    if (lat is None) != (lon is None):
        msg = f'{where}: a GNSS track needs both a latitude and a longitude column'
        raise FieldDataError(msg)
    if speed is None and distance is None and lat is None:
        shown = printable(', '.join(names[:12]), 200)
        msg = (
            f'{where}: no speed (speed_kmh, speed_mps), distance (distance_m) or latitude/longitude '
            f'column (it holds: {shown})'
        )
        raise FieldDataError(msg)
    wanted = [c for c in (time, speed, distance, lat, lon) if c is not None]
    data = _numbers(path, names, wanted, delimiter, decimal_comma=has_decimal_comma(first, delimiter))
    col = {name: data[:, k] for k, name in enumerate(wanted)}
    t = col[time]
    keep = np.isfinite(t)
    t = t[keep]
    TimeOrder(str(path)).check(0, t)
    if np.unique(t).size < 2:  # noqa: PLR2004
        msg = f'{where}: fewer than two timed samples'
        raise FieldDataError(msg)
    if not math.isfinite(spec.offset_s):
        msg = f'speed offset {spec.offset_s} s must be a finite number'
        raise FieldDataError(msg)
    v = col[speed][keep] * SPEED_UNITS[units] if speed is not None else None
    d = col[distance][keep] if distance is not None else None
    kind = ' and '.join(k for k, x in (('speed', v), ('distance', d)) if x is not None)
    if d is None and v is None and lat is not None and lon is not None:
        d, kind = _path_length(col[lat][keep], col[lon][keep]), 'GNSS track (haversine path length)'
    return SpeedLog(str(path), t + spec.offset_s, v, d, kind)


def _pick(names: list[str], given: str | None, defaults: tuple[str, ...], where: str) -> str | None:
    if given is not None:
        return find(names, given, where)
    lower = {n.lower(): n for n in names}
    return next((lower[d] for d in defaults if d in lower), None)


def _numbers(
    path: Path, names: list[str], wanted: list[str], delimiter: str | None, *, decimal_comma: bool
) -> F64:
    """The wanted columns of every data row; a bad cell is one line naming its line."""
    index = [names.index(w) for w in wanted]
    rows: list[list[float]] = []
    with path.open('r', encoding='utf-8-sig', errors='surrogateescape', newline=None) as f:
        f.readline()
        for line_no, line in enumerate(f, start=2):
            if not line.strip():
                continue
            cells = split_fields(line, delimiter)
            if len(cells) != len(names):
                msg = f'{path}:{line_no}: {len(cells)} fields, the header has {len(names)}'
                raise FieldDataError(msg)
            row = []
            for k in index:
                cell = cells[k].replace(',', '.') if decimal_comma else cells[k]
                if not is_number(cell):
                    name, text = printable(names[k]), printable(cell.strip())
                    msg = f"{path}:{line_no}: column {name}: '{text}' is not a number"
                    raise FieldDataError(msg)
                row.append(float(cell))
            rows.append(row)
    if not rows:
        msg = f'{path}: no data rows'
        raise FieldDataError(msg)
    return np.asarray(rows, dtype=np.float64)


def _path_length(lat_deg: F64, lon_deg: F64) -> F64:
    """Cumulative haversine path length (m) of a track; NaN where a fix has no position."""
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    out = np.full(lat.size, np.nan)
    total, last = 0.0, None
    for k in range(lat.size):
        if not (math.isfinite(lat[k]) and math.isfinite(lon[k])):
            continue
        if last is not None:
            total += haversine(lat[last], lon[last], float(lat[k]), float(lon[k]))
        out[k], last = total, k
    return out


class SpeedJoin:
    """Gives every row of a recording the speed and distance of a log, by time.

    Args:
        log: The log.
        start_ns: ``--start-time`` of the import (ns): the recording's stamps are it plus time_s.
        source: The recording, for messages.
    """

    def __init__(self, log: SpeedLog, start_ns: int, source: str) -> None:
        self.log = log
        # Times relative to the log's first sample: epoch seconds in float64 are good to 0.2 us
        # only, the differences to nanoseconds.
        self.ref_ns = round(float(log.t_s[0]) * 1e9)
        self.log_t = log.t_s - self.ref_ns / 1e9
        self.start_s = (start_ns - self.ref_ns) / 1e9
        self.source = source
        self.rows = 0
        self.covered = 0
        self.first_s: float | None = None
        self.last_s: float | None = None

    def join(self, chunk: RowChunk) -> RowChunk:
        """The chunk with the log's speed and distance at its times (NaN outside the log's span).

        Raises:
            FieldDataError: The recording starts after the log ends.
        """
        assert chunk.time_s is not None  # the importer gives every chunk its times
        t = self.start_s + chunk.time_s
        finite = t[np.isfinite(t)]
        if finite.size:
            self.first_s = float(finite[0]) if self.first_s is None else self.first_s
            self.last_s = float(finite[-1])
            if self.rows == 0 and self.first_s > self.log_t[-1]:
                raise self.no_overlap()
        inside = (t >= self.log_t[0]) & (t <= self.log_t[-1])
        self.rows += t.size
        self.covered += int(inside.sum())
        return replace(
            chunk,
            speed_kmh=self._at(t, inside, self.log.speed_kmh),
            distance_m=self._at(t, inside, self.log.distance_m),
        )

    def _at(self, t: F64, inside: npt.NDArray[np.bool_], y: F64 | None) -> F64 | None:
        if y is None:
            return None
        ok = np.isfinite(y)
        out = np.interp(t, self.log_t[ok], y[ok]) if ok.any() else np.full(t.size, np.nan)
        return np.where(inside, out, np.nan)

    def finish(self) -> str:
        """The note for the quality report.

        Raises:
            FieldDataError: No row of the recording falls in the log's span.
        """
        if self.covered == 0:
            raise self.no_overlap()
        share = 100.0 * self.covered / self.rows if self.rows else 0.0
        return f'speed: {self.log.describe()}; it covers {share:.1f} % of the rows'

    def no_overlap(self) -> FieldDataError:
        """The error of a log whose time span misses the recording."""
        ref = self.ref_ns / 1e9
        run = (
            f'{ref + self.first_s:.6g}..{ref + (self.last_s or 0.0):.6g} s'
            if self.first_s is not None
            else 'no timed rows'
        )
        return FieldDataError(
            f'{self.log.source}: the speed file spans {self.log.t_s[0]:.6g}..{self.log.t_s[-1]:.6g} s, '
            f'the recording {self.source} {run} (--start-time + its time): they do not overlap '
            '(a different time base? shift the speed file with --speed-offset S)'
        )
