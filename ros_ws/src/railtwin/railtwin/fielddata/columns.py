"""Column-oriented exports (MATLAB v7.3, TDMS, MDF4, UFF58) as one kind of table.

A format module opens its file with the library made for it and offers named columns
(:class:`ColumnFile`): a length, the sample rate the file stores (if any), the units it
stores (if any), and a read of rows ``r0:r1``. A channel map (see
:mod:`railtwin.fielddata.channel_map`) says which columns are time, speed, distance, a
tacho and which layout channel; :class:`ColumnTable` then serves the rows in chunks,
reading only those rows from the file where the format allows it (``streamed``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Protocol

import numpy as np
import numpy.typing as npt

from railtwin.fielddata.channel_map import ChannelMap, ChannelSpec, Tacho, default_map, find
from railtwin.fielddata.errors import FieldDataError
from railtwin.fielddata.table import CHUNK_ROWS, TIME, OpenedTable, RowChunk, check_channels
from railtwin.layout import Layout
from railtwin.text import printable
from railtwin.units import KMH_PER_MPS

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Column:
    """One named column of a file.

    Attributes:
        name: As the file names it (``group/channel`` where the format has groups).
        length: Number of samples.
        rate_hz: Sample rate the file stores for it (Hz), None if none.
        units: Units the file stores for it, None if none.
        is_time: True for a column the format declares as the time axis (an MDF master).
    """

    name: str
    length: int
    rate_hz: float | None = None
    units: str | None = None
    is_time: bool = False


class ColumnFile(Protocol):
    """An open file of named columns."""

    source: str
    format: str
    streamed: bool
    columns: dict[str, Column]

    def read(self, name: str, r0: int, r1: int) -> F64:
        """Rows ``r0:r1`` of a column, as float64."""
        ...

    def close(self) -> None:
        """Release the file."""
        ...


class OpenedColumns:
    """What every :class:`ColumnFile` reader of a format module shares (a base class).

    A subclass names its ``format``, the ``kind`` of file a damaged one is called in the error
    (``cannot read the TDMS file: ...``), and opens its file in :meth:`_open`, filling
    :attr:`columns`. Each format library raises its own exceptions on a damaged file; every one
    of them becomes one :class:`FieldDataError` naming the file, never a traceback.
    """

    format: str
    kind: str
    streamed = True

    def __init__(self, path: Path) -> None:
        self.source = str(path)
        self.path = path
        self.columns: dict[str, Column] = {}
        try:
            self._open()
        except FieldDataError:
            raise
        except Exception as err:  # noqa: BLE001  # the libraries raise many kinds on damaged files
            raise self.damaged(err) from None

    def _open(self) -> None:
        """Open the file and fill :attr:`columns`."""
        raise NotImplementedError

    def damaged(self, err: BaseException) -> FieldDataError:
        """The one error of a file the format library cannot read."""
        return FieldDataError(
            f'{self.path}: cannot read the {self.kind} file: {type(err).__name__}: {printable(str(err), 200)}'
        )


def unique_names(names: list[str]) -> list[str]:
    """The names, each repeated one numbered (``name#2``, ``name#3``) so that every one is unique."""
    seen: dict[str, int] = {}
    out = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f'{name}#{seen[name]}')
    return out


@dataclass(frozen=True)
class Roles:
    """What each used column is."""

    time: str | None
    speed: str | None
    speed_factor: float
    distance: str | None
    tacho: Tacho | None
    channels: tuple[tuple[ChannelSpec, str], ...]  # (spec, column name), in map order


def resolve(names: list[str], cmap: ChannelMap | None, source: str, valid: set[int]) -> Roles:
    """Match a map (default: the bundled naming) against the names a file holds.

    Raises:
        FieldDataError: A mapped name the file lacks, a channel twice or not in the layout.
    """
    m = cmap or default_map(names)
    where = f'{source} (map {m.source})'
    channels = tuple((spec, find(names, spec.source, where)) for spec in m.channels)
    check_channels(source, [spec.channel for spec, _ in channels], valid)
    used = [name for _, name in channels]
    if len(set(used)) != len(used):
        msg = f'{where}: one source column is mapped to two channels'
        raise FieldDataError(msg)
    return Roles(
        time=find(names, m.time, where) if m.time else None,
        speed=find(names, m.speed, where) if m.speed else None,
        speed_factor=m.speed_factor,
        distance=find(names, m.distance, where) if m.distance else None,
        tacho=Tacho(find(names, m.tacho.column, where), m.tacho.pulses_per_rev, m.tacho.wheel_radius_m)
        if m.tacho
        else None,
        channels=channels,
    )


