"""Streaming: memory stays bounded by the chunk size, not by the length of the run."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import scipy.io
from railtwin.fielddata import ImportOptions, import_table
from railtwin.fielddata.csv_table import CsvTable
from railtwin.fielddata.mat_table import MatTable
from railtwin.layout import load_layout

from .helpers import write_csv

LAYOUT = load_layout()
VALID = {c.number for c in LAYOUT.channels}


def _peak(table: object, out: Path) -> int:
    tracemalloc.start()
    try:
        import_table(table, out, LAYOUT, ImportOptions())  # type: ignore[arg-type]
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_mat_import_memory_is_bounded(tmp_path: Path) -> None:
    n = 120_000  # 60 s of 39 channels: 37 MB of doubles (synthetic noise)
    data = np.random.default_rng(0).standard_normal((n, 39))
    scipy.io.savemat(
        tmp_path / 'run.mat', {'time_s': np.arange(n) / 2000.0, 'data': data, 'channels': np.arange(1, 40)}
    )
    del data
    size = (tmp_path / 'run.mat').stat().st_size
    with MatTable(tmp_path / 'run.mat', VALID, chunk_rows=5000) as table:
        peak = _peak(table, tmp_path / 'bag')
    assert peak < size / 4, f'peak {peak / 1e6:.1f} MB for a {size / 1e6:.1f} MB file'


def _csv_peak(tmp_path: Path, n: int) -> int:
    cols = {'time_s': np.arange(n) / 2000.0} | {
        f'ch{c:02d}': np.random.default_rng(c).standard_normal(n) for c in range(1, 40)
    }
    path = write_csv(tmp_path / f'run{n}.csv', cols, fmt='%.6g')
    del cols
    return _peak(CsvTable(path, VALID, chunk_rows=2000), tmp_path / f'bag{n}')


def test_csv_import_memory_does_not_grow_with_the_run(tmp_path: Path) -> None:
    # The fixed part (a 1 MiB bag chunk being compressed, one 2000-row chunk) dominates;
    # three times the rows must not need noticeably more memory.
    short, long = _csv_peak(tmp_path, 15_000), _csv_peak(tmp_path, 45_000)
    assert long < 1.3 * short, f'peak {short / 1e6:.1f} MB -> {long / 1e6:.1f} MB'
