"""Sperling indices of the floor by speed band, on SYNTHETIC signals with hand-computed answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from railtwin.analysis.engine import Analyzer
from railtwin.analysis.results import ride_table
from railtwin.analysis.ride import RideIndex
from railtwin.analysis.speed import SpeedTrack
from railtwin.blocks import NS_PER_S, AccelBlock
from railtwin.odometry import OdomSample

FS = 500.0
BLOCK = 50
CHANNELS = (31, 32, 33)
AXES = ('x', 'y', 'z')


def _weight_lateral(f: float) -> float:
    """Sperling's lateral weighting, written out again from its formula (seed 003 eq. 5)."""
    return 0.737 * math.sqrt(
        (1.911 * f**2 + (0.25 * f**2) ** 2) / ((1 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2)
    )


def _hand_wz(amplitude_mps2: float, f: float, lateral: bool) -> float:
    """One line: ``Wz = (a^3 B^3)^(1/10)`` with a in cm/s^2 (peak)."""
    b = _weight_lateral(f) if lateral else _weight_lateral(f) / 1.25
    return float((amplitude_mps2 * 100.0 * b) ** 0.3)


def _blocks(duration_s: float, amplitude: tuple[float, float, float], f: float = 2.0, start_s: float = 0.0):  # type: ignore[no-untyped-def]
    """SYNTHETIC floor/mid blocks: a sine of the given peak amplitude per axis (x, y, z)."""
    t = start_s + np.arange(round(duration_s * FS)) / FS
    x = np.sin(2 * np.pi * f * t)[:, None] * np.asarray(amplitude)[None, :]
    first = round(start_s * FS)
    for a in range(0, t.size, BLOCK):
        yield AccelBlock(
            round(t[a] * NS_PER_S),
            'floor/mid',
            FS,
            first + a,
            CHANNELS,
            AXES,  # type: ignore[arg-type]
            x[a : a + BLOCK].astype(np.float32),
        )


def _track(speeds: list[tuple[float, float]], duration_s: float) -> SpeedTrack:
    """Odometry at 50 Hz: (from time s, speed m/s) steps."""
    track = SpeedTrack()
    d = 0.0
    for k in range(round(duration_s * 50) + 1):
        t = k / 50
        v = next(v for t0, v in reversed(speeds) if t >= t0)
        track.feed(OdomSample(round(t * NS_PER_S), d, v))
        d += v / 50
    return track


def test_a_vertical_and_a_lateral_line_give_the_hand_computed_indices() -> None:
    ride = RideIndex(speed_band=5 / 3.6)
    track = _track([(0.0, 10.0)], 20.0)
    for block in _blocks(20.0, (1.0, 0.5, 1.0)):
        ride.push('measured', block, track)
    rows = {r.axis: r for r in ride.rows()}
    assert set(rows) == {'y', 'z'}  # x has no Sperling weighting
    assert rows['z'].records == 4
    assert rows['z'].mean == pytest.approx(_hand_wz(1.0, 2.0, lateral=False), rel=0.01)
    assert rows['y'].mean == pytest.approx(_hand_wz(0.5, 2.0, lateral=True), rel=0.01)
    assert rows['z'].direction == 'vertical'
    assert rows['y'].direction == 'lateral'
    band = 5 / 3.6  # centred on the multiples of 5 km/h, as the comparison's bands
    assert rows['z'].speed_low == pytest.approx((round(10.0 / band) - 0.5) * band)
    assert rows['z'].speed_high == pytest.approx((round(10.0 / band) + 0.5) * band)


def test_records_are_filed_by_their_mean_speed() -> None:
    ride = RideIndex(speed_band=5 / 3.6)
    track = _track([(0.0, 10.0), (10.0, 20.0)], 20.0)
    amplitude = np.ones(3)
    for block in _blocks(20.0, tuple(amplitude)):  # type: ignore[arg-type]
        ride.push('sim', block, track)
    z = [r for r in ride.rows() if r.axis == 'z']
    assert [r.records for r in z] == [2, 2]
    assert z[0].speed_low < 10.0 <= z[0].speed_high
    assert z[1].speed_low < 20.0 <= z[1].speed_high


def test_a_gap_or_a_nan_drops_the_record_it_falls_in() -> None:
    ride = RideIndex(speed_band=5 / 3.6)
    track = _track([(0.0, 10.0)], 40.0)
    for block in _blocks(7.5, (0.0, 0.0, 1.0)):  # one record, and half of one
        ride.push('measured', block, track)
    for block in _blocks(10.0, (0.0, 0.0, 1.0), start_s=10.0):  # after a 2.5 s gap: two records
        ride.push('measured', block, track)
    spoiled = list(_blocks(5.0, (0.0, 0.0, 1.0), start_s=20.0))
    spoiled[3].samples[7, 2] = np.nan
    for block in spoiled:  # one record with a NaN: no index
        ride.push('measured', block, track)
    (z,) = [r for r in ride.rows() if r.axis == 'z']
    assert z.records == 3


def test_without_odometry_the_record_has_no_speed() -> None:
    ride = RideIndex(speed_band=5 / 3.6)
    for block in _blocks(5.0, (0.0, 0.0, 1.0)):
        ride.push('measured', block, SpeedTrack())
    (row,) = [r for r in ride.rows() if r.axis == 'z']
    assert math.isnan(row.speed_low)
    assert ride_table([row]).text_rows()[0][3] == 'no odometry'


def test_the_engine_files_floor_records_and_the_table_puts_measured_beside_twin() -> None:
    an = Analyzer()
    for t in np.arange(0.0, 10.02, 0.02):
        for source in ('measured', 'sim'):
            an.feed_odom(source, OdomSample(round(t * NS_PER_S), 10.0 * t, 10.0))
    for source, gain in (('measured', 1.0), ('sim', 6.0)):
        for block in _blocks(10.0, (0.0, 0.5 * gain, gain)):
            an.feed_block(source, block)
    table = ride_table(an.ride.rows())
    rows = {(r.values['axis']): r for r in table.rows}
    z = rows['z'].values
    assert z['records'] == '2/2'
    assert z['measured_mean'] == pytest.approx(_hand_wz(1.0, 2.0, lateral=False), rel=0.01)
    assert z['twin_mean'] == pytest.approx(_hand_wz(6.0, 2.0, lateral=False), rel=0.01)
    assert rows['z'].tone == ('bad' if _hand_wz(6.0, 2.0, lateral=False) >= 3.5 else '')
    assert an.ride.last[('sim', 'floor/mid', 'y')] == pytest.approx(
        _hand_wz(3.0, 2.0, lateral=True), rel=0.01
    )
