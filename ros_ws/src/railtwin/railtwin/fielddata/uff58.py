"""Universal file format 58 (UFF58, ASCII and binary 58b), read in bounded pieces.

pyuff, the library the tests write UFF58 with, reads a whole file into memory to find its
datasets (``UFF.refresh`` reads every byte) and parses each dataset whole, so a 20-minute
39-channel recording at 12.8 kHz would be gigabytes in memory. This reader makes one pass
over the file that keeps only each dataset's header and where its data lies, and then reads
a row range of one function at a time:

- binary 58b: the data is one contiguous array (byte order and precision in the ``58b``
  header line), so a row range is one seek and one read;
- ASCII 58: fixed-width fields, ``E13.5`` six to a line (single precision) or ``E20.12``
  four to a line (double). When every data line but the last has the same length (as
  writers write them) a row range is one seek and one read; otherwise the pass records the
  byte offset of every 1024th data line and a read starts from the nearest one.

The record layout is the one of the SDRC/Siemens universal file specification for dataset 58
(the header records 1-11, record 7: ordinate data type, number of values, abscissa spacing,
minimum and increment). Only what a time recording uses is read: real functions with even
abscissa spacing. Complex functions and uneven spacing (spectra, FRFs, logged points) are
refused with one line; other dataset types (geometry, units) are skipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np

from railtwin.fielddata.columns import F64, Column, OpenedColumns, unique_names
from railtwin.fielddata.errors import FieldDataError
from railtwin.text import printable

#: Ordinate data types of record 7: real single and real double precision.
_REAL_SINGLE, _REAL_DOUBLE = 2, 4
#: Complex single and double (refused: a time recording is real).
_COMPLEX = {5, 6}
#: Header records after the dataset type line (records 1-11 of dataset 58).
_HEADER_LINES = 11
#: ASCII data lines between two remembered offsets (when the lines are not of one length).
_LINE_STRIDE = 1024
#: Longest line a dataset header may have (bytes): the records are 80 columns.
_MAX_HEADER_LINE = 4096


@dataclass(frozen=True)
class _Dataset:
    """Where one function's values lie in the file."""

    name: str
    length: int
    rate_hz: float
    units: str | None
    offset: int  # byte offset of the first value (binary) or of the first data line (ASCII)
    binary_dtype: str | None  # numpy dtype of a 58b array; None for ASCII
    width: int  # ASCII field width (13 or 20)
    per_line: int  # ASCII values per line
    line_bytes: int | None  # ASCII length of every data line but the last, when they agree
    line_offsets: tuple[int, ...]  # ASCII byte offset of every _LINE_STRIDE-th data line


@dataclass(frozen=True)
class _Function:
    """What records 1-11 of a type-58 dataset say about its function."""

    name: str
    length: int
    rate_hz: float
    units: str | None
    ord_type: int


