"""DAQ export formats read with the library made for each, as :class:`~.columns.ColumnFile`.

=========================  ==========  ==========================================  ========
format                     library     columns                                      streamed
=========================  ==========  ==========================================  ========
MATLAB v7.3 (HDF5)         h5py        vectors; ``data`` (N x C) + ``channels``      yes
NI TDMS                    npTDMS      ``group/channel``; rate from wf_increment     yes
ASAM MDF 3/4               asammdf     channels; the group's master is the time      yes
UFF58 (universal file)     own reader  one function per dataset (``id1``); dx rate   yes
=========================  ==========  ==========================================  ========

Streamed formats read rows ``r0:r1`` of a column from the file (HDF5 hyperslabs, TDMS
segment offsets, MDF record ranges, UFF58 byte offsets), so memory stays at one chunk of rows.
UFF58 (ASCII and binary 58b) has a reader of its own, :mod:`railtwin.fielddata.uff58`: pyuff
reads and parses a whole file in memory, so its memory would grow with the recording.

Each library raises its own exceptions on a damaged file; every one of them becomes one
:class:`FieldDataError` naming the file, never a traceback (:class:`~.columns.OpenedColumns`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from railtwin.fielddata.columns import F64, Column, OpenedColumns, unique_names
from railtwin.fielddata.errors import FieldDataError
from railtwin.text import printable


class TdmsColumns(OpenedColumns):
    """A TDMS file opened for streaming (``TdmsFile.open``: metadata now, data on demand)."""

    format = 'NI TDMS'
    kind = 'TDMS'

    def _open(self) -> None:
        from nptdms import TdmsFile  # noqa: PLC0415  # imported by the formats that need it

        self._file = TdmsFile.open(self.path)
        self._channels: dict[str, Any] = {}
        for group in self._file.groups():
            for ch in group.channels():
                name = f'{group.name}/{ch.name}'
                props = ch.properties
                inc = props.get('wf_increment')
                rate = 1.0 / float(inc) if inc and math.isfinite(float(inc)) and float(inc) > 0 else None
                unit = props.get('unit_string')
                self._channels[name] = ch
                self.columns[name] = Column(name, len(ch), rate, str(unit) if unit else None)

    def read(self, name: str, r0: int, r1: int) -> F64:
        """Rows ``r0:r1`` of a channel (scaled as the file says)."""
        try:
            data = self._channels[name].read_data(offset=r0, length=r1 - r0)
        except Exception as err:  # noqa: BLE001  # a damaged segment
            raise self.damaged(err) from None
        return np.asarray(data, dtype=np.float64)

    def close(self) -> None:
        """Close the file."""
        self._file.close()


class MdfColumns(OpenedColumns):
    """An MDF 3/4 file: channels by name, each group's master channel as its time."""

    format = 'ASAM MDF'
    kind = 'MDF'

    def _open(self) -> None:
        from asammdf import MDF  # noqa: PLC0415

        self._mdf = MDF(self.path)
        entries: list[tuple[str, int, int, Column]] = []
        groups: list[Any] = list(self._mdf.groups)
        for gi, group in enumerate(groups):
            n = int(group.channel_group.cycles_nr)
            master = self._mdf.masters_db.get(gi)
            for ci, ch in enumerate(group.channels):
                unit = getattr(ch, 'unit', '') or None
                entries.append((ch.name, gi, ci, Column(ch.name, n, None, unit, is_time=ci == master)))
        names = unique_names([e[0] for e in entries])
        self._where = {
            name: (gi, ci, col.is_time) for name, (_, gi, ci, col) in zip(names, entries, strict=True)
        }
        self.columns = {
            name: Column(name, col.length, col.rate_hz, col.units, col.is_time)
            for name, (_, _, _, col) in zip(names, entries, strict=True)
        }

    def read(self, name: str, r0: int, r1: int) -> F64:
        """Rows ``r0:r1`` of a channel, physical values (the file's conversion applied)."""
        gi, ci, is_time = self._where[name]
        try:
            if is_time:
                data = self._mdf.get_master(gi, record_offset=r0, record_count=r1 - r0)
            else:
                data = self._mdf.get(group=gi, index=ci, record_offset=r0, record_count=r1 - r0).samples
        except Exception as err:  # noqa: BLE001
            raise self.damaged(err) from None
        return np.asarray(data, dtype=np.float64)

    def close(self) -> None:
        """Close the file."""
        self._mdf.close()


