"""Two-way vehicle-bridge interaction of the straddle train (seed 002): validation of the engine."""

from __future__ import annotations

import math

import numpy as np
import pytest
from railtwin.analysis.psdpeak import PsdPeak, response_psd_peak
from railtwin.dynamics import default_excitation, load_preset
from railtwin.dynamics.coupled import CoupledSimulator, CoupledSystem, Tables, frozen_modes
from railtwin.dynamics.params import Preset
from railtwin.errors import PresetError, RailtwinError
from railtwin.units import kmh_to_mps
from scipy.integrate import solve_ivp

V = kmh_to_mps(43)
SMOOTH = ['irregularity.spectrum=none', 'beam.finger_plate.amplitude=0']
STIFF = [*SMOOTH, 'beam.modes=1']


def _preset(*overrides: str) -> Preset:
    return load_preset('straddle_monorail', list(overrides))


def _run(
    preset: Preset, seconds: float, speed: float = V, *, keep: bool = False
) -> tuple[CoupledSimulator, np.ndarray]:
    sim = CoupledSimulator.from_preset(preset, keep_states=keep)
    n = round(seconds * 2000)
    return sim, sim.step(n, speed).accel


def test_the_train_is_four_cars_on_tyres_and_guide_wheels() -> None:
    system = CoupledSystem.of(_preset())
    assert system.n_dofs == 4 * 15  # body and bogies in bounce, pitch, sway, roll, yaw
    # 8 tyres per car on the beam (left and right apart: the bogie's roll moves them
    # oppositely); 6 guide and stabilising positions per car off it, unloaded (their
    # preloads cancel in pairs).
    assert system.on_beam.sum() == 4 * 8
    assert (~system.on_beam).sum() == 4 * 6
    assert np.all(system.P[~system.on_beam] == 0.0)
    assert system.P.sum() == pytest.approx(4 * (25800 + 2 * 5600) * 9.80665)
    # An axle (two tyres) carries 9.25 t: within the 11 t of Hitachi's large type (Chongqing 2/3).
    assert 2 * system.P.max() / 9.80665 == pytest.approx(9250.0)
    # 56 m of tyres on 22 m spans: at most four spans loaded at once.
    assert system.n_slots == 4
    assert {o.location for o in system.model.outputs} >= {'bogie1/frame', 'floor/mid'}
    assert all(name.startswith('car2.') for o in system.model.outputs for name in o.point)


def test_rk4_stream_matches_solve_ivp_on_the_same_equations_across_a_span_entry() -> None:
    preset = _preset()
    sim = CoupledSimulator.from_preset(preset)
    sim.step(1, V)  # the static start
    system = sim.system
    s0 = sim.distance
    n = 600  # 0.3 s: the leading tyre enters a new span (x = 20.55 m reaches 22 m at 0.12 s)
    tyres = system.x[system.on_beam]
    top = math.floor((s0 + tyres.max()) / 22.0)
    assert math.floor((s0 + V * n / 2000 + tyres.max()) / 22.0) == top + 1
    problem = sim.reference_problem(n, V)
    spans = (problem.x0.size - 2 * system.n_dofs) // (2 * system.n_modes)
    assert spans == top + 2 - math.floor((s0 + tyres.min()) / 22.0)  # the entered span too
    block = sim.step(n, V)
    ts = problem.t
    sol = solve_ivp(
        problem.rhs, (0, ts[-1]), problem.x0, t_eval=ts[1:], rtol=1e-9, atol=1e-13, max_step=2 * ts[1]
    )
    ref = problem.outputs(sol.y)
    np.testing.assert_allclose(block.accel, ref, rtol=0, atol=1e-3 * np.max(np.abs(ref)))


def test_the_reference_problem_needs_a_streamed_state() -> None:
    with pytest.raises(RailtwinError, match='step once first'):
        CoupledSimulator.from_preset(_preset()).reference_problem(10, V)


def test_block_splits_give_the_same_samples() -> None:
    preset = _preset()
    _, whole = _run(preset, 4.0)
    peak = np.max(np.abs(whole))
    sim = CoupledSimulator.from_preset(preset)
    even = [sim.step(size, V).accel for size in (2, 8, 1500, 998, 2000, 3492)]
    # Steps span two samples on one grid of the stream: blocks of even length change nothing.
    np.testing.assert_allclose(np.concatenate(even), whole, rtol=0, atol=1e-9 * peak)
    sim = CoupledSimulator.from_preset(preset)
    odd = [sim.step(size, V).accel for size in (1, 7, 1500, 999, 2000, 3493)]
    # An odd split ends a block with one single-sample step: the integration error only (1e-4).
    np.testing.assert_allclose(np.concatenate(odd), whole, rtol=0, atol=1e-3 * peak)


