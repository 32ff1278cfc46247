"""CSV import: values, units, blocks, stamps and odometry against what was written."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from railtwin.bag import BagReader
from railtwin.fielddata import ImportOptions, import_table
from railtwin.fielddata.csv_table import CsvTable
from railtwin.layout import STANDARD_GRAVITY, load_layout

from .helpers import RATE, sine_columns, write_csv

LAYOUT = load_layout()
VALID = {c.number for c in LAYOUT.channels}


def _import(path: Path, out: Path, *, chunk_rows: int = 20_000, **options: object) -> dict:  # type: ignore[type-arg]
    table = CsvTable(path, VALID, chunk_rows=chunk_rows)
    return import_table(table, out, LAYOUT, ImportOptions(**options)).quality  # type: ignore[arg-type]


def _blocks(bag_path: Path) -> dict[str, list]:  # type: ignore[type-arg]
    out: dict[str, list] = {}  # type: ignore[type-arg]
    with BagReader(bag_path) as bag:
        for topic, block in bag.blocks():
            out.setdefault(topic, []).append(block)
    return out


def test_values_blocks_and_stamps_round_trip(tmp_path: Path) -> None:
    cols = sine_columns(1050, [1, 3, 31, 32, 33])
    write_csv(tmp_path / 'run.csv', cols)
    _import(tmp_path / 'run.csv', tmp_path / 'bag', chunk_rows=333, start_ns=10**18)
    blocks = _blocks(tmp_path / 'bag')
    assert set(blocks) == {'/measured/bogie1/axle1/accel', '/measured/floor/mid/accel'}
    axle = blocks['/measured/bogie1/axle1/accel']
    assert axle[0].channels == (1, 3)
    assert axle[0].unavailable_channels == (2,)
    assert [b.n_samples for b in axle] == [200] * 5 + [50]  # the last block carries the remainder
    assert [b.first_sample_index for b in axle] == [0, 200, 400, 600, 800, 1000]
    # stamp = start + time_s of the block's first row
    assert [b.stamp_ns for b in axle] == [
        10**18 + round(cols['time_s'][i] * 1e9) for i in range(0, 1050, 200)
    ]
    got = np.concatenate([b.column(3) for b in axle])
    np.testing.assert_array_equal(got, cols['ch03'].astype(np.float32))
    mid = np.concatenate([b.samples for b in blocks['/measured/floor/mid/accel']])
    np.testing.assert_array_equal(mid[:, 2], cols['ch33'].astype(np.float32))


@pytest.mark.parametrize(
    ('units', 'channel', 'raw', 'expected'),
    [
        # a [m/s^2] = U [V] * 1000 / S [mV/g] * g0; channel 3 has S = -20 mV/g, channel 33 S = -100 mV/g
        ('volts', 3, 0.02, 0.02 * 1000 / -20 * 9.80665),
        ('volts', 33, -0.05, -0.05 * 1000 / -100 * 9.80665),
        ('g', 33, 0.5, 0.5 * 9.80665),
        ('m/s2', 33, 0.5, 0.5),
    ],
)
def test_unit_conversion(tmp_path: Path, units: str, channel: int, raw: float, expected: float) -> None:
    n = 400
    write_csv(tmp_path / 'run.csv', {'time_s': np.arange(n) / RATE, f'ch{channel:02d}': np.full(n, raw)})
    _import(tmp_path / 'run.csv', tmp_path / 'bag', units=units)
    (blocks,) = _blocks(tmp_path / 'bag').values()
    np.testing.assert_allclose(blocks[0].column(channel), expected, rtol=1e-6)


def test_odometry_from_speed_integrates_distance(tmp_path: Path) -> None:
    n = 4001  # 2 s
    t = np.arange(n) / RATE
    speed_kmh = 36.0 + 18.0 * t  # 10 m/s + 5 m/s^2 * t
    write_csv(tmp_path / 'run.csv', {'time_s': t, 'speed_kmh': speed_kmh, 'ch33': np.zeros(n)})
    _import(tmp_path / 'run.csv', tmp_path / 'bag', chunk_rows=777)
    with BagReader(tmp_path / 'bag') as bag:
        odom = list(bag.odometry('/measured/odom'))
    assert len(odom) == 101  # every 40th row of 4001 rows: 50 Hz
    for o in odom:
        ts = o.stamp_ns / 1e9
        assert o.speed == pytest.approx(10 + 5 * ts, rel=1e-9)
        assert o.distance == pytest.approx(10 * ts + 2.5 * ts**2, abs=1e-6)  # exact for a linear speed


def test_odometry_from_distance_differentiates_speed(tmp_path: Path) -> None:
    n = 2000
    t = np.arange(n) / RATE
    write_csv(tmp_path / 'run.csv', {'time_s': t, 'distance_m': 7.0 * t, 'ch33': np.zeros(n)})
    _import(tmp_path / 'run.csv', tmp_path / 'bag')
    with BagReader(tmp_path / 'bag') as bag:
        odom = list(bag.odometry('/measured/odom'))
    assert [o.speed for o in odom[1:]] == pytest.approx([7.0] * (len(odom) - 1), rel=1e-6)


def test_quality_report_is_stored_with_the_bag(tmp_path: Path) -> None:
    write_csv(tmp_path / 'run.csv', sine_columns(2000, [33, 36, 39]))
    quality = _import(tmp_path / 'run.csv', tmp_path / 'bag')
    stored = json.loads((tmp_path / 'bag' / 'quality.json').read_text())
    with BagReader(tmp_path / 'bag') as bag:
        meta = json.loads(bag.custom_data['railtwin.quality'])
    assert stored['rows'] == meta['rows'] == quality['rows'] == 2000
    assert stored['flags'] == []
    assert stored['absent_channels'] == [c for c in range(1, 40) if c not in {33, 36, 39}]


def test_sqlite3_storage(tmp_path: Path) -> None:
    write_csv(tmp_path / 'run.csv', sine_columns(500, [33]))
    _import(tmp_path / 'run.csv', tmp_path / 'bag', storage='sqlite3')
    assert any(p.suffix == '.db3' for p in (tmp_path / 'bag').iterdir())
    assert sum(len(v) for v in _blocks(tmp_path / 'bag').values()) == 3


def test_semicolon_delimiter_and_ch1_names(tmp_path: Path) -> None:
    (tmp_path / 'run.csv').write_text('time_s;ch1;CH3\n0;1;2\n0.0005;3;4\n')
    _import(tmp_path / 'run.csv', tmp_path / 'bag')
    (blocks,) = _blocks(tmp_path / 'bag').values()
    np.testing.assert_array_equal(blocks[0].samples, [[1, 2], [3, 4]])
    assert STANDARD_GRAVITY == 9.80665


def test_crlf_bom_quoted_header_and_blank_lines(tmp_path: Path) -> None:
    (tmp_path / 'run.csv').write_bytes(b'\xef\xbb\xbf"time_s","ch01"\r\n0,1.5\r\n\r\n0.0005,-2\r\n')
    _import(tmp_path / 'run.csv', tmp_path / 'bag')
    (blocks,) = _blocks(tmp_path / 'bag').values()
    np.testing.assert_array_equal(blocks[0].samples[:, 0], [1.5, -2.0])
