"""MATLAB .mat (v5/v7) tables.

Variables: ``time_s``, optional ``speed_kmh``/``distance_m``, and the
channels either as ``data`` (N x C) with ``channels`` (C numbers, or names like ``ch01``) or
as vectors ``ch01`` .. ``ch39``. The arrays are located in the file and read in row
blocks (see :mod:`railtwin.fielddata.matv5`), never loaded whole.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import BinaryIO

import numpy as np
import numpy.typing as npt
import scipy.io

from railtwin.fielddata.columns import Column
from railtwin.fielddata.errors import FieldDataError
from railtwin.fielddata.matv5 import MatArray, MatFile
from railtwin.fielddata.table import (
    CHUNK_ROWS,
    DISTANCE,
    SPEED,
    TIME,
    OpenedTable,
    RowChunk,
    channel_number,
    check_channels,
)
from railtwin.text import printable

DATA = 'data'
CHANNELS = 'channels'


class MatTable(OpenedTable):
    """A .mat file opened for streaming; a context manager (temporary files).

    Args:
        path: The .mat file.
        valid_channels: Channel numbers of the sensor layout.
        chunk_rows: Rows per chunk.
    """

    def __init__(self, path: Path | str, valid_channels: set[int], *, chunk_rows: int = CHUNK_ROWS) -> None:
        self.path = Path(path)
        self._source = str(self.path)
        self.chunk_rows = chunk_rows
        self._data: MatArray | None = None
        self._rows_last = False
        self._columns: list[MatArray] = []
        self._files: dict[Path, BinaryIO] = {}
        self._mat = MatFile(self.path)
        try:
            self._setup(valid_channels)
        except BaseException:
            self._mat.close()
            raise

    def close(self) -> None:
        """Drop the maps and remove temporary files."""
        self._columns = []
        self._data = None
        for f in self._files.values():
            f.close()
        self._files.clear()
        self._mat.close()

    def _file(self, arr: MatArray) -> BinaryIO:
        f = self._files.get(arr.file)
        if f is None:
            f = self._files[arr.file] = arr.file.open('rb')
        return f

    def _rows(self, arr: MatArray, r0: int, r1: int) -> npt.NDArray[np.float64]:
        return arr.read_rows(self._file(arr), r0, r1)

    def _vector(self, name: str) -> MatArray:
        arr = self._mat.arrays.get(name)
        if arr is None:
            what = 'is not a numeric array' if name in self._mat.other else 'is missing'
            msg = f'{self.path}: variable {name} {what}'
            raise FieldDataError(msg)
        if sum(d > 1 for d in arr.shape) > 1:
            msg = f'{self.path}: variable {name} has shape {"x".join(map(str, arr.shape))}, expected a vector'
            raise FieldDataError(msg)
        return arr

    def _setup(self, valid: set[int]) -> None:
        names = self._mat.names
        if TIME not in names:
            shown = printable(', '.join(sorted(names)) or 'none')
            msg = f'{self.path}: no variable {TIME} (variables: {shown})'
            raise FieldDataError(msg)
        self._time = self._vector(TIME)
        n = self._time.length
        self._speed = self._vector(SPEED) if SPEED in names else None
        self._distance = self._vector(DISTANCE) if DISTANCE in names else None
        self._data = None
        self._columns = []
        vectors = sorted((c, name) for name in names if (c := channel_number(name)) is not None)
        if DATA in names:
            channels = self._matrix_channels(n)
        else:
            channels = [c for c, _ in vectors]
            self._columns = [self._vector(name) for _, name in vectors]
        check_channels(str(self.path), channels, valid)
        self._channels = tuple(channels)
        for label, vec in [(SPEED, self._speed), (DISTANCE, self._distance)] + [
            (name, col) for (_, name), col in zip(vectors, self._columns, strict=False)
        ]:
            if vec is not None and vec.length != n:
                msg = f'{self.path}: {label} has {vec.length} samples, {TIME} has {n}'
                raise FieldDataError(msg)
        used = {TIME, SPEED, DISTANCE, DATA, CHANNELS} | (
            {name for _, name in vectors} if DATA not in names else set()
        )
        self._ignored = tuple(sorted(names - used))
        self._has_speed = self._speed is not None
        self._has_distance = self._distance is not None
        self._n = self._progress_total = n

    def _matrix_channels(self, n: int) -> list[int]:
        arr = self._mat.arrays.get(DATA)
        if arr is None or len(arr.shape) != 2:  # noqa: PLR2004
            msg = f'{self.path}: variable {DATA} must be a numeric N x C matrix'
            raise FieldDataError(msg)
        rows, cols = arr.shape
        self._rows_last = rows != n and cols == n  # stored C x N: read it transposed
        if self._rows_last:
            rows, cols = cols, rows
        if rows != n:
            msg = f'{self.path}: {DATA} is {rows} x {cols}, {TIME} has {n} samples'
            raise FieldDataError(msg)
        self._data = arr
        channels = self._channel_list()
        if len(channels) != cols:
            msg = f'{self.path}: {CHANNELS} names {len(channels)} channels, {DATA} has {cols} columns'
            raise FieldDataError(msg)
        return channels

    def _channel_list(self) -> list[int]:
        return channel_list(self._mat, self.path, self._vector, self._rows)

    def chunks(self) -> Iterator[tuple[RowChunk, int]]:
        """(rows, rows consumed) in order, read from the file block by block."""
        for r0 in range(0, self._n, self.chunk_rows):
            r1 = min(self._n, r0 + self.chunk_rows)
            if self._data is not None:
                values = self._data.read_rows(
                    self._file(self._data), r0, r1, rows_last=self._rows_last, matrix=True
                )
            else:
                values = np.column_stack([self._rows(c, r0, r1) for c in self._columns])
            chunk = RowChunk(
                first_row=r0,
                time_s=self._rows(self._time, r0, r1),
                values=values.reshape(r1 - r0, len(self._channels)),
                speed_kmh=None if self._speed is None else self._rows(self._speed, r0, r1),
                distance_m=None if self._distance is None else self._rows(self._distance, r0, r1),
            )
            yield chunk, r1 - r0


def channel_list(
    mat: MatFile,
    path: Path,
    vector: Callable[[str], MatArray],
    rows: Callable[[MatArray, int, int], npt.NDArray[np.float64]],
) -> list[int]:
    """The channel numbers of a ``data`` matrix, from its ``channels`` variable (numbers or names)."""
    if CHANNELS not in mat.names:
        msg = f'{path}: variable {DATA} needs a {CHANNELS} variable (the channel of each column)'
        raise FieldDataError(msg)
    if CHANNELS in mat.arrays:
        arr = vector(CHANNELS)
        values = rows(arr, 0, arr.length)
        if not np.all(np.isfinite(values)) or np.any(values != np.round(values)):
            msg = f'{path}: {CHANNELS} must hold whole channel numbers'
            raise FieldDataError(msg)
        return [int(v) for v in values]
    try:
        raw = scipy.io.loadmat(path, variable_names=[CHANNELS], squeeze_me=True)[CHANNELS]
    except (ValueError, OSError, TypeError, KeyError, UnicodeDecodeError, MemoryError) as err:
        msg = f'{path}: variable {CHANNELS} is damaged ({type(err).__name__}: {printable(str(err))})'
        raise FieldDataError(msg) from None
    names = [str(x).strip() for x in np.atleast_1d(raw).ravel()]
    numbers = [channel_number(x) for x in names]
    if any(c is None for c in numbers):
        msg = f'{path}: {CHANNELS} holds names that are not channels (expected ch01..ch39)'
        raise FieldDataError(msg)
    return [c for c in numbers if c is not None]


class Mat5Columns:
    """A MATLAB v5/v7 file as named columns, for a channel map.

    Every numeric vector, and a ``data`` matrix with its ``channels`` expanded into columns
    ``chNN`` (read in row blocks).
    """

    format = 'MATLAB v5/v7'
    streamed = True

    def __init__(self, path: Path) -> None:
        self.path = path
        self.source = str(path)
        self._mat = MatFile(path)
        self._files: dict[Path, BinaryIO] = {}
        self._src: dict[str, tuple[MatArray, int | None, bool]] = {}
        self.columns: dict[str, Column] = {}
        try:
            for name, arr in self._mat.arrays.items():
                if name not in {DATA, CHANNELS} and sum(d > 1 for d in arr.shape) <= 1:
                    self._src[name] = (arr, None, False)
                    self.columns[name] = Column(name, arr.length)
            data = self._mat.arrays.get(DATA)
            if data is not None and len(data.shape) == 2:  # noqa: PLR2004
                numbers = channel_list(
                    self._mat,
                    path,
                    self._mat.arrays.__getitem__,
                    lambda a, r0, r1: a.read_rows(self._open(a), r0, r1),
                )
                rows_last = data.shape[0] == len(numbers) and data.shape[1] != len(numbers)
                n = data.shape[1] if rows_last else data.shape[0]
                for j, number in enumerate(numbers):
                    name = f'ch{number:02d}'
                    self._src[name] = (data, j, rows_last)
                    self.columns[name] = Column(name, n)
        except BaseException:
            self.close()
            raise

    def read(self, name: str, r0: int, r1: int) -> npt.NDArray[np.float64]:
        """Rows ``r0:r1`` of a column."""
        arr, j, rows_last = self._src[name]
        f = self._open(arr)
        if j is None:
            return arr.read_rows(f, r0, r1)
        return arr.read_column(f, j, r0, r1, rows_last=rows_last)

    def _open(self, arr: MatArray) -> BinaryIO:
        f = self._files.get(arr.file)
        if f is None:
            f = self._files[arr.file] = arr.file.open('rb')
        return f

    def close(self) -> None:
        """Close the files and remove temporary ones."""
        for f in self._files.values():
            f.close()
        self._files.clear()
        self._mat.close()
