"""Excitation components against their definitions: the cross-level of the running surfaces.

Synthetic profiles with known answers (a single harmonic, a seeded random class A profile).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from railtwin.dynamics import (
    CrossLevel,
    Excitation,
    Simulator,
    TrackIrregularity,
    build_model,
    default_excitation,
    load_preset,
    sweep,
)
from railtwin.dynamics.irregularity import RandomProfile, realise
from railtwin.layout import Axis
from railtwin.units import kmh_to_mps

G0 = 9.80665


def _single_line(amplitude_scale: float = 1.0) -> RandomProfile:
    """A profile of one harmonic: the band 500-520 m holds one line of the 4096 m period (512 m)."""
    profile = realise('iso8608', scale=amplitude_scale, wavelength_min=500.0, wavelength_max=520.0, seed=5)
    assert profile is not None
    assert profile.wavenumbers.size == 1
    assert 2 * math.pi / profile.wavenumbers[0] == pytest.approx(512.0)
    return profile


def test_left_wheels_meet_half_the_cross_level_up_and_right_ones_half_down() -> None:
    model = build_model(load_preset('suspended_monorail'))
    profile = realise('iso8608', wavelength_min=0.5, wavelength_max=50.0, seed=1)
    assert profile is not None
    evaluator = CrossLevel(profile).evaluator(model, 2000.0)
    s = np.linspace(10.0, 30.0, 400)
    v = np.full(s.size, 5.0)
    u = evaluator.matrix @ evaluator.basis(s, v)
    nc = len(model.contacts)
    for i, c in enumerate(model.contacts):
        c_here, slope = profile(s + c.x)
        if c.axis == 'z':
            side = 0.5 if c.y > 0 else -0.5
            np.testing.assert_allclose(u[i], side * c_here, rtol=0, atol=1e-15)
            np.testing.assert_allclose(u[nc + i], side * slope * v, rtol=0, atol=1e-15)
        else:  # the guide wheels meet the alignment, not the cross-level
            assert np.all(u[i] == 0.0)
            assert np.all(u[nc + i] == 0.0)


def test_a_slow_cross_level_tilts_the_bogie_sensor_by_half_its_height_over_the_wheel_offset() -> None:
    # Far below every mode the bogie rolls with its tyres, theta = c / (2 w), and its lateral
    # accelerometer reads the tilt, g0 theta.
    preset = load_preset('suspended_monorail')
    model = build_model(preset)
    profile = _single_line()
    amplitude = float(np.abs(profile.coefficients[0]))
    w = preset.value('wheel.lateral_offset')
    excitation = Excitation((CrossLevel(profile),))
    slow = 1.0  # m/s over a 512 m wave: 0.002 Hz
    lateral = sweep(model, excitation, [slow], 'bogie1/frame', 'y')
    assert lateral.rms[0] * math.sqrt(2) == pytest.approx(G0 * amplitude / (2 * w), rel=0.02)
    # The mean of the two surfaces does not move: no bounce on the centre line.
    assert sweep(model, excitation, [slow], 'bogie1/frame', 'z').rms[0] < 1e-9


def test_the_time_domain_reaches_the_frequency_domain_level_of_a_random_cross_level() -> None:
    preset = load_preset(
        'straddle_monorail',
        [
            'irregularity.spectrum=none',
            'alignment.spectrum=none',
            'beam.deflection=0',
            'beam.finger_plate.amplitude=0',
            'crosslevel.spectrum=iso8608',
        ],
    )
    model = build_model(preset)
    excitation = default_excitation(preset, seed=4)
    assert [type(c) for c in excitation.components] == [CrossLevel]
    v = kmh_to_mps(43)
    block = Simulator(model, excitation).step(200000, v)  # 100 s: many passes of the 50 m waves
    cases: tuple[tuple[str, Axis], ...] = (('bogie1/frame', 'y'), ('bogie1/air_spring_left', 'z'))
    for location, axis in cases:
        steady = block.series(location, axis)[20000:]
        level = sweep(model, excitation, [v], location, axis).rms[0]
        assert float(np.sqrt(np.mean(steady**2))) == pytest.approx(level, rel=0.05), location
    # The centre line's vertical channels stay at rest: a height difference, not a height.
    assert np.max(np.abs(block.series('floor/mid', 'z'))) < 1e-9 * np.max(
        np.abs(block.series('floor/mid', 'y'))
    )


def test_the_cross_level_draws_its_own_random_stream() -> None:
    base = ['crosslevel.spectrum=iso8608']
    preset = load_preset('straddle_monorail', base)
    parts = default_excitation(preset, seed=7).components
    cross = [c for c in parts if isinstance(c, CrossLevel)]
    assert len(cross) == 1
    vertical = [c for c in parts if isinstance(c, TrackIrregularity) and c.axis == 'z']
    # Same spectrum class and band would give the same phases on one stream: they must differ.
    x = np.linspace(0.0, 100.0, 1000)
    assert abs(np.corrcoef(cross[0].profile(x)[0], vertical[0].profile(x)[0])[0, 1]) < 0.3
    off = default_excitation(load_preset('straddle_monorail'), seed=7).components
    assert not any(isinstance(c, CrossLevel) for c in off)  # off by default, as the seed


def test_the_nonlinear_engine_takes_the_cross_level_through_its_linear_contacts() -> None:
    from railtwin.dynamics.nonlinear import NonlinearSimulator  # noqa: PLC0415  # numba
    from railtwin.dynamics.nonlinear.presets import build_nonlinear  # noqa: PLC0415

    lateral = {}
    for spectrum in ('none', 'iso8608'):
        preset = load_preset('micro_suspended_monorail', [f'crosslevel.spectrum={spectrum}'])
        model = build_nonlinear(preset)
        w = preset.value('wheel.lateral_offset')
        assert {c.y for c in model.linear.contacts if c.axis == 'z'} == {w, -w}  # tyres apart
        sim = NonlinearSimulator(model, default_excitation(preset, seed=0))
        lateral[spectrum] = sim.step(8000, kmh_to_mps(10)).series('floor/mid', 'y')
    # Seed 0 for both: the same vertical profile; what differs is the cross-level's roll.
    assert np.std(lateral['iso8608'] - lateral['none']) > 0.1 * np.std(lateral['none'])
