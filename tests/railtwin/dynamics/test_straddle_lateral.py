"""Straddle monorail (seed 002), lateral plane: the guide wheels against the seed's equations,
gravity on the rolls, decoupling from the vertical plane, and the beam bending vertically only.

Seed 002 publishes no lateral result; its bogie equations (eq. 3) are the hand calculation.
"""

from __future__ import annotations

import numpy as np
import pytest
from railtwin.dynamics import Simulator, build_model, default_excitation, load_preset
from railtwin.dynamics.coupled import CoupledSimulator
from railtwin.dynamics.model import assemble
from railtwin.dynamics.params import Preset
from railtwin.errors import PresetError
from railtwin.units import kmh_to_mps

G0 = 9.80665
V = kmh_to_mps(43)
VERTICAL = ('z', 'pitch')
LATERAL = ('y', 'roll', 'yaw')


def _preset(*overrides: str) -> Preset:
    return load_preset('straddle_monorail', list(overrides))


def _index(names: tuple[str, ...], name: str) -> int:
    return names.index(name)


def test_guide_and_stabilising_wheels_are_the_seed_s_bogie_terms() -> None:
    # Seed 002 eq. 3: 6 K_d laterally, 4 K_d e^2 in yaw, (4 h_d^2 + 2 h_w^2) K_d in roll.
    preset = _preset()
    model = build_model(preset)
    guides = model.contacts[model.n_wheels :]
    assert len(guides) == 2 * 3  # per bogie: front and rear guide pairs, one stabilising pair
    assert all(c.axis == 'y' and c.static_load == 0.0 for c in guides)  # preloads cancel in pairs
    _, _, K, _, _ = assemble(model.dofs, (), guides)
    names = model.dof_names
    k_d = preset.value('guide.stiffness')
    e = preset.value('guide.wheel_base') / 2
    r = model.rolling_radius
    h_d, h_w = r + preset.value('guide.depth'), r + preset.value('stabilizing.depth')
    y, roll, yaw = (_index(names, f'bogie1.{a}') for a in LATERAL)
    assert K[y, y] == pytest.approx(6 * k_d)
    assert K[yaw, yaw] == pytest.approx(4 * k_d * e**2)
    assert K[roll, roll] == pytest.approx((4 * h_d**2 + 2 * h_w**2) * k_d)
    # The wheels sit below the frame centre: a sway pushes the frame's roll (y - z roll, z < 0).
    assert K[y, roll] == pytest.approx((4 * h_d + 2 * h_w) * k_d)
    assert np.all(K[:, _index(names, 'carbody.y')] == 0.0)  # they touch the bogies only


def test_the_running_tyres_roll_the_bogie_as_the_seed_writes() -> None:
    # Seed 002 eq. 3: -4 beta K_z b^2 from the four running tyres at +-b.
    preset = _preset()
    model = build_model(preset)
    _, _, K, _, _ = assemble(model.dofs, (), model.contacts[: model.n_wheels])
    roll = _index(model.dof_names, 'bogie2.roll')
    b = preset.value('tyre.lateral_offset')
    assert K[roll, roll] == pytest.approx(4 * preset.value('tyre.stiffness') * b**2)


def test_gravity_takes_roll_stiffness_from_a_body_standing_on_springs() -> None:
    # The car body stands on its air springs, its mass centre h above them: -m g h on its roll.
    preset = _preset()
    model = build_model(preset)
    gravity = [s for s in model.springs if s.name == 'carbody.gravity']
    h = preset.value('carbody.cg_height') - preset.value('secondary.height')
    assert gravity[0].stiffness == pytest.approx(-preset.value('carbody.mass') * G0 * h)
    _, _, K, _, _ = assemble(model.dofs, tuple(s for s in model.springs if s.name != 'carbody.gravity'), ())
    roll = _index(model.dof_names, 'carbody.roll')
    c = preset.value('secondary.lateral_offset')
    k_v, k_t = preset.value('secondary.stiffness'), preset.value('secondary.lateral_stiffness')
    # Four air springs: vertically at +-c, in shear at h below the mass centre.
    assert K[roll, roll] == pytest.approx(4 * k_v * c**2 + 4 * k_t * h**2)
    # Net roll stiffness still positive: the preset's car stands.
    assert model.K[roll, roll] > 0
    modes = np.linalg.eigvals(np.linalg.solve(model.M, model.K))
    assert np.all(modes.real > 0)


def test_a_car_that_would_fall_over_is_refused_or_unstable_not_silently_run() -> None:
    # Air springs closer together than the gravity lever allows: 4 k c^2 < m g h.
    with pytest.raises(PresetError, match=r'secondary\.height'):
        build_model(_preset('secondary.height=0.3'))  # below the running axle
    model = build_model(_preset('secondary.lateral_offset=0.3', 'secondary.lateral_stiffness=0'))
    eig = np.linalg.eigvals(np.linalg.solve(model.M, model.K))
    assert np.min(eig.real) < 0  # the overturning term wins: a negative stiffness mode


