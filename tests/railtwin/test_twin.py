"""The twin as a stream: contiguous blocks, what-ifs at the next block, restarts, profiles."""

from __future__ import annotations

import numpy as np
import pytest
from railtwin.blocks import AccelBlock
from railtwin.errors import PresetError, RailtwinError
from railtwin.follow import BlockClock
from railtwin.layout import load_layout
from railtwin.twin import Twin, speed_profile
from railtwin.units import kmh_to_mps, mps_to_kmh

SPEED = kmh_to_mps(20)


def _run(twin: Twin, clock: BlockClock, seconds: float) -> list[dict[str, AccelBlock]]:
    out: list[dict[str, AccelBlock]] = []
    now = clock.stamp(round(seconds * clock.sample_rate))
    while slots := clock.due(now):
        out += [twin.step(slot, np.full(slot.times_s.size, SPEED)).blocks for slot in slots]
    return out


def test_blocks_cover_every_location_with_unmodelled_channels_declared() -> None:
    twin = Twin('suspended_monorail', layout=load_layout())
    clock = BlockClock(2000.0, 200)
    clock.start(0)
    blocks = _run(twin, clock, 1.0)
    assert len(blocks) == 10
    floor = blocks[0]['floor/mid']
    assert floor.channels == (32, 33)  # lateral and vertical; no longitudinal DOF
    assert floor.unavailable_channels == (31,)
    indices = [b['floor/mid'].first_sample_index for b in blocks]
    assert indices == list(range(0, 2000, 200))


def test_a_what_if_applies_at_the_next_block_without_a_gap() -> None:
    layout = load_layout()
    base, changed = Twin('suspended_monorail', layout=layout), Twin('suspended_monorail', layout=layout)
    clocks = [BlockClock(2000.0, 200), BlockClock(2000.0, 200)]
    for c in clocks:
        c.start(0)
    a = _run(base, clocks[0], 5.0)
    b = _run(changed, clocks[1], 4.0)
    changed.apply({'secondary.stiffness': 0.3e6})
    assert changed.preset.value('secondary.stiffness') == 1.0e6  # queued, not yet in force
    b += _run(changed, clocks[1], 5.0)
    assert changed.preset.value('secondary.stiffness') == 0.3e6
    assert [x['floor/mid'].first_sample_index for x in b] == [x['floor/mid'].first_sample_index for x in a]
    # Identical until the change, different after it.
    np.testing.assert_array_equal(a[39]['floor/mid'].samples, b[39]['floor/mid'].samples)
    assert not np.allclose(a[45]['floor/mid'].samples, b[45]['floor/mid'].samples)


def test_the_out_of_roundness_held_per_axle_is_the_same_excitation_and_takes_per_axle_changes() -> None:
    layout = load_layout()
    whole, per_axle = (
        Twin('suspended_monorail', layout=layout),
        Twin('suspended_monorail', layout=layout, per_axle=True),
    )
    keys = {p.key for p in per_axle.parameters} - {p.key for p in whole.parameters}
    assert keys == {
        f'excitation.oor.bogie{b}_axle{a}.{part}'
        for b in (1, 2)
        for a in (1, 2)
        for part in ('amplitude', 'phase')
    }
    clocks = [BlockClock(2000.0, 200), BlockClock(2000.0, 200)]
    for c in clocks:
        c.start(0)
    a = _run(whole, clocks[0], 3.0)
    b = _run(per_axle, clocks[1], 2.0)
    np.testing.assert_allclose(b[-1]['floor/mid'].samples, a[19]['floor/mid'].samples, rtol=1e-9, atol=1e-12)
    # One axle's wheel renewed (what a calibration adopts per axle): the response changes.
    per_axle.apply({'excitation.oor.bogie1_axle1.amplitude': 0.0})
    b += _run(per_axle, clocks[1], 3.0)
    assert not np.allclose(a[-1]['floor/mid'].samples, b[-1]['floor/mid'].samples)


def test_a_bad_what_if_is_refused_and_changes_nothing() -> None:
    twin = Twin('suspended_monorail', layout=load_layout())
    with pytest.raises(PresetError, match=r'secondary\.stiffness'):
        twin.apply({'secondary.stiffness': -1.0})
    with pytest.raises(PresetError, match=r"unknown parameter 'secondary\.stifness'"):
        twin.apply({'secondary.stifness': 1.0})
    assert twin.preset.value('secondary.stiffness') == 1.0e6


def test_a_restart_begins_again_at_index_zero() -> None:
    twin = Twin('suspended_monorail', layout=load_layout())
    clock = BlockClock(2000.0, 200)
    clock.start(0)
    first = _run(twin, clock, 1.0)
    twin.restart()
    clock.start(0)
    again = _run(twin, clock, 1.0)
    assert again[0]['floor/mid'].first_sample_index == 0
    np.testing.assert_array_equal(first[3]['floor/mid'].samples, again[3]['floor/mid'].samples)
    clock.start(0)
    twin.restart()
    clock.due(clock.stamp(199))
    with pytest.raises(RailtwinError, match='block starts at sample 200'):
        twin.step(clock.due(clock.stamp(399))[0], np.full(200, SPEED))


