"""Dynamics subcommands: presets, params, modes, sweep, simulate (JSON and errors)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from railtwin.bag import BagReader
from railtwin.cli.main import main
from railtwin.units import kmh_to_mps

from tests.railtwin.dynamics.hand import R_ROLL, sperling_vertical_weight, two_dof_floor_rms


def _json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict[str, Any]:
    assert main(argv) == 0
    data: dict[str, Any] = json.loads(capsys.readouterr().out)
    return data


def test_presets_json(capsys: pytest.CaptureFixture[str]) -> None:
    data = _json(capsys, ['presets', '--json'])
    names = [p['name'] for p in data['presets']]
    assert names == [
        'high_speed_slab_track',
        'micro_suspended_monorail',
        'straddle_monorail',
        'suspended_monorail',
    ]


def test_params_marks_overrides(capsys: pytest.CaptureFixture[str]) -> None:
    data = _json(capsys, ['params', 'suspended_monorail', '--set', 'secondary.stiffness=0.3e6', '--json'])
    params = {p['key']: p for p in data['parameters']}
    assert params['secondary.stiffness']['value'] == 0.3e6
    assert params['secondary.stiffness']['overridden'] is True
    assert params['secondary.stiffness']['default'] == 1.0e6
    assert params['carbody.mass']['unit'] == 'kg'
    assert data['derived']['rolling_radius_m'] == pytest.approx(0.2635, abs=1e-4)


def test_bad_override_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['params', 'suspended_monorail', '--set', 'carbody.mass=-1']) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1
    assert 'carbody.mass: -1 must be > 0 kg' in err
    assert 'Traceback' not in err


def test_modes_json_has_the_vocabulary(capsys: pytest.CaptureFixture[str]) -> None:
    data = _json(capsys, ['modes', 'high_speed_slab_track', '--json'])
    kinds = {m['kind'] for m in data['modes']}
    assert {'carbody_bounce', 'bogie_bounce', 'p2'} <= kinds


def test_sweep_json_rows(capsys: pytest.CaptureFixture[str]) -> None:
    data = _json(capsys, ['sweep', 'suspended_monorail', '--speeds', '10:30:2.5', '--json'])
    rows = data['rows']
    assert [r['speed_kmh'] for r in rows] == pytest.approx([10, 12.5, 15, 17.5, 20, 22.5, 25, 27.5, 30])
    for r in rows:
        kmh = r['speed_kmh']
        f = kmh / 3.6 / (2 * math.pi * R_ROLL)  # order-1 passing frequency, by hand
        assert r['excitation_hz'] == pytest.approx(f, rel=1e-9)
        assert r['dominant_hz'] == pytest.approx(f, rel=1e-9)  # one line: the eccentricity
        assert r['rms_mps2'] == pytest.approx(two_dof_floor_rms(1.0e6, [kmh])[0], rel=1e-6)
        assert r['peak_mps2'] == pytest.approx(math.sqrt(2) * r['rms_mps2'], rel=1e-6)  # a sine
        # Sperling of one line: (a[cm/s^2] B_v(f))^0.3, a the amplitude (GB 5599).
        expected = (100 * r['peak_mps2'] * sperling_vertical_weight(f)) ** 0.3
        assert r['sperling_wz'] == pytest.approx(expected, rel=1e-3)


def test_sweep_refuses_bad_speeds_and_unmodelled_channels(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(['sweep', 'suspended_monorail', '--speeds', '10:5:1']) == 2
    assert 'need 0 < START <= STOP' in capsys.readouterr().err
    assert main(['sweep', 'high_speed_slab_track', '--speeds', '10:20:5', '--axis', 'y']) == 2
    assert 'does not predict floor/mid y' in capsys.readouterr().err
    assert main(['sweep', 'suspended_monorail', '--speeds', '10:20:5', '--axis', 'x']) == 2
    assert 'does not predict floor/mid x' in capsys.readouterr().err


def test_simulate_writes_13_topics_and_odometry(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / 'sim'
    summary = _json(
        capsys,
        [
            'simulate',
            'suspended_monorail',
            '--speed-kmh',
            '20',
            '--duration',
            '1.5',
            '--out',
            str(out),
            '--json',
        ],
    )
    assert summary['samples'] == 3000
    assert summary['lift_off'] is False
    assert 0 < summary['min_wheel_load_n'] < (7500 + 2000) * 9.80665 / 8
    with BagReader(out) as bag:
        topics = bag.topics
        accel = sorted(t for t in topics if t.endswith('/accel'))
        assert len(accel) == 13
        assert '/sim/odom' in topics
        blocks = [b for _, b in bag.blocks(['/sim/floor/mid/accel'])]
        odom = list(bag.odometry('/sim/odom'))
        meta = json.loads(bag.custom_data['railtwin.simulation'])
    assert [b.first_sample_index for b in blocks] == list(range(0, 3000, 200))
    assert blocks[0].channels == (32, 33)  # lateral and vertical; no longitudinal DOF
    assert blocks[0].unavailable_channels == (31,)
    assert len(odom) == 75
    assert odom[-1].speed == pytest.approx(kmh_to_mps(20))
    assert meta['synthetic'] is True
    samples = np.concatenate([b.samples for b in blocks])
    assert np.sqrt(np.mean(samples[:, 1] ** 2)) > 0.1
    assert np.max(np.abs(samples[:, 0])) < 1e-6  # in-phase wheels: the lateral plane at rest


def test_simulate_with_a_speed_profile(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    profile = tmp_path / 'speed.csv'
    profile.write_text('time_s,speed_kmh\n0,0\n1,36\n', encoding='utf-8')
    out = tmp_path / 'ramp'
    summary = _json(
        capsys,
        ['simulate', 'suspended_monorail', '--speed-profile', str(profile), '--out', str(out), '--json'],
    )
    assert summary['samples'] == 2000
    assert summary['distance_m'] == pytest.approx(5.0, rel=1e-3)


def test_simulate_refuses_a_broken_profile(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    profile = tmp_path / 'speed.csv'
    profile.write_text('time_s,speed_kmh\n0,0\n1,fast\n', encoding='utf-8')
    out = tmp_path / 'never'
    assert main(['simulate', 'suspended_monorail', '--speed-profile', str(profile), '--out', str(out)]) == 2
    assert 'speed.csv:3: time_s and speed_kmh must be numbers' in capsys.readouterr().err
    assert not out.exists()


def test_simulate_a_nonlinear_preset_reports_lift_off_and_lateral_ride(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The micro-suspended monorail through its R 12 m curve at 15 km/h: the outer wheels lift."""
    out = tmp_path / 'sim'
    argv = ['simulate', 'micro_suspended_monorail', '--set', 'route.start=0.5', '--speed-kmh', '15']
    summary = _json(capsys, [*argv, '--duration', '12', '--out', str(out), '--json'])
    assert summary['engine'] == 'nonlinear'
    assert summary['lift_off'] is True
    assert summary['min_wheel_load_n'] == 0.0  # modelled, not a linear model's negative load
    ride = summary['sperling_wz']
    assert isinstance(ride, dict)
    assert ride['floor/mid y']['windows'] == 1  # lateral floor channel: lateral weighting
    assert ride['floor/mid y']['max'] > 1.0
    events = summary['contact_events']
    assert isinstance(events, dict)
    assert events['lift_off'] >= 2  # the left wheels of the front bogie, at least
    first_lift = next(e for e in events['first'] if e['kind'] == 'lift_off')
    assert first_lift['element'].endswith('L')  # right curve: the outer, left side
    with BagReader(out) as bag:
        blocks = [b for _, b in bag.blocks(['/sim/floor/mid/accel'])]
    assert blocks[0].channels == (32, 33)
    assert blocks[0].unavailable_channels == (31,)


