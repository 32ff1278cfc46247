"""A table of in-memory arrays (generators, simulations, tests) for the same import path."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from railtwin.fielddata.errors import FieldDataError
from railtwin.fielddata.table import CHUNK_ROWS, CarriesOdometry, RowChunk


@dataclass(frozen=True)
class ArrayTable(CarriesOdometry):
    """Rows given as arrays.

    Attributes:
        source: Name of the data, for messages and the report.
        time_s: Time of every row (s), shape (n,).
        values: Channel values, shape (n, n_channels).
        channels: Channel number of each column.
        speed_kmh: Speed (km/h), shape (n,), or None.
        distance_m: Distance (m), shape (n,), or None.
        chunk_rows: Rows per chunk.
        stored_rate_hz: The sample rate that comes with the arrays (Hz), if any.
    """

    source: str
    time_s: npt.NDArray[np.float64]
    values: npt.NDArray[np.float64]
    channels: tuple[int, ...]
    speed_kmh: npt.NDArray[np.float64] | None = None
    distance_m: npt.NDArray[np.float64] | None = None
    chunk_rows: int = CHUNK_ROWS
    stored_rate_hz: float | None = None

    def __post_init__(self) -> None:
        """Check the shapes once."""
        n = self.time_s.shape[0]
        if self.values.shape != (n, len(self.channels)):
            shape = self.values.shape
            msg = f'{self.source}: values of shape {shape} for {n} rows and {len(self.channels)} channels'
            raise FieldDataError(msg)
        for name, arr in (('speed_kmh', self.speed_kmh), ('distance_m', self.distance_m)):
            if arr is not None and arr.shape != (n,):
                msg = f'{self.source}: {name} of shape {arr.shape} for {n} rows'
                raise FieldDataError(msg)

    @property
    def rate_hz(self) -> float | None:
        """The sample rate given with the arrays (Hz), if any."""
        return self.stored_rate_hz

    @property
    def scales(self) -> npt.NDArray[np.float64] | None:
        """None: every channel is in the ``--units`` of the import."""
        return None

    @property
    def ignored_columns(self) -> tuple[str, ...]:
        """None: every array is used."""
        return ()

    @property
    def progress_total(self) -> int:
        """Number of rows."""
        return int(self.time_s.shape[0])

    def chunks(self) -> Iterator[tuple[RowChunk, int]]:
        """(rows, rows consumed) in order."""
        n = self.progress_total
        for r0 in range(0, n, self.chunk_rows):
            r1 = min(n, r0 + self.chunk_rows)
            yield (
                RowChunk(
                    first_row=r0,
                    time_s=self.time_s[r0:r1],
                    values=np.asarray(self.values[r0:r1], dtype=np.float64),
                    speed_kmh=None if self.speed_kmh is None else self.speed_kmh[r0:r1],
                    distance_m=None if self.distance_m is None else self.distance_m[r0:r1],
                ),
                r1 - r0,
            )
