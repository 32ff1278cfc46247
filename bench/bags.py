"""Bag throughput: import and recorder against rosbags' raw writing of the same blocks.

Import from CSV and from arrays, and the recorder's write rate, each against rosbags' and
the mcap package's raw writers in the same run.

All data here is SYNTHETIC (noise), 39 channels at 2 kHz in blocks of 200 samples. Not a
test; ``bench/run.py`` calls :func:`run_bag_benchmark`.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from railtwin.bag.cdr_block import encode_block
from railtwin.bag.recorder import Recorder
from railtwin.bag.typestore import typestore
from railtwin.bag.writer import BagWriter
from railtwin.blocks import AccelBlock
from railtwin.fielddata.array_table import ArrayTable
from railtwin.fielddata.csv_table import CsvTable
from railtwin.fielddata.importer import ImportOptions, import_table, streams_of
from railtwin.layout import load_layout
from railtwin.topics import ACCEL_BLOCK_TYPE
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer

RATE = 2000.0
BLOCK = 200
SECONDS = 30.0
CHANNELS = 39


def _synthetic(seconds: float) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    n = round(seconds * RATE)
    rng = np.random.default_rng(1)
    t = np.arange(n) / RATE
    values = np.round(rng.standard_normal((n, CHANNELS)) / 2**-10) * 2**-10  # 16-bit-like steps
    return t, values


def _blocks(t: npt.NDArray[np.float64], values: npt.NDArray[np.float64]) -> list[tuple[str, int, bytes]]:
    """The (topic, stamp, CDR) the importer would write, serialized up front."""
    layout = load_layout()
    out = []
    for start in range(0, t.size, BLOCK):
        stamp = round(t[start] * 1e9)
        for s in streams_of(layout, tuple(range(1, CHANNELS + 1))):
            block = AccelBlock(
                stamp, s.location, RATE, start, s.channels, s.axes,
                values[start : start + BLOCK, list(s.columns)].astype(np.float32),
            )  # fmt: skip
            out.append((s.topic, stamp, encode_block(block)))
    return out


def _rosbags_raw(path: Path, blocks: list[tuple[str, int, bytes]]) -> float:
    started = time.perf_counter()
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    writer.open()
    conns: dict[str, Any] = {}
    for topic, stamp, data in blocks:
        if topic not in conns:
            conns[topic] = writer.add_connection(topic, ACCEL_BLOCK_TYPE, typestore=typestore())
        writer.write(conns[topic], stamp, data)
    writer.close()
    return time.perf_counter() - started


def _raw_write(sink: type[BagWriter | Recorder], path: Path, blocks: list[tuple[str, int, bytes]]) -> float:
    """Wall time of writing the CDR blocks through the MCAP writer or the recorder."""
    started = time.perf_counter()
    with sink(path) as writer:
        for topic, stamp, data in blocks:
            writer.write(topic, ACCEL_BLOCK_TYPE, stamp, data)
    return time.perf_counter() - started


def _rates(seconds: float, wall: float, messages: int) -> dict[str, float]:
    samples = seconds * RATE * CHANNELS
    return {
        'wall_s': round(wall, 3),
        'samples_per_s': round(samples / wall),
        'x_real_time': round(seconds / wall, 1),
        'messages_per_s': round(messages / wall),
    }


def run_bag_benchmark(seconds: float = SECONDS) -> dict[str, Any]:
    """Import, raw-writer and recorder throughput for ``seconds`` of 39 channels at 2 kHz."""
    layout = load_layout()
    valid = {c.number for c in layout.channels}
    t, values = _synthetic(seconds)
    blocks = _blocks(t, values)
    tmp = Path(tempfile.mkdtemp(prefix='railtwin-bench-'))
    try:
        csv = tmp / 'run.csv'
        header = ','.join(['time_s'] + [f'ch{c:02d}' for c in range(1, CHANNELS + 1)])
        np.savetxt(csv, np.column_stack([t, values]), delimiter=',', header=header, comments='', fmt='%.6g')
        started = time.perf_counter()
        import_table(CsvTable(csv, valid), tmp / 'csv_bag', layout, ImportOptions())
        csv_wall = time.perf_counter() - started
        table = ArrayTable('synthetic', t, values, tuple(range(1, CHANNELS + 1)))
        started = time.perf_counter()
        import_table(table, tmp / 'array_bag', layout, ImportOptions())
        array_wall = time.perf_counter() - started
        raw_wall = _rosbags_raw(tmp / 'raw_rosbags', blocks)
        mcap_wall = _raw_write(BagWriter, tmp / 'raw_mcap', blocks)
        rec_wall = _raw_write(Recorder, tmp / 'recorder', blocks)
        n = len(blocks)
        return {
            'data': f'SYNTHETIC noise, {seconds:g} s, {CHANNELS} channels at {RATE:g} Hz, blocks of {BLOCK}',
            'csv_mb': round(csv.stat().st_size / 1e6, 1),
            'import_csv': _rates(seconds, csv_wall, n),
            'import_arrays': _rates(seconds, array_wall, n),
            'limit_rosbags_raw_write': _rates(seconds, raw_wall, n),
            'mcap_package_raw_write': _rates(seconds, mcap_wall, n),
            'recorder_write': _rates(seconds, rec_wall, n),
            'import_arrays_vs_limit': round(raw_wall / array_wall, 3),
            'recorder_vs_limit': round(raw_wall / rec_wall, 3),
        }
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == '__main__':
    import json

    print(json.dumps(run_bag_benchmark(), indent=2))
