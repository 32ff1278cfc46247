"""Straddle monorail (seed 002): beam spans under the moving car, finger plates, class A roughness."""

from __future__ import annotations

import math

import numpy as np
import pytest
from railtwin.dynamics import (
    BeamDeflection,
    Simulator,
    build_model,
    default_excitation,
    load_preset,
    modal_analysis,
    sweep,
)
from railtwin.units import kmh_to_mps


def test_single_load_midspan_deflection_is_pl3_over_48ei() -> None:
    beam = build_model(load_preset('straddle_monorail')).beam
    assert beam is not None
    load = 10e3
    expected = load * beam.span**3 / (48 * beam.bending_stiffness)
    assert beam.static_deflection(beam.span / 2, beam.span / 2, load) == pytest.approx(expected, rel=1e-12)
    # Maxwell reciprocity.
    assert beam.static_deflection(3.0, 15.0, load) == pytest.approx(beam.static_deflection(15.0, 3.0, load))


def test_beam_modes_are_listed_with_the_vehicle_modes() -> None:
    model = build_model(load_preset('straddle_monorail'))
    modes = modal_analysis(model)
    beam = [m for m in modes if m.kind == 'beam_bending']
    assert len(beam) == 3
    assert beam[1].frequency_hz == pytest.approx(4 * beam[0].frequency_hz)
    bogie = [m for m in modes if m.kind in {'bogie_bounce', 'bogie_pitch'}]
    assert all(2 < m.frequency_hz < 15 for m in bogie)


def test_slow_passage_deflection_is_the_static_influence_line() -> None:
    model = build_model(load_preset('straddle_monorail'))
    beam = model.beam
    assert beam is not None
    evaluator = BeamDeflection().evaluator(model, 2000.0)
    v = 0.5  # m/s: passing frequency 0.02 Hz, far below the 5 Hz first mode
    s = 30.0 + np.arange(60000) * (v / 2000.0)
    u = evaluator.matrix @ evaluator.basis(s, np.full(s.size, v))
    loads = [c.static_load for c in model.contacts]
    xs = model.contact_x
    for j in (0, 25000, 59999):
        pos = s[j] + xs
        span = np.floor(pos / beam.span)
        xi = pos - span * beam.span
        w = sum(beam.static_deflection(xi[0], xi[k], loads[k]) for k in range(len(xs)) if span[k] == span[0])
        assert -u[0, j] == pytest.approx(w, rel=0.02)


def _frame(overrides: list[str], seed: int) -> np.ndarray:
    preset = load_preset('straddle_monorail', overrides)
    block = Simulator(build_model(preset), default_excitation(preset, seed=seed)).step(8000, kmh_to_mps(43))
    return np.asarray(block.series('bogie1/frame'))


def test_the_seed_draws_only_the_random_irregularity_and_the_parts_superpose() -> None:
    full = {seed: _frame([], seed) for seed in (3, 4)}
    np.testing.assert_array_equal(full[3], _frame([], 3))  # same seed, same run, bit for bit
    # Without the random profiles (vertical and alignment) the seed changes nothing (beam
    # deflection, finger plates).
    smooth = ['irregularity.spectrum=none', 'alignment.spectrum=none']
    deterministic = _frame(smooth, 3)
    np.testing.assert_array_equal(deterministic, _frame(smooth, 4))
    peak = float(np.max(np.abs(full[3])))
    alone = {}
    for seed in (3, 4):
        alone[seed] = _frame(['beam.deflection=0', 'beam.finger_plate.amplitude=0'], seed)
        # A linear model: the full run is the sum of its deterministic and random parts.
        np.testing.assert_allclose(full[seed], deterministic + alone[seed], rtol=0, atol=1e-9 * peak)
    # Two seeds draw independent phases of the same spectrum: uncorrelated, like-sized responses.
    assert abs(np.corrcoef(alone[3], alone[4])[0, 1]) < 0.5
    rms = [float(np.sqrt(np.mean(alone[s] ** 2))) for s in (3, 4)]
    assert 0.5 < rms[0] / rms[1] < 2.0


def test_finger_plates_excite_lines_at_multiples_of_v_over_22m() -> None:
    preset = load_preset(
        'straddle_monorail',
        [
            'irregularity.spectrum=none',
            'alignment.spectrum=none',
            'beam.deflection=0',
            'beam.finger_plate.amplitude=0.5e-3',
        ],
    )
    model = build_model(preset)
    excitation = default_excitation(preset)
    lines = excitation.harmonics(model)
    cycles = lines.wavenumber * 22.0 / (2 * math.pi)
    assert np.allclose(cycles, np.round(cycles), atol=1e-9)
    v = kmh_to_mps(43)
    block = Simulator(model, excitation).step(44000, v)  # 22 s = 12 spans
    result = sweep(model, excitation, [v], 'bogie1/frame')
    steady = block.series('bogie1/frame')[-int(22.0 / v * 2000) * 5 :]
    rms_td = float(np.sqrt(np.mean(steady**2)))
    assert rms_td == pytest.approx(result.rms[0], rel=0.02)