@pytest.mark.parametrize('factor', [1.0, 100.0])
def test_two_way_tends_to_one_way_as_the_beam_stiffens(factor: float) -> None:
    e = 3.45e10 * factor
    # One mode per span: the stiffened beam's higher modes would be too fast for the 2 kHz step.
    runs = {
        coupling: _run(_preset(*STIFF, f'beam.youngs_modulus={e}', f'beam.coupling={coupling}'), 6.0)[1]
        for coupling in ('two_way', 'one_way')
    }
    rigid = _run(_preset(*STIFF, 'beam.deflection=0'), 6.0)[1]
    beam_part = np.max(np.abs(runs['one_way'] - rigid))
    gap = np.max(np.abs(runs['two_way'] - runs['one_way'])) / beam_part
    if factor == 1.0:
        assert gap > 0.3  # the preset's 5 Hz spans: the feedback is no detail
    else:
        assert gap < 0.02


def test_midspan_deflection_under_a_crawling_train_is_the_static_influence_line() -> None:
    preset = _preset(*SMOOTH)
    speed = 1.0  # m/s: span passing 0.045 Hz against the 5.2 Hz first mode
    sim = CoupledSimulator.from_preset(preset, keep_states=True)
    system = sim.system
    beam = system.beam
    assert beam is not None
    nv, nm, ns = system.n_dofs, system.n_modes, system.n_slots
    model, line = [], []
    for _ in range(40):
        sim.step(2000, speed)
        tab: Tables = sim.last_tables  # type: ignore[assignment]
        # Span 1 (22..44 m of track) while the train is on it.
        pos = tab.distance[-1] + system.x
        on = np.floor(pos / beam.span) == 1
        if not on.any():
            continue
        y = sim.last_states[-1, 2 * nv + (1 % ns) * nm :][:nm]
        model.append(-sum(math.sin(n * math.pi / 2) * y[n - 1] for n in range(1, nm + 1)))
        line.append(
            sum(
                beam.static_deflection(beam.span / 2, p - beam.span, load)
                for p, load in zip(pos[on], system.P[on], strict=True)
            )
        )
    assert len(line) >= 10
    # Within 1 % of the largest deflection at every position (3 modes, two-way, moving).
    np.testing.assert_allclose(model, line, rtol=0, atol=0.01 * max(line))


def _energy_balance(preset: Preset) -> tuple[float, float]:
    """(residual, scale) of E(end) - E(start) + E(dropped) - integral (power in - dissipation)."""
    sim = CoupledSimulator.from_preset(preset, keep_states=True)
    system = sim.system
    nv, nm, ns = system.n_dofs, system.n_modes, system.n_slots
    nb = ns * nm
    w2, c2, gain = system.modal_constants()
    kb, cb, mb = np.tile(w2, ns) / gain, np.tile(c2, ns) / gain, 1 / gain
    rows: list[tuple[float, float, float]] = []  # (energy, power in, dissipation)
    dropped = 0.0
    last = np.zeros(system.n_state)
    for block in range(4):
        sim.step(1500, V)
        tab = sim.last_tables
        assert tab is not None
        states = sim.last_states
        first = 0 if block == 0 else 1
        resets = dict(sim.last_resets)
        if block and 0 in resets:  # zeroed right after the previous block's last sample
            sl = resets[0]
            ys = last[2 * nv + sl * nm : 2 * nv + (sl + 1) * nm]
            yds = last[2 * nv + nb + sl * nm : 2 * nv + nb + (sl + 1) * nm]
            dropped += 0.5 * float(mb * yds @ yds + kb[:nm] @ ys**2)
        for p in range(first, first + states.shape[0]):
            row = states[p - first]
            q, qd, y, yd = row[:nv], row[nv : 2 * nv], row[2 * nv : 2 * nv + nb], row[2 * nv + nb :]
            Phi = np.zeros((nb, system.x.size))
            dPhi = np.zeros_like(Phi)
            for i, sl in enumerate(tab.slot[p]):
                Phi[sl * nm : (sl + 1) * nm, i] = tab.phi[p, i]
                dPhi[sl * nm : (sl + 1) * nm, i] = tab.dphiv[p, i]
            z_t = Phi.T @ yd  # beam velocity at the contact points
            z_x = dPhi.T @ y  # v times the beam slope there
            u = Phi.T @ y + tab.r[p]
            ud = z_t + z_x + tab.rd[p]
            delta, delta_d = system.D @ q - u, system.D @ qd - ud
            f = -system.k * delta - system.c * delta_d
            energy = 0.5 * (
                qd @ (system.mass * qd) + q @ system.K_s @ q + system.k @ delta**2 + mb * yd @ yd + kb @ y**2
            )
            power = f @ (z_x + tab.rd[p]) - system.P @ z_t
            diss = qd @ system.C_s @ qd + cb @ yd**2 + system.c @ delta_d**2
            rows.append((energy, power, diss))
            if p in resets:
                # A slot reused for a new span: its energy leaves with the span left behind.
                sl = resets[p]
                ys, yds = y[sl * nm : (sl + 1) * nm], yd[sl * nm : (sl + 1) * nm]
                dropped += 0.5 * float(mb * yds @ yds + kb[:nm] @ ys**2)
        last = states[-1]
    e, pin, d = (np.array(c) for c in zip(*rows, strict=True))
    h = 1 / 2000
    net = np.sum(0.5 * ((pin - d)[1:] + (pin - d)[:-1])) * h
    residual = e[-1] - e[0] + dropped - net
    scale = np.sum(np.abs(pin)) * h + np.sum(d) * h
    return float(residual), float(scale)