def test_simulate_follows_a_route_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A route file with the preset's R 12 m curve turned to the left: the
    outer wheels are now the right ones."""
    route = tmp_path / 'route.csv'
    route.write_text(
        'distance_m,curvature_per_m,cant_rad\n0,0,0\n1,0,0\n4,0.0833333,0\n16,0.0833333,0\n19,0,0\n',
        encoding='utf-8',
    )
    argv = ['simulate', 'micro_suspended_monorail', '--speed-kmh', '15', '--duration', '6']
    summary = _json(capsys, [*argv, '--route', str(route), '--out', str(tmp_path / 'sim'), '--json'])
    assert summary['route'] == str(route)
    events = summary['contact_events']
    assert isinstance(events, dict)
    lifts = [e for e in events['first'] if e['kind'] == 'lift_off']
    assert lifts
    assert all(e['element'].endswith('R') for e in lifts)  # left curve: the outer, right side


def test_simulate_refuses_a_route_for_a_vertical_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    route = tmp_path / 'route.csv'
    route.write_text('distance_m,curvature_per_m,cant_rad\n0,0,0\n', encoding='utf-8')
    argv = ['simulate', 'suspended_monorail', '--speed-kmh', '20', '--duration', '1']
    assert main([*argv, '--route', str(route), '--out', str(tmp_path / 'sim')]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1
    assert 'vertical model without curves' in err