class Mat73Columns(OpenedColumns):
    """A MATLAB v7.3 file (HDF5, by h5py): numeric vectors, and ``data`` + ``channels`` expanded.

    MATLAB writes an N x C matrix as an HDF5 dataset of shape (C, N) (column-major), so a
    channel's samples are one contiguous row of the dataset: a row range is one hyperslab.
    A ``data`` matrix with a ``channels`` variable (numbers, or names like ``ch01``) offers
    one column per channel, named ``chNN``, as the v5 reader reads it.
    """

    format = 'MATLAB v7.3'
    kind = 'MATLAB v7.3'

    def _open(self) -> None:
        import h5py  # noqa: PLC0415

        self._h5 = h5py.File(self.path, 'r')
        self._sources: dict[str, tuple[Any, int | None]] = {}
        datasets = {k: v for k, v in self._h5.items() if isinstance(v, h5py.Dataset)}
        for name, ds in datasets.items():
            cls = _attr(ds, 'MATLAB_class')
            if name in {'data', 'channels'} or cls not in _NUMERIC or ds.ndim != 2 or min(ds.shape) != 1:  # noqa: PLR2004
                continue
            self._add(name, ds, None, ds.size)
        if 'data' in datasets:
            self._matrix(datasets['data'], datasets.get('channels'))

    def _add(self, name: str, ds: Any, row: int | None, length: int) -> None:
        self._sources[name] = (ds, row)
        self.columns[name] = Column(name, int(length))

    def _matrix(self, data: Any, channels: Any) -> None:
        if data.ndim != 2 or _attr(data, 'MATLAB_class') not in _NUMERIC:  # noqa: PLR2004
            msg = f'{self.path}: variable data must be a numeric N x C matrix'
            raise FieldDataError(msg)
        if channels is None:
            msg = f'{self.path}: variable data needs a channels variable (the channel of each column)'
            raise FieldDataError(msg)
        names = self._channel_names(channels)
        c, n = data.shape
        if len(names) != c:
            msg = f'{self.path}: channels names {len(names)} channels, data has {c} columns'
            raise FieldDataError(msg)
        for j, name in enumerate(names):
            self._add(name, data, j, n)

    def _channel_names(self, ds: Any) -> list[str]:
        cls = _attr(ds, 'MATLAB_class')
        if cls in _NUMERIC:
            values = np.asarray(ds[()], dtype=np.float64).ravel()
            if not np.all(np.isfinite(values)) or np.any(values != np.round(values)):
                msg = f'{self.path}: channels must hold whole channel numbers'
                raise FieldDataError(msg)
            return [f'ch{int(v):02d}' for v in values]
        if cls == 'char':  # a char matrix: one name per row, stored column-major
            codes = np.asarray(ds[()], dtype=np.uint16)
            return [''.join(map(chr, row)).strip() for row in codes.T]
        if cls == 'cell':
            return [
                ''.join(map(chr, np.asarray(self._h5[ref][()]).ravel())).strip() for ref in np.ravel(ds[()])
            ]
        msg = f'{self.path}: channels is a {printable(str(cls))}, expected numbers or names'
        raise FieldDataError(msg)

    def read(self, name: str, r0: int, r1: int) -> F64:
        """Rows ``r0:r1`` of a column (one hyperslab)."""
        ds, row = self._sources[name]
        try:
            if row is not None:
                data = ds[row, r0:r1]
            elif ds.shape[0] == 1:
                data = ds[0, r0:r1]
            else:
                data = ds[r0:r1, 0]
        except Exception as err:  # noqa: BLE001
            raise self.damaged(err) from None
        return np.asarray(data, dtype=np.float64)

    def close(self) -> None:
        """Close the file."""
        self._h5.close()


_NUMERIC = {'double', 'single', 'int8', 'uint8', 'int16', 'uint16', 'int32', 'uint32', 'int64', 'uint64'}


def _attr(ds: Any, key: str) -> str | None:
    value = ds.attrs.get(key)
    if value is None:
        return None
    return value.decode('ascii', 'replace') if isinstance(value, bytes) else str(value)
