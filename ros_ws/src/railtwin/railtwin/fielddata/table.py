"""What every importer reads: a table of rows (one per sample) in chunks.

A table has a time column (s), optional speed (km/h) and distance (m) columns, and the
accelerometer channels it carries (test-layout numbers) in raw units (V, g or m/s^2).
Readers stream the rows in chunks so that an hour of 39 channels at 2 kHz never needs to
be in memory at once.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Literal, Protocol, Self, get_args

import numpy as np
import numpy.typing as npt

from railtwin.fielddata.errors import FieldDataError

Units = Literal['volts', 'g', 'm/s2']
UNITS: tuple[Units, ...] = get_args(Units)

#: Rows per chunk a reader yields (about 0.5 MB per chunk of 40 float64 columns).
CHUNK_ROWS = 20_000

TIME = 'time_s'
SPEED = 'speed_kmh'
DISTANCE = 'distance_m'

_CHANNEL = re.compile(r'^ch0*([1-9][0-9]*)$')


@dataclass(frozen=True)
class RowChunk:
    """Consecutive rows of a table.

    Attributes:
        first_row: Index of the first row in the table.
        time_s: Time of every row (s), shape (n,); None for a table without time (the
            importer then places the rows at the table's or the user's sample rate).
        values: Channel values in the table's units, shape (n, n_channels), float64.
        speed_kmh: Speed (km/h), shape (n,), or None.
        distance_m: Distance (m), shape (n,), or None.
    """

    first_row: int
    time_s: npt.NDArray[np.float64] | None
    values: npt.NDArray[np.float64]
    speed_kmh: npt.NDArray[np.float64] | None = None
    distance_m: npt.NDArray[np.float64] | None = None

    @property
    def n_rows(self) -> int:
        """Number of rows."""
        return int(self.values.shape[0])


class CarriesOdometry:
    """``has_speed`` and ``has_distance`` of data that carries optional speed and distance arrays.

    A base class for the dataclasses whose fields ``speed_kmh`` and ``distance_m`` are the
    arrays (None: not given).
    """

    speed_kmh: npt.NDArray[np.float64] | None
    distance_m: npt.NDArray[np.float64] | None

    @property
    def has_speed(self) -> bool:
        """True when speed is given."""
        return self.speed_kmh is not None

    @property
    def has_distance(self) -> bool:
        """True when distance is given."""
        return self.distance_m is not None


class Table(Protocol):
    """A readable table of samples."""

    @property
    def source(self) -> str:
        """The input, for messages."""
        ...

    @property
    def channels(self) -> tuple[int, ...]:
        """Test-layout channel number of each value column."""
        ...

    @property
    def rate_hz(self) -> float | None:
        """The sample rate the file itself stores (Hz), None when it stores none."""
        ...

    @property
    def scales(self) -> npt.NDArray[np.float64] | None:
        """Per value column, the factor to m/s^2 (a channel map's units); None: ``--units``."""
        ...

    @property
    def has_speed(self) -> bool:
        """True when the table has a speed column."""
        ...

    @property
    def has_distance(self) -> bool:
        """True when the table has a distance column."""
        ...

    @property
    def ignored_columns(self) -> tuple[str, ...]:
        """Columns the importer does not use."""
        ...

    @property
    def progress_total(self) -> int:
        """Total of the progress units (bytes or rows)."""
        ...

    def chunks(self) -> Iterator[tuple[RowChunk, int]]:
        """(rows, progress units consumed) in order."""
        ...


class OpenedTable:
    """The :class:`Table` properties a reader knows once its file is open (a base class).

    The reader sets them while it opens the file: ``_source`` (the input, for messages),
    ``_channels`` (layout channel of each value column), ``_rate`` (the sample rate the file or
    the channel map states, None: the time column gives it), ``_scales`` (per value column, the
    factor to m/s^2 of a channel map; None: the ``--units`` of the import), ``_has_speed`` and
    ``_has_distance``, ``_ignored`` (columns the importer does not use) and ``_progress_total``
    (bytes or rows). It is a context manager: leaving it calls :meth:`close`, which releases
    what the reader holds open (nothing, unless a reader overrides it).
    """

    _source: str
    _channels: tuple[int, ...]
    _rate: float | None = None
    _scales: npt.NDArray[np.float64] | None = None
    _has_speed: bool = False
    _has_distance: bool = False
    _ignored: tuple[str, ...] = ()
    _progress_total: int

    def __enter__(self) -> Self:
        """The open table."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Release the file (:meth:`close`)."""
        self.close()

    def close(self) -> None:
        """Release what the reader holds open: nothing here."""

    @property
    def source(self) -> str:
        """The input, for messages."""
        return self._source

    @property
    def channels(self) -> tuple[int, ...]:
        """Test-layout channel number of each value column."""
        return self._channels

    @property
    def rate_hz(self) -> float | None:
        """The sample rate the file or the channel map states (Hz); None: the time column gives it."""
        return self._rate

    @property
    def scales(self) -> npt.NDArray[np.float64] | None:
        """Per value column, the factor to m/s^2 (a channel map's units); None: ``--units``."""
        return self._scales

    @property
    def has_speed(self) -> bool:
        """True when the table gives speed (a column, or a tacho through a channel map)."""
        return self._has_speed

    @property
    def has_distance(self) -> bool:
        """True when the table has a distance column."""
        return self._has_distance

    @property
    def ignored_columns(self) -> tuple[str, ...]:
        """Columns the importer does not use."""
        return self._ignored

    @property
    def progress_total(self) -> int:
        """Total of the progress units (bytes or rows)."""
        return self._progress_total


def channel_number(name: str) -> int | None:
    """The channel number of a column name like ``ch01`` or ``ch1``; None otherwise."""
    match = _CHANNEL.match(name.strip().lower())
    return int(match.group(1)) if match else None


def check_units(units: str) -> Units:
    """Validate a ``--units`` value."""
    if units not in UNITS:
        msg = f'unknown units {units!r} (expected one of {", ".join(UNITS)})'
        raise FieldDataError(msg)
    return units


def check_channels(source: str, channels: list[int], valid: set[int]) -> None:
    """Refuse duplicated channels and channels the layout does not have."""
    seen: set[int] = set()
    for number in channels:
        if number in seen:
            msg = f'{source}: channel {number} appears twice'
            raise FieldDataError(msg)
        seen.add(number)
    unknown = sorted(seen - valid)
    if unknown:
        msg = f'{source}: channel(s) {", ".join(map(str, unknown))} are not in the sensor layout'
        raise FieldDataError(msg)
    if not channels:
        msg = f'{source}: no channel columns (expected ch01..ch39 or ch1..ch39)'
        raise FieldDataError(msg)