class _TachoSpeed:
    """Speed (km/h) per row from a pulse train, carried across chunks.

    A pulse is a rising crossing of the level halfway between the first chunk's extremes;
    its time is interpolated between the two samples. Between pulses the speed of the
    last pulse period holds: v = 2 pi r / (pulses_per_rev * period). Rows before the second
    pulse have no speed (NaN, flagged by the quality check).
    """

    def __init__(self, tacho: Tacho) -> None:
        self.tacho = tacho
        self.level: float | None = None
        self.prev: tuple[float, float] | None = None  # (time, value) of the last sample
        self.last_edge: float | None = None
        self.speed = math.nan

    def __call__(self, t: F64, x: F64) -> F64:
        if self.level is None:
            self.level = 0.5 * (float(np.nanmin(x)) + float(np.nanmax(x)))
        tt = t if self.prev is None else np.concatenate(([self.prev[0]], t))
        xx = x if self.prev is None else np.concatenate(([self.prev[1]], x))
        k = np.flatnonzero((xx[:-1] < self.level) & (xx[1:] >= self.level)) + 1
        frac = (self.level - xx[k - 1]) / (xx[k] - xx[k - 1])
        edges = tt[k - 1] + frac * (tt[k] - tt[k - 1])
        out = np.empty(t.size)
        start = 0
        offset = 0 if self.prev is None else 1
        circumference = 2 * math.pi * self.tacho.wheel_radius_m
        for row, edge in zip((k - offset).tolist(), edges.tolist(), strict=True):
            out[start:row] = self.speed
            if self.last_edge is not None and edge > self.last_edge:
                self.speed = (
                    KMH_PER_MPS * circumference / (self.tacho.pulses_per_rev * (edge - self.last_edge))
                )
            self.last_edge = edge
            start = row
        out[start:] = self.speed
        self.prev = (float(t[-1]), float(x[-1]))
        return out


class ColumnTable(OpenedTable):
    """A :class:`ColumnFile` read through a channel map; a context manager (closes the file).

    Args:
        file: The open file.
        layout: The sensor layout.
        cmap: The channel map; None: the bundled naming.
        units: ``--units``: units of the channels the map gives none for.
        rate_hint: ``--rate``, for the times of a tacho in a file without time or stored rate.
        chunk_rows: Rows per chunk.
    """

    def __init__(
        self,
        file: ColumnFile,
        layout: Layout,
        cmap: ChannelMap | None,
        units: str,
        *,
        rate_hint: float | None = None,
        chunk_rows: int = CHUNK_ROWS,
    ) -> None:
        self.file = file
        self._source = file.source
        self.rate_hint = rate_hint
        self.chunk_rows = chunk_rows
        try:
            self._setup(layout, cmap, units)
        except BaseException:
            file.close()
            raise

    def _setup(self, layout: Layout, cmap: ChannelMap | None, units: str) -> None:
        names = list(self.file.columns)
        valid = {c.number for c in layout.channels}
        roles = resolve(names, cmap, self.file.source, valid)
        if roles.time is None and (cmap is None or cmap.rate_hz is None):
            # no time named: the format's declared time axis (an MDF master), else a time_s column
            declared = [c.name for c in self.file.columns.values() if c.is_time]
            named = [n for n in names if n.rsplit('/', 1)[-1].lower() == TIME]
            time = (declared or named)[:1]
            roles = replace(roles, time=time[0] if time else None)
        self.roles = roles
        cols = self.file.columns
        lengths = {name: cols[name].length for _, name in roles.channels}
        for extra in (roles.time, roles.speed, roles.distance, roles.tacho.column if roles.tacho else None):
            if extra is not None:
                lengths[extra] = cols[extra].length
        if len(set(lengths.values())) > 1:
            shown = ', '.join(f'{printable(k)} {v}' for k, v in list(lengths.items())[:6])
            msg = f'{self.file.source}: the mapped columns differ in length ({shown}): resample to one rate'
            raise FieldDataError(msg)
        self._n = self._progress_total = next(iter(lengths.values()))
        rates = {r for _, name in roles.channels if (r := cols[name].rate_hz) is not None}
        if len(rates) > 1:
            msg = (
                f'{self.file.source}: the mapped channels are stored at different rates ({sorted(rates)} Hz)'
            )
            raise FieldDataError(msg)
        stored = rates.pop() if rates else None
        self._rate = cmap.rate_hz if cmap is not None and cmap.rate_hz is not None else stored
        self._channels = tuple(spec.channel for spec, _ in roles.channels)
        self._scales = np.array([spec.factor(layout, units) for spec, _ in roles.channels])
        used = {name for _, name in roles.channels} | {roles.time, roles.speed, roles.distance}
        if roles.tacho:
            used.add(roles.tacho.column)
        self._ignored = tuple(n for n in names if n not in used)
        self._has_speed = roles.speed is not None or roles.tacho is not None
        self._has_distance = roles.distance is not None

    def close(self) -> None:
        """Close the file."""
        self.file.close()

    def chunks(self) -> Iterator[tuple[RowChunk, int]]:
        """(rows, rows consumed) in order."""
        r = self.roles
        tacho = _TachoSpeed(r.tacho) if r.tacho else None
        for r0 in range(0, self._n, self.chunk_rows):
            r1 = min(self._n, r0 + self.chunk_rows)
            values = np.column_stack([self.file.read(name, r0, r1) for _, name in r.channels])
            t = self.file.read(r.time, r0, r1) if r.time else None
            speed = self.file.read(r.speed, r0, r1) * r.speed_factor if r.speed else None
            if tacho is not None and r.tacho is not None:
                rate = self._rate or self.rate_hint
                if t is None and rate is None:
                    msg = f'{self.source}: a tacho needs a time column or a sample rate (--rate)'
                    raise FieldDataError(msg)
                tt = t if t is not None else np.arange(r0, r1) / float(rate or 1.0)
                speed = tacho(tt, self.file.read(r.tacho.column, r0, r1))
            distance = self.file.read(r.distance, r0, r1) if r.distance else None
            yield RowChunk(r0, t, values.reshape(r1 - r0, len(self._channels)), speed, distance), r1 - r0
