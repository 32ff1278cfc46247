"""Seed 003's micro-suspended monorail: equilibrium, curve balance, decoupling, lift-off."""

from __future__ import annotations

import numpy as np
import pytest
from railtwin.dynamics import build_model, default_excitation, load_preset, modal_analysis
from railtwin.dynamics.model import G0
from railtwin.dynamics.nonlinear import NonlinearModel, NonlinearSimulator
from railtwin.dynamics.nonlinear.micro_suspended import build_micro_suspended
from railtwin.dynamics.nonlinear.system import PacejkaTyre, UnilateralContact
from railtwin.units import kmh_to_mps

BODIES = ('bogie1', 'bogie2', 'suspender', 'carbody')


def _model(*overrides: str) -> NonlinearModel:
    return build_micro_suspended(load_preset('micro_suspended_monorail', list(overrides)))


def _weight(model: NonlinearModel) -> float:
    return sum(d.inertia for d in model.system.dofs if d.axis == 'z') * G0


def test_twenty_dofs_and_static_equilibrium() -> None:
    model = _model()
    assert model.system.n == 20  # seed 003: 4 bodies x (y, z, roll, pitch, yaw)
    q = model.system.equilibrium()
    _, fel = model.system.force(q, np.zeros(20))
    names = model.system.element_names
    tyres = [i for i, e in enumerate(model.system.elements) if isinstance(e, PacejkaTyre)]
    assert len(tyres) == 8
    assert fel[tyres, 0].sum() == pytest.approx(_weight(model), rel=1e-9)  # the tyres carry it all
    # The weight of 460 kg shares equally: ~564 N a wheel, inside seed 003's 0-990 N (AW0).
    np.testing.assert_allclose(fel[tyres, 0], _weight(model) / 8, rtol=1e-6)
    guides = [i for i, e in enumerate(model.system.elements) if isinstance(e, UnilateralContact)]
    assert np.all(fel[guides, 0] == 0.0)  # guide and stable wheels hang in their clearance
    assert 'bogie1.guide1L' in names
    aw3 = _model('load.case=AW3')
    assert _weight(aw3) - _weight(model) == pytest.approx(208.0 * G0)


def test_straight_track_vertical_input_excites_no_lateral_motion() -> None:
    preset = load_preset('micro_suspended_monorail', ['route.radius=0'])
    model = build_micro_suspended(preset)
    block = NonlinearSimulator(model, default_excitation(preset), sample_rate=2000.0).step(
        4000, kmh_to_mps(15)
    )
    assert block.displacement is not None
    lateral = [i for i, d in enumerate(model.system.dofs) if d.axis in {'y', 'roll', 'yaw'}]
    vertical = [i for i, d in enumerate(model.system.dofs) if d.axis in {'z', 'pitch'}]
    assert np.max(np.abs(block.displacement[:, vertical] - block.displacement[0, vertical])) > 1e-5
    assert np.max(np.abs(block.displacement[:, lateral])) < 1e-12  # left and right see the same profile
    # The linearisation has no stiffness or damping between the two sets either.
    lin = model.linear
    assert np.max(np.abs(lin.K[np.ix_(lateral, vertical)])) < 1e-6 * np.max(np.abs(lin.K))
    assert np.max(np.abs(lin.C[np.ix_(lateral, vertical)])) < 1e-6 * np.max(np.abs(lin.C))