class Uff58Columns(OpenedColumns):
    """The type-58 functions of a universal file, one column per function (``id1``)."""

    format = 'UFF58'
    kind = 'UFF'

    def _open(self) -> None:
        path = self.path
        try:
            self._f: BinaryIO = path.open('rb')
        except OSError as err:
            msg = f'{path}: cannot read: {err.strerror or err}'
            raise FieldDataError(msg) from None
        try:
            found = _index(self._f, path)
        except (ValueError, IndexError, OverflowError, UnicodeDecodeError) as err:
            self._f.close()
            msg = f'{path}: cannot read the UFF file: a damaged dataset header ({printable(str(err), 120)})'
            raise FieldDataError(msg) from None
        except BaseException:
            self._f.close()
            raise
        if not found:
            self._f.close()
            msg = f'{path}: no type-58 (function) dataset in the universal file'
            raise FieldDataError(msg)
        self._sets = dict(zip(unique_names([d.name for d in found]), found, strict=True))
        self.columns = {n: Column(n, d.length, d.rate_hz, d.units) for n, d in self._sets.items()}

    def read(self, name: str, r0: int, r1: int) -> F64:
        """Rows ``r0:r1`` of a function, read from the file."""
        ds = self._sets[name]
        r0, r1 = max(0, r0), min(ds.length, r1)
        if r1 <= r0:
            return np.zeros(0)
        if ds.binary_dtype is not None:
            item = np.dtype(ds.binary_dtype).itemsize
            self._f.seek(ds.offset + r0 * item)
            raw = self._f.read((r1 - r0) * item)
            if len(raw) != (r1 - r0) * item:
                msg = f'{self.path}: dataset {printable(name)} is cut short (the file ends inside its data)'
                raise FieldDataError(msg)
            return np.frombuffer(raw, dtype=ds.binary_dtype).astype(np.float64)
        return self._read_ascii(ds, r0, r1)

    def _read_ascii(self, ds: _Dataset, r0: int, r1: int) -> F64:
        first, last = r0 // ds.per_line, (r1 - 1) // ds.per_line
        if ds.line_bytes is not None:
            self._f.seek(ds.offset + first * ds.line_bytes)
            skip = 0
        else:
            anchor = first // _LINE_STRIDE
            self._f.seek(ds.line_offsets[anchor])
            skip = first - anchor * _LINE_STRIDE
        for _ in range(skip):
            self._f.readline()
        full = ds.per_line * ds.width  # a writer may pad its lines to 80 columns
        text = b''.join(self._f.readline().rstrip(b'\r\n')[:full] for _ in range(last - first + 1)).rstrip()
        if b'D' in text or b'd' in text:  # Fortran double-precision exponents
            text = text.replace(b'D', b'E').replace(b'd', b'e')
        bad = (
            f'{self.path}: dataset {printable(ds.name)}: a data line that is not numbers near value {r0 + 1}'
        )
        if len(text) % ds.width:  # fields are right-aligned: only padding follows the last one
            raise FieldDataError(bad)
        try:
            values = np.frombuffer(text, dtype=f'S{ds.width}').astype(np.float64)
        except ValueError:
            raise FieldDataError(bad) from None
        start = r0 - first * ds.per_line
        out = values[start : start + (r1 - r0)]
        if out.size != r1 - r0:
            msg = f'{self.path}: dataset {printable(ds.name)} holds fewer values than its header says'
            raise FieldDataError(msg)
        return out

    def close(self) -> None:
        """Release the file."""
        self._f.close()


def _is_delimiter(line: bytes) -> bool:
    return line.strip() == b'-1'


def _index(f: BinaryIO, path: Path) -> list[_Dataset]:
    """One pass over the file: the type-58 datasets and where their values are."""
    found: list[_Dataset] = []
    while line := f.readline(_MAX_HEADER_LINE):
        if not _is_delimiter(line):
            continue  # blank lines or text between datasets
        head = f.readline(_MAX_HEADER_LINE)
        if not head or _is_delimiter(head):
            continue  # a trailing or doubled delimiter
        kind = int(head[:6])
        binary = head[6:7].lower() == b'b'
        if kind != 58:  # noqa: PLR2004
            _skip_dataset(f, path, kind, binary)
            continue
        found.append(_dataset_58(f, path, head, binary))
    return found


def _skip_dataset(f: BinaryIO, path: Path, kind: int, binary: bool) -> None:
    if binary:
        msg = f'{path}: a binary dataset of type {kind}: only type 58 is read in binary'
        raise FieldDataError(msg)
    while line := f.readline():
        if _is_delimiter(line):
            return


def _dataset_58(f: BinaryIO, path: Path, head: bytes, binary: bool) -> _Dataset:
    records = [f.readline(_MAX_HEADER_LINE) for _ in range(_HEADER_LINES)]
    if not records[-1]:
        msg = f'{path}: a type-58 dataset is cut short in its header'
        raise FieldDataError(msg)
    rec1, rec6, rec7, rec9 = records[0], records[5], records[6], records[8]
    name = _name(rec1, records[1], rec6)
    ord_type, n, spacing = int(rec7[0:10]), int(rec7[10:20]), int(rec7[20:30])
    dx = float(rec7[43:56].replace(b'D', b'E').replace(b'd', b'e'))
    where = f'{path}: dataset {printable(name)}'
    if ord_type in _COMPLEX:
        msg = f'{where} is complex (a spectrum or FRF?): a time recording is real'
        raise FieldDataError(msg)
    if ord_type not in {_REAL_SINGLE, _REAL_DOUBLE}:
        msg = f'{where}: ordinate data type {ord_type} (expected 2 or 4: real single or double)'
        raise FieldDataError(msg)
    if spacing != 1 or not (math.isfinite(dx) and dx > 0):
        msg = f'{where} is not evenly spaced in time (abscissa_spacing 0)'
        raise FieldDataError(msg)
    if n < 0:
        msg = f'{where}: {n} values'
        raise FieldDataError(msg)
    fn = _Function(name, n, 1.0 / dx, rec9[47:67].decode('utf-8', 'replace').strip() or None, ord_type)
    return _binary_58(f, path, head, fn) if binary else _ascii_58(f, path, fn)


