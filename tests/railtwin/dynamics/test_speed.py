"""Speed profiles and the speed-profile CSV."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from railtwin.dynamics import ConstantSpeed, RampSpeed, StepSpeed, load_speed_profile
from railtwin.errors import RailtwinError


def test_profiles_clamp_and_interpolate() -> None:
    t = np.array([-1.0, 0.0, 1.0, 2.0, 5.0])
    np.testing.assert_allclose(ConstantSpeed(3.0).speed_at(t), 3.0)
    np.testing.assert_allclose(RampSpeed(0.0, 4.0, 0.0, 2.0).speed_at(t), [0, 0, 2, 4, 4])
    steps = StepSpeed(np.array([0.0, 1.0, 2.0]), np.array([1.0, 5.0, 2.0]))
    np.testing.assert_allclose(steps.speed_at(t), [1, 1, 5, 2, 2])


def test_csv_profile_is_read_in_kmh(tmp_path: Path) -> None:
    path = tmp_path / 'v.csv'
    path.write_text('# recorded\ntime_s,speed_kmh\n0,0\n10,36\n20,36\n', encoding='utf-8')
    profile = load_speed_profile(path)
    assert profile.duration == 20.0
    np.testing.assert_allclose(profile.speed_at(np.array([5.0, 15.0])), [5.0, 10.0])


@pytest.mark.parametrize(
    ('text', 'message'),
    [
        ('time,speed_kmh\n0,1\n1,2\n', 'header lacks column time_s'),
        ('time_s,speed_kmh\n0,1\n0,2\n', r'v.csv:3: time 0 s does not increase'),
        ('time_s,speed_kmh\n0,1\n1,-2\n', r'v.csv:3: speed -2 km/h at 1 s is not a finite speed >= 0'),
        ('time_s,speed_kmh\n0,1\n', 'at least two rows'),
        ('', 'speed profile is empty'),
    ],
)
def test_bad_profiles_are_refused_with_file_and_line(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / 'v.csv'
    path.write_text(text, encoding='utf-8')
    with pytest.raises(RailtwinError, match=message):
        load_speed_profile(path)


def test_missing_profile_file(tmp_path: Path) -> None:
    with pytest.raises(RailtwinError, match='cannot read speed profile'):
        load_speed_profile(tmp_path / 'none.csv')