def test_energy_balance_of_the_coupled_system() -> None:
    residual, scale = _energy_balance(_preset())
    assert abs(residual) < 2e-3 * scale


def test_frozen_coupled_modes_split_the_bogie_bounce() -> None:
    beam_hz = 5.22  # the spans' first mode: one way, it does not feel the train
    one = [f for f, _ in frozen_modes(_preset('beam.coupling=one_way'), 0.0) if 3.0 < f < beam_hz - 0.1]
    two = [f for f, _ in frozen_modes(_preset(), 0.0) if 3.0 < f < 8.0]
    lo, hi = min(one), max(one)  # one way: the bogie modes on rigid supports, 4.5-4.8 Hz
    assert 4.4 < lo < hi < 4.9
    assert min(two) < lo - 0.3  # bogies moving with the spans
    assert max(two) > hi + 0.5  # bogies against the spans


def test_bad_coupling_and_train_are_refused_with_a_clear_error() -> None:
    with pytest.raises(PresetError, match=r'beam\.coupling'):
        _preset('beam.coupling=three_way')
    with pytest.raises(PresetError, match=r'measured_car'):
        CoupledSystem.of(_preset('train.measured_car=5'))
    with pytest.raises(PresetError, match=r'car_spacing'):
        CoupledSystem.of(_preset('train.car_spacing=5'))


def _bogie_centre_peak(preset: Preset, seconds: int = 60) -> PsdPeak:
    sim = CoupledSimulator.from_preset(preset)
    sim.step(4000, V)  # the seed drops its first 2 s
    y = np.concatenate([sim.step(2000, V).series('bogie1/frame') for _ in range(seconds)])
    return response_psd_peak(y, 2000.0, 0.5, 15.0, segment=2**14)


def test_the_beam_feedback_moves_the_main_frequency_of_the_bogie_centre() -> None:
    # Seed 002: the deformation of the beam under the moving train changes the main frequency.
    two = _bogie_centre_peak(_preset())
    one = _bogie_centre_peak(_preset('beam.coupling=one_way'))
    assert one.frequency == pytest.approx(9 * V / 22.0, rel=0.02)  # one way: the 9th span harmonic
    assert abs(two.frequency - one.frequency) > 0.5
    assert math.isfinite(two.bandwidth)


@pytest.mark.xfail(
    strict=True,
    reason=(
        'not reached: the two-way train-beam model puts the bogie-centre PSD peak at 6.3 Hz '
        '(bogies against the spans; seed 002 also sees a line near 5.9 Hz) where the test '
        'measured 3.7 Hz; the bogies-with-spans modes are at 4.0-4.15 Hz. Missing physics: the '
        "spans' bearings and piers (lower the beam modes and both coupled modes), the seed's "
        'finger-plate load spectrum (our joint is an assumed 0.5 mm dip) and a roughness level '
        'for PC beams (class A of roads dominates here, the DTP dominates in the seed)'
    ),
)
def test_seed_002_bogie_centre_main_frequency_at_43_kmh() -> None:
    assert _bogie_centre_peak(_preset()).frequency == pytest.approx(3.7, rel=0.10)


def test_tyre_loads_balance_the_train_newton_at_every_sample() -> None:
    preset = _preset()
    sim = CoupledSimulator(preset, default_excitation(preset), wheel_loads=True)
    sim.step(2, V)
    block = sim.step(1000, V)
    assert block.wheel_load is not None
    assert block.wheel_load.shape == (1000, 4 * 8)  # the running tyres only
    system = sim.system
    # Sum of the tyre loads - weight = sum of m a over the train's vertical translations.
    z = np.array([d.axis == 'z' for d in system.model.dofs])
    inertia = sim.last_accelerations[:, z] @ system.mass[z]
    excess = block.wheel_load.sum(axis=1) - system.P.sum()
    np.testing.assert_allclose(excess, inertia, rtol=0, atol=1e-9 * system.P.sum())
    assert np.max(np.abs(excess)) > 1e-4 * system.P.sum()  # the roughness does load the tyres
    assert not block.lift_off