def _name(rec1: bytes, rec2: bytes, rec6: bytes) -> str:
    """``id1``, else ``id2``, else ``node<rsp_node>:<rsp_dir>`` (as Testlab leaves ids 'NONE')."""
    for rec in (rec1, rec2):
        text = rec.decode('utf-8', 'replace').strip()
        if text and text.upper() != 'NONE':
            return text
    return f'node{int(rec6[41:51] or 0)}:{int(rec6[51:55] or 0)}'


def _binary_58(f: BinaryIO, path: Path, head: bytes, fn: _Function) -> _Dataset:
    # the 58b line: type, 'b', byte order (1 little, 2 big), floating point format (2 IEEE 754),
    # number of ASCII lines that follow (11), number of bytes after them
    order, fp_format, n_ascii, n_bytes = int(head[7:13]), int(head[13:19]), int(head[19:31]), int(head[31:43])
    n = fn.length
    where = f'{path}: dataset {printable(fn.name)}'
    if order not in {1, 2} or fp_format != 2 or n_ascii != _HEADER_LINES:  # noqa: PLR2004
        msg = f'{where}: a 58b header this reader does not know (byte order {order}, format {fp_format})'
        raise FieldDataError(msg)
    # pyuff writes doubles whatever record 7 says; the byte count tells what is there
    item = n_bytes // n if n else 8
    if item not in {4, 8} or item * n != n_bytes:
        msg = f'{where}: {n_bytes} data bytes do not hold {n} real values of 4 or 8 bytes'
        raise FieldDataError(msg)
    offset = f.tell()
    f.seek(n_bytes, 1)
    end = f.readline(_MAX_HEADER_LINE)
    if not _is_delimiter(end):
        msg = f'{where} is cut short or damaged (no -1 after its {n_bytes} data bytes)'
        raise FieldDataError(msg)
    dtype = ('<' if order == 1 else '>') + ('f4' if item == 4 else 'f8')  # noqa: PLR2004
    return _Dataset(fn.name, n, fn.rate_hz, fn.units, offset, dtype, 0, 0, None, ())


def _ascii_58(f: BinaryIO, path: Path, fn: _Function) -> _Dataset:
    name, n = fn.name, fn.length
    width, per_line = (13, 6) if fn.ord_type == _REAL_SINGLE else (20, 4)

    def dataset(line_bytes: int | None, marks: tuple[int, ...]) -> _Dataset:
        return _Dataset(name, n, fn.rate_hz, fn.units, offset, None, width, per_line, line_bytes, marks)

    lines = math.ceil(n / per_line)
    offset = f.tell()
    first = f.readline()
    if lines and not first.rstrip(b'\r\n'):
        msg = f'{path}: dataset {printable(name)} has no data lines'
        raise FieldDataError(msg)
    if lines == 0:
        end = first
    else:
        step = len(first)
        # the fast path: every line but the last of one length; check it where the last line is
        f.seek(offset + (lines - 1) * step - 1)
        at_line_start = f.read(1) == b'\n'
        last = f.readline()
        end = f.readline(_MAX_HEADER_LINE)
        if at_line_start and _is_delimiter(end) and last.strip() and not _is_delimiter(last):
            return dataset(step, ())
        f.seek(offset)
        end = b''
        marks: list[int] = []
        for k in range(lines):
            if k % _LINE_STRIDE == 0:
                marks.append(f.tell())
            line = f.readline()
            if not line or _is_delimiter(line):
                msg = f'{path}: dataset {printable(name)} has fewer data lines than its {n} values need'
                raise FieldDataError(msg)
        end = f.readline(_MAX_HEADER_LINE)
        if _is_delimiter(end):
            return dataset(None, tuple(marks))
    if not _is_delimiter(end):
        msg = f'{path}: dataset {printable(name)} has more data than its {n} values (or no -1 after it)'
        raise FieldDataError(msg)
    return dataset(None, (offset,))
