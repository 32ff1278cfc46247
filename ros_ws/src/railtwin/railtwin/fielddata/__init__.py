"""Field data into bags: CSV, MATLAB .mat and IMU bags; the data-quality report."""

from __future__ import annotations

from railtwin.fielddata.errors import FieldDataError
from railtwin.fielddata.importer import ImportOptions, ImportResult, import_table
from railtwin.fielddata.quality import QualityCheck
from railtwin.fielddata.sources import open_table
from railtwin.fielddata.table import UNITS, RowChunk, Table, Units

__all__ = [
    'UNITS',
    'FieldDataError',
    'ImportOptions',
    'ImportResult',
    'QualityCheck',
    'RowChunk',
    'Table',
    'Units',
    'import_table',
    'open_table',
]
