"""Choosing the reader of a field-data file by its content (and name)."""

from __future__ import annotations

from contextlib import AbstractContextManager, nullcontext
from pathlib import Path

from railtwin.fielddata.csv_table import CsvTable
from railtwin.fielddata.errors import FieldDataError
from railtwin.fielddata.mat_table import MatTable
from railtwin.fielddata.matv5 import HDF5_MAGIC
from railtwin.fielddata.table import Table
from railtwin.layout import Layout

Kind = str


def detect_kind(path: Path) -> Kind:
    """``csv``, ``mat`` or ``bag`` (a rosbag2 folder).

    Raises:
        FieldDataError: Missing file.
    """
    if path.is_dir():
        return 'bag'
    if not path.exists():
        msg = f'{path}: no such file'
        raise FieldDataError(msg)
    with path.open('rb') as f:
        head = f.read(8)
    if head.startswith((b'MATLAB', HDF5_MAGIC)) or path.suffix.lower() == '.mat':
        return 'mat'
    return 'csv'


def open_table(path: Path | str, layout: Layout) -> AbstractContextManager[Table]:
    """A CSV or MAT table as a context manager.

    Raises:
        FieldDataError: The file cannot be read as a table.
    """
    path = Path(path)
    valid = {c.number for c in layout.channels}
    kind = detect_kind(path)
    if kind == 'mat':
        return MatTable(path, valid)
    if kind == 'csv':
        return nullcontext(CsvTable(path, valid))
    msg = f'{path}: is a folder; a bag of sensor_msgs/Imu needs --map TOPIC=LOCATION'
    raise FieldDataError(msg)