def test_speed_profiles_from_parameters() -> None:
    t = np.array([0.0, 10.0, 21.0, 22.0, 40.0, 100.0])
    steps = speed_profile('steps', speed_kmh=0.0, steps_kmh=[10.0, 20.0], step_s=20.0, ramp_s=2.0)
    np.testing.assert_allclose(mps_to_kmh(steps.speed_at(t)), [10.0, 10.0, 15.0, 20.0, 20.0, 20.0])
    hard = speed_profile('steps', speed_kmh=0.0, steps_kmh=[10.0, 20.0], step_s=20.0)
    np.testing.assert_allclose(mps_to_kmh(hard.speed_at(np.array([19.9, 20.0]))), [10.0, 20.0])
    ramp = speed_profile('ramp', speed_kmh=10.0, end_kmh=30.0, ramp_s=10.0)
    np.testing.assert_allclose(mps_to_kmh(ramp.speed_at(np.array([5.0, 50.0]))), [20.0, 30.0])
    with pytest.raises(RailtwinError, match='unknown speed profile'):
        speed_profile('zigzag', speed_kmh=1.0)


def test_the_straddle_twin_runs_its_train_and_beams_as_one_system() -> None:
    from railtwin.dynamics import load_preset  # noqa: PLC0415
    from railtwin.dynamics.coupled import CoupledSimulator  # noqa: PLC0415

    twin = Twin('straddle_monorail', layout=load_layout())
    clock = BlockClock(2000.0, 200)
    clock.start(0)
    speed = kmh_to_mps(43)
    now = clock.stamp(4000)
    blocks = [twin.step(slot, np.full(slot.times_s.size, speed)).blocks for slot in clock.due(now)]
    assert isinstance(twin._sim, CoupledSimulator)
    frame = np.concatenate([b['bogie1/frame'].samples[:, b['bogie1/frame'].axes.index('z')] for b in blocks])
    # The same stream as the core's coupled simulator in one block (float32 on the wire).
    ref = CoupledSimulator.from_preset(load_preset('straddle_monorail'), seed=0).step(4000, speed)
    np.testing.assert_allclose(frame, ref.series('bogie1/frame'), rtol=1e-5, atol=1e-6)
    # A beam what-if takes effect at the next block, from the state reached.
    twin.apply({'beam.damping_ratio': 0.03})
    now = clock.stamp(4400)
    after = [twin.step(slot, np.full(slot.times_s.size, speed)).blocks for slot in clock.due(now)]
    assert after[0]['bogie1/frame'].first_sample_index == 4000
    assert twin.preset.value('beam.damping_ratio') == 0.03
    with pytest.raises(PresetError, match=r'train\.measured_car'):
        twin.apply({'train.measured_car': 7.0})


def test_a_run_time_what_if_gets_the_same_validation_as_set(capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 13, case 14: a model the solver cannot take is refused up front, with the reason."""
    from railtwin.cli.main import main  # noqa: PLC0415

    twin = Twin('suspended_monorail', layout=load_layout())
    with pytest.raises(PresetError) as refused:
        twin.apply({'secondary.stiffness': 1e30})
    assert main(['modes', 'suspended_monorail', '--set', 'secondary.stiffness=1e30']) == 2
    line = capsys.readouterr().err.strip()
    assert str(refused.value) in line
    assert 'diagonalised' in str(refused.value)
    assert twin.changes == 0
    for bad in (float('nan'), float('inf'), -1.0):
        with pytest.raises(PresetError, match=r'secondary\.stiffness'):
            twin.apply({'secondary.stiffness': bad})


def test_a_nonlinear_preset_streams_its_lateral_channels_and_takes_what_ifs() -> None:
    twin = Twin('micro_suspended_monorail', ['route.start=0.5'], layout=load_layout())
    clock = BlockClock(2000.0, 200)
    clock.start(0)
    blocks = _run(twin, clock, 0.5)
    floor = blocks[0]['floor/mid']
    assert floor.channels == (32, 33)  # lateral and vertical: 26 of 39 channels modelled
    assert floor.unavailable_channels == (31,)  # no longitudinal DOF
    modelled = sum(len(b.channels) for b in blocks[0].values())
    assert modelled == 26
    twin.apply({'guide.clearance': 0.001})
    later = _run(twin, clock, 1.0)
    assert later[0]['floor/mid'].first_sample_index == 1000  # no gap across the change
    assert twin.preset.value('guide.clearance') == 0.001
    lateral = np.concatenate([b['bogie1/frame'].samples[:, 0] for b in blocks + later])
    assert np.max(np.abs(lateral)) > 0.01  # the curve entry shakes the bogie sideways (m/s^2)
