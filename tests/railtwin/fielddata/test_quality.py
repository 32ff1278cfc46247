"""Each quality check fires on a synthetic signal built to have that defect, and not without it."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pytest
from railtwin.fielddata.quality import QualityCheck
from railtwin.layout import STANDARD_GRAVITY, load_layout

LAYOUT = load_layout()
RATE = 2000.0
N = 20_000
T = np.arange(N) / RATE
RNG = np.random.default_rng(3)
# synthetic car-body bounce seen by all three floor sensors, plus independent noise
BOUNCE = 0.5 * np.sin(2 * np.pi * 1.7 * T)


def _floor_z(noise: float = 0.1) -> npt.NDArray[np.float64]:
    return np.column_stack([BOUNCE + noise * RNG.standard_normal(N) for _ in range(3)])


def _report(values: npt.NDArray[np.float64], t: npt.NDArray[np.float64] = T, *, chunks: int = 7) -> dict:  # type: ignore[type-arg]
    check = QualityCheck('synthetic', LAYOUT, (33, 36, 39), 'm/s2', RATE)
    for idx in np.array_split(np.arange(len(t)), chunks):
        check.add(int(idx[0]), t[idx], values[idx])
    return check.report()


def _checks(report: dict) -> set[tuple[str, object]]:  # type: ignore[type-arg]
    return {(f['check'], f.get('channel')) for f in report['flags']}


def test_clean_signal_has_no_flags() -> None:
    report = _report(_floor_z())
    assert report['flags'] == []
    assert report['measured_rate_hz'] == pytest.approx(RATE)
    assert report['channels'][0]['std'] == pytest.approx(np.std(BOUNCE), rel=0.1)


def test_time_defects() -> None:
    t = T.copy()
    t[5000:] += 0.01  # a 10 ms gap
    t[9000] = t[8999]  # a duplicate
    t[12000] = t[11998]  # steps backwards after
    t[15000] = np.nan
    checks = {c for c, _ in _checks(_report(_floor_z(), t))}
    assert {'time_gap', 'time_duplicate', 'time_backwards', 'time_nan'} <= checks


def test_sample_rate_mismatch() -> None:
    checks = _checks(_report(_floor_z(), np.arange(N) / 1000.0))
    assert ('sample_rate', None) in checks


def test_nan_dead_and_clipping() -> None:
    v = _floor_z()
    v[100:110, 0] = np.nan
    v[:, 1] = 0.25
    clipped = np.clip(v[:, 2], -10, 0.4)  # a flat top every bounce period
    v[:, 2] = clipped
    checks = _checks(_report(v))
    assert ('non_finite', 33) in checks
    assert ('dead', 36) in checks
    assert ('clipping', 39) in checks
    assert ('clipping', 33) not in checks


def test_dc_offset_gravity_polarity_and_units() -> None:
    v = _floor_z()
    v[:, 0] += STANDARD_GRAVITY  # DC-coupled z-up: +g is expected, not flagged
    v[:, 1] -= STANDARD_GRAVITY  # -g: mounted upside down
    v[:, 2] += 2.0  # offset
    checks = _checks(_report(v))
    assert not any(ch == 33 for _, ch in checks)
    assert ('polarity', 36) in checks
    assert ('dc_offset', 39) in checks


def test_values_in_g_and_in_volts_are_suspected() -> None:
    v = _floor_z()
    v[:, 0] = v[:, 0] / STANDARD_GRAVITY + 1.0  # g with gravity, read as m/s^2
    v[:, 1] = v[:, 1] * 0.1 / STANDARD_GRAVITY * 0.01  # tiny: volts of a 100 mV/g sensor, attenuated
    checks = _checks(_report(v))
    assert ('units', 33) in checks
    assert ('units', 36) in checks


def test_reversed_channel_among_neighbours() -> None:
    v = _floor_z(noise=0.05)
    v[:, 1] = -v[:, 1]
    checks = _checks(_report(v))
    assert ('polarity', 36) in checks
    assert ('polarity', 33) not in checks
    assert ('polarity', 39) not in checks
