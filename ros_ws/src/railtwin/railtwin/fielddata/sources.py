"""Choosing the reader of a field-data file by its content (and name)."""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Literal

from railtwin.fielddata.channel_map import ChannelMap
from railtwin.fielddata.columns import ColumnFile, ColumnTable
from railtwin.fielddata.csv_table import CsvTable
from railtwin.fielddata.errors import FieldDataError
from railtwin.fielddata.mat_table import Mat5Columns, MatTable
from railtwin.fielddata.matv5 import HDF5_MAGIC
from railtwin.fielddata.table import Table
from railtwin.layout import Layout

Kind = Literal['csv', 'mat', 'mat73', 'tdms', 'mdf', 'uff', 'bag', 'mcap', 'ros1']
#: What each kind is, for messages and ``--inspect``.
KIND_NAMES: dict[str, str] = {
    'csv': 'CSV text',
    'mat': 'MATLAB v5/v7',
    'mat73': 'MATLAB v7.3 (HDF5)',
    'tdms': 'NI TDMS',
    'mdf': 'ASAM MDF',
    'uff': 'universal file (UFF58)',
    'bag': 'rosbag2 bag folder',
    'mcap': 'MCAP file',
    'ros1': 'ROS 1 bag',
}
MCAP_MAGIC = b'\x89MCAP0\r\n'
ROS1_MAGIC = b'#ROSBAG V2.0'
_HEAD = 1024


def detect_kind(path: Path) -> Kind:  # noqa: PLR0911  # one return per kind
    """The kind of a file (by its first bytes; the suffix only where content cannot tell).

    Raises:
        FieldDataError: Missing file.
    """
    if path.is_dir():
        return 'bag'
    if not path.exists():
        msg = f'{path}: no such file'
        raise FieldDataError(msg)
    with path.open('rb') as f:
        head = f.read(_HEAD)
    if head.startswith(MCAP_MAGIC):
        return 'mcap'
    if head.startswith(ROS1_MAGIC):
        return 'ros1'
    if head.startswith(b'TDSm'):
        return 'tdms'
    if head.startswith(b'MDF '):
        return 'mdf'
    if head.startswith((b'MATLAB 7.3', HDF5_MAGIC)) or head[512:520] == HDF5_MAGIC:
        return 'mat73'
    if head.startswith(b'MATLAB') or path.suffix.lower() == '.mat':
        return 'mat'
    first = next((ln.strip() for ln in head.splitlines() if ln.strip()), b'')
    if first == b'-1' or path.suffix.lower() in {'.uff', '.unv'}:
        return 'uff'
    return 'csv'


def open_columns(path: Path, kind: Kind) -> ColumnFile:
    """The column file of a column-oriented kind."""
    from railtwin.fielddata import formats  # noqa: PLC0415  # the format libraries load only here
    from railtwin.fielddata.uff58 import Uff58Columns  # noqa: PLC0415

    opener: dict[str, Callable[[Path], ColumnFile]] = {
        'mat73': formats.Mat73Columns,
        'tdms': formats.TdmsColumns,
        'mdf': formats.MdfColumns,
        'uff': Uff58Columns,
        'mat': Mat5Columns,
    }
    make = opener.get(kind)
    if make is None:
        msg = f'{path}: a {KIND_NAMES[kind]} holds no columns'
        raise FieldDataError(msg)
    return make(path)


def open_table(
    path: Path | str,
    layout: Layout,
    *,
    cmap: ChannelMap | None = None,
    units: str = 'm/s2',
    rate_hint: float | None = None,
) -> AbstractContextManager[Table]:
    """A table of any supported file as a context manager.

    Args:
        path: The file.
        layout: The sensor layout.
        cmap: A channel map; None: the bundled names (``time_s``, ``chNN``, ...).
        units: ``--units``, for the channels the map gives no units for.
        rate_hint: ``--rate``, for a tacho in a file without time.

    Raises:
        FieldDataError: The file cannot be read as a table.
    """
    path = Path(path)
    valid = {c.number for c in layout.channels}
    kind = detect_kind(path)
    if kind == 'csv':
        return CsvTable(path, valid, cmap=cmap, layout=layout, units=units)
    if kind == 'mat' and cmap is None:
        return MatTable(path, valid)
    if kind in {'bag', 'mcap', 'ros1'}:
        msg = f'{path}: is a {KIND_NAMES[kind]}; a bag of sensor_msgs/Imu needs --map TOPIC=LOCATION'
        raise FieldDataError(msg)
    return ColumnTable(open_columns(path, kind), layout, cmap, units, rate_hint=rate_hint)