def _curve_state(
    model: NonlinearModel, speed: float, into_arc: float = 6.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Static equilibrium ``into_arc`` metres into the arc, with the route's loads there."""
    p = model.preset
    s_mid = np.array([p.value('route.start') + p.value('route.transition') + into_arc])
    assert model.loads is not None
    w, f = model.loads(s_mid, np.array([speed]), np.array([0.0]))
    q = model.system.equilibrium(w[0], f[0], speed)
    _, fel = model.system.force(q, np.zeros(20), w[0], f[0], speed)
    return q, fel, f[0]


def test_quasi_static_curve_balance() -> None:
    """In the arc the contacts balance the centrifugal load: lateral force and roll moment.

    A wide curve (R 100 m at 36 km/h: 1 m/s^2) keeps the plan angles between the bodies' frames
    small (x / R = 0.015 rad), so that the moments can be summed about one axis.
    """
    radius = 100.0
    model = _model(f'route.radius={radius}', 'route.arc_length=40')
    v = 10.0
    _, fel, f = _curve_state(model, v)
    system, names = model.system, model.system.dof_names
    masses = {b: system.dofs[names.index(f'{b}.y')].inertia for b in BODIES}
    centrifugal = sum(masses.values()) * v**2 / radius  # right curve: outwards = +y (left)
    assert sum(f[names.index(f'{b}.y')] for b in BODIES) == pytest.approx(centrifugal)
    # Roll moments about the tangent at the car centre, at the drawn positions (small motions:
    # the moment of gravity on a displaced body, P-delta, is not in the model, see MODEL.md):
    # a bogie's frame sits on the centreline at its own position, kappa x^2 / 2 from that
    # tangent (x = +-1.5 m; kappa = -1/R).
    offset = {
        'bogie1': -(1.5**2) / (2 * radius),
        'bogie2': -(1.5**2) / (2 * radius),
        'suspender': 0.0,
        'carbody': 0.0,
    }
    lateral, moment = 0.0, 0.0
    heights = {'bogie1': 0.15, 'bogie2': 0.15, 'suspender': -0.6, 'carbody': -1.8}
    for e, el in enumerate(system.elements):
        bogie = el.name.split('.')[0]
        if isinstance(el, PacejkaTyre):
            y = (0.12 if el.name.endswith('L') else -0.12) + offset[bogie]
            lateral += fel[e, 1]
            moment += y * fel[e, 0]  # vertical load at y; the side force acts at z = 0
        elif isinstance(el, UnilateralContact):
            sy = 1.0 if el.name.endswith('L') else -1.0
            h = 0.35 if '.guide' in el.name else 0.02
            lateral += -sy * fel[e, 0]  # a left wheel pushes the bogie to the right
            moment += h * sy * fel[e, 0]  # -z F_y
    for b in BODIES:
        m = masses[b]
        moment += -heights[b] * m * v**2 / radius - m * G0 * offset[b]
    assert lateral == pytest.approx(-centrifugal, rel=1e-3)  # the contacts hold the vehicle in
    assert abs(moment) < 0.01 * sum(masses[b] * v**2 / radius * abs(heights[b]) for b in BODIES)
    # The overturning moment unloads the outer (left) wheels: hand estimate, each bogie carries
    # half of sum(m a h) over its 0.24 m track, shared by two wheels a side.
    tyres = [e for e, el in enumerate(system.elements) if isinstance(el, PacejkaTyre)]
    left = [e for e in tyres if system.elements[e].name.endswith('L')]
    right = [e for e in tyres if system.elements[e].name.endswith('R')]
    assert fel[left, 0].sum() < fel[right, 0].sum()


def _min_wheel_load(speed_kmh: float, *overrides: str) -> dict[str, float]:
    preset = load_preset('micro_suspended_monorail', ['irregularity.spectrum=none', *overrides])
    model = build_micro_suspended(preset)
    v = kmh_to_mps(speed_kmh)
    length = (
        preset.value('route.start') + 2 * preset.value('route.transition') + preset.value('route.arc_length')
    )
    block = NonlinearSimulator(model, None, sample_rate=2000.0).step(int((length + 5.0) / v * 2000), v)
    return {side: float(block.force(f'bogie1.wheel1{side}').min()) for side in 'LR'}


def test_outer_wheels_lift_off_in_the_r12_curve_at_15_kmh_not_in_r20_at_10() -> None:
    """Seed 003 Tables 2-3: the front bogie's left driving wheels reach 0 N in the R 12 m curve."""
    tight = _min_wheel_load(15.0)
    assert tight['L'] == 0.0  # lifted off (a linear tyre would pull)
    assert tight['R'] > 200.0  # the inner (right) side carries the bogie; seed 003: 211-301 N
    gentle = _min_wheel_load(10.0, 'route.radius=20')
    assert gentle['L'] > 100.0


def test_simulated_curve_settles_on_the_quasi_static_state() -> None:
    preset = load_preset('micro_suspended_monorail', ['route.radius=20', 'route.arc_length=40'])
    model = build_micro_suspended(preset)
    v = kmh_to_mps(10)
    # 11 s into the arc: the car-body sway (1.8 Hz, zeta 0.06) has decayed; the slowest mode
    # (0.07 Hz, overdamped: the vehicle's drift on the tyres' slip damping) to about 1 %.
    into_arc = 30.0
    n = int((preset.value('route.start') + preset.value('route.transition') + into_arc) / v * 2000)
    block = NonlinearSimulator(model, None, sample_rate=2000.0).step(n, v)
    assert block.displacement is not None
    q_static, fel_static, _ = _curve_state(model, v, into_arc)
    tyre = model.system.element_names.index('bogie1.wheel1R')
    assert block.force('bogie1.wheel1R')[-1] == pytest.approx(fel_static[tyre, 0], rel=0.02)
    roll = model.system.dof_names.index('carbody.roll')
    assert block.displacement[-1, roll] == pytest.approx(q_static[roll], rel=0.02)
    # The floor's lateral accelerometer feels the curve's centripetal acceleration, less what
    # the body's outward swing tips gravity into its axis (V^2 kappa + g theta): less than the
    # centripetal acceleration, with its sign, because the suspended body leans into the resultant.
    floor = block.outputs.index(('floor/mid', 'y'))
    felt = float(np.mean(block.accel[-400:, floor]))
    centripetal = v * v * (-1.0 / 20.0)  # the preset's curve turns right
    assert felt == pytest.approx(centripetal + G0 * block.displacement[-1, roll], abs=0.02)
    assert 0.0 < felt / centripetal < 1.0


def test_modes_of_the_linearisation() -> None:
    modes = modal_analysis(build_model(load_preset('micro_suspended_monorail')))
    bounce = [m for m in modes if m.kind == 'bogie_bounce']
    # Bogies on their tyres: near seed 003's floating modes (62-75 Hz), from which the tyre
    # stiffness was taken; the joints to the suspender shift them.
    assert bounce
    assert 45.0 < bounce[0].frequency_hz < 80.0
    assert 0.3 < bounce[0].damping_ratio < 0.7
    body = next(m for m in modes if m.kind == 'carbody_bounce')
    assert 9.0 < body.frequency_hz < 14.0  # on its rubber mounts (the paper's 108.8 Hz: see MODEL.md)