def test_the_lateral_plane_is_decoupled_from_the_vertical_on_straight_track() -> None:
    model = build_model(_preset())
    vertical = np.array([d.axis in VERTICAL for d in model.dofs])
    lateral = ~vertical
    for matrix in (model.M, model.C, model.K):
        assert np.max(np.abs(matrix[np.ix_(vertical, lateral)])) < 1e-9 * np.max(np.abs(matrix))
    # The running tyres push vertically, the guide wheels laterally.
    tyres = model.Kw[np.ix_(lateral, np.arange(model.n_wheels))]
    np.testing.assert_allclose(tyres.sum(axis=1), 0.0, atol=1e-9 * np.max(np.abs(tyres)))  # left vs right
    assert np.all(model.Kw[np.ix_(vertical, np.arange(model.n_wheels, len(model.contacts)))] == 0.0)


def test_the_alignment_moves_the_car_sideways_only_and_the_profile_vertically_only() -> None:
    only_alignment = [
        'irregularity.spectrum=none',
        'beam.deflection=0',
        'beam.finger_plate.amplitude=0',
    ]
    preset = _preset(*only_alignment)
    block = Simulator(build_model(preset), default_excitation(preset, seed=1)).step(20000, V)
    floor_y, floor_z = block.series('floor/mid', 'y'), block.series('floor/mid', 'z')
    assert np.sqrt(np.mean(floor_y[4000:] ** 2)) > 1e-3  # m/s^2: class A under the guide wheels
    assert np.max(np.abs(floor_z)) < 1e-9 * np.max(np.abs(floor_y))
    preset = _preset('alignment.spectrum=none')
    block = Simulator(build_model(preset), default_excitation(preset, seed=1)).step(8000, V)
    assert np.max(np.abs(block.series('bogie1/frame', 'y'))) < 1e-9 * np.max(
        np.abs(block.series('bogie1/frame', 'z'))
    )


def test_the_coupled_spans_do_not_feel_the_guide_wheels() -> None:
    # The beam bends vertically: the vertical stream of the train on its spans is the same
    # with and without the alignment, and the guide wheels read no beam deflection.
    with_alignment = CoupledSimulator.from_preset(_preset(), seed=2, keep_states=True)
    without = CoupledSimulator.from_preset(_preset('alignment.spectrum=none'), seed=2, keep_states=True)
    a, b = with_alignment.step(6000, V), without.step(6000, V)
    nv = with_alignment.system.n_dofs
    np.testing.assert_allclose(
        a.series('floor/mid', 'z'), b.series('floor/mid', 'z'), rtol=0, atol=1e-9 * np.max(np.abs(b.accel))
    )
    beam_a, beam_b = with_alignment.last_states[:, 2 * nv :], without.last_states[:, 2 * nv :]
    np.testing.assert_allclose(beam_a, beam_b, rtol=0, atol=1e-9 * np.max(np.abs(beam_b)))
    assert np.max(np.abs(a.series('floor/mid', 'y'))) > 1e-3
    assert np.max(np.abs(b.series('floor/mid', 'y'))) < 1e-12  # round-off of the decoupled plane
    tables, system = with_alignment.last_tables, with_alignment.system
    assert tables is not None
    # The tyres first, then the guide wheels, which have no mode shapes: they do not read the spans.
    assert system.on_beam[: system.n_tyres].all()
    assert not system.on_beam[system.n_tyres :].any()
    assert tables.phi.shape[1] == system.n_tyres < tables.r.shape[1]


def test_the_guide_wheels_stay_within_their_preload_nearly_always_at_43_kmh() -> None:
    # The preload (5 kN) keeps both wheels of a pair pressed while the pair's deflection stays
    # under preload / stiffness (5.1 mm): the linear model's own range. On class A alignment
    # the lightly damped bogie yaw (4.1 Hz) takes the front pairs past it in a few samples
    # per thousand at most (a wheel would unload briefly: not modelled), measured here.
    preset = _preset('irregularity.spectrum=none', 'beam.deflection=0', 'beam.finger_plate.amplitude=0')
    sim = CoupledSimulator.from_preset(preset, seed=3, keep_states=True)
    sim.step(20000, V)
    system = sim.system
    nv = system.n_dofs
    q = sim.last_states[:, :nv]
    tables = sim.last_tables
    assert tables is not None
    off = ~system.on_beam
    deflection = tables.r[: q.shape[0], off] - q @ system.D[off].T  # track position minus wheel point
    limit = preset.value('guide.preload') / preset.value('guide.stiffness')
    assert np.max(np.std(deflection, axis=0)) < limit / 2.5
    assert np.mean(np.abs(deflection) > limit) < 5e-3
    assert np.max(np.abs(deflection)) > 1e-4  # the alignment does press them
