"""Which car-body mode a resonance shows: the floor's operating deflection shape (``analysis.ods``).

The runs are SYNTHETIC (tests/railtwin/analysis/synth.py): the order-1 line of seed 000's wheel
(1.652 m) over a 10-30 km/h ramp, magnified by a resonance that lies between a car-body bounce
mode (3.3 Hz) and a pitch mode (3.6 Hz) of the twin, both within the detector's 10 % of it. The
floor sensors carry the line in phase (a bounce) or front against rear (a pitch).
"""

from __future__ import annotations

import math

import pytest
from railtwin.analysis.engine import Analyzer
from railtwin.analysis.findings import Finding
from railtwin.analysis.ods import DeflectionShape
from railtwin.dynamics import build_model, load_preset
from railtwin.dynamics.modal import modal_analysis

from tests.railtwin.analysis.synth import LineSpec, Mode, drive, ramp, run

R = 0.263  # seed 000's rolling radius (m)
CIRC = 2 * math.pi * R
#: The suspended monorail's car-body shapes at the floor sensors (railtwin's model: floor/front
#: and floor/rear 2.95 m from the centre).
BOUNCE_AT = {'floor/front': 1.0, 'floor/mid': 1.0, 'floor/rear': 1.0}
PITCH_AT = {'floor/front': -2.95, 'floor/mid': 0.0, 'floor/rear': 2.95}
BOUNCE = Mode(3.3, 'carbody_bounce', 'car body bounce', at_sensors=BOUNCE_AT)
PITCH = Mode(3.6, 'carbody_pitch', 'car body pitch', at_sensors=PITCH_AT)
AXLES = {'bogie1/axle1': 1.0, 'bogie1/axle2': 1.0}


def _resonance(modes: list[Mode], floor: dict[str, float], phases: dict[str, float], fm: float) -> Finding:
    an = Analyzer(rolling_radius=R, modes=modes)
    line = LineSpec(0.1, wavelength=CIRC, locations={**AXLES, **floor}, phases=phases, resonance=(fm, 0.1))
    drive(an, run(120.0, ramp(10, 30, 120.0), [line], locations=(*AXLES, *floor)))
    (found,) = [f for f in an.bank.all_findings() if f.kind == 'resonance' and f.state == 'active']
    return found


def test_an_in_phase_floor_is_bounce_even_where_pitch_is_nearer() -> None:
    # The resonance at 3.5 Hz: 2.8 % from the pitch mode, 6.1 % from the bounce mode.
    f = _resonance([BOUNCE, PITCH], dict.fromkeys(BOUNCE_AT, 1.0), {}, fm=3.5)
    assert f.mode_kind == 'carbody_bounce'
    assert 'floor/mid 1.00 at +0 deg, floor/front 1.00 at' in f.summary
    assert 'MAC 1.00: confirms' in f.summary
    assert 'rules out car body pitch (MAC 0.0' in f.summary


def test_without_the_mode_shapes_the_nearer_frequency_decides() -> None:
    bare = [m._replace(at_sensors=None) for m in (BOUNCE, PITCH)]
    f = _resonance(bare, dict.fromkeys(BOUNCE_AT, 1.0), {}, fm=3.5)
    assert f.mode_kind == 'carbody_pitch'  # what the shapes above correct
    assert 'floor deflection shape not checked' in f.summary


def test_front_against_rear_is_pitch_even_where_bounce_is_nearer() -> None:
    # 3.4 Hz: 3.0 % from bounce, 5.6 % from pitch. No floor/mid sensor (the pitch node): the
    # shape is taken from the two sensors the stream carries.
    floor = {'floor/front': 1.0, 'floor/rear': 1.0}
    f = _resonance([BOUNCE, PITCH], floor, {'floor/rear': math.pi}, fm=3.4)
    assert f.mode_kind == 'carbody_pitch'
    assert 'floor/front 1.00 at +180 deg, floor/rear 1.00 at +0 deg' in f.summary  # front against rear
    assert 'rules out car body bounce (MAC 0.0' in f.summary


#: A car-body roll mode (the lateral plane): the vertical sensors on the centre line (floor,
#: above the axles) do not see it; the lateral ones do.
ROLL = Mode(
    3.5,
    'carbody_roll',
    'car body roll',
    at_sensors=dict.fromkeys((*BOUNCE_AT, *AXLES), 0.0),
    at_lateral=dict.fromkeys(BOUNCE_AT, -1.1),
)


def test_a_mode_that_leaves_the_vertical_sensors_at_rest_is_not_their_resonance() -> None:
    # The resonance at 3.5 Hz, on the roll mode's frequency and 6.1 % from the bounce: the
    # vertical floor line is the bounce's (the roll is not even named as ruled out).
    floor = dict.fromkeys(BOUNCE_AT, 1.0)
    f = _resonance([BOUNCE, ROLL], floor, {}, fm=3.5)
    assert f.mode_kind == 'carbody_bounce'
    assert 'roll' not in f.summary
    # With the roll mode alone there is nothing to attribute the vertical line to.
    an = Analyzer(rolling_radius=R, modes=[ROLL])
    line = LineSpec(0.1, wavelength=CIRC, locations={**AXLES, **floor}, resonance=(3.5, 0.1))
    drive(an, run(120.0, ramp(10, 30, 120.0), [line], locations=(*AXLES, *floor)))
    assert not [x for x in an.bank.all_findings() if x.kind == 'resonance']


def test_modal_analysis_gives_each_mode_its_lateral_view_too() -> None:
    modes = modal_analysis(build_model(load_preset('suspended_monorail')))
    roll = next(m for m in modes if m.kind == 'carbody_roll')
    bounce = next(m for m in modes if m.kind == 'carbody_bounce')
    assert max(abs(roll.at_sensors[loc]) for loc in BOUNCE_AT) == 0.0  # decoupled on straight track
    assert max(abs(roll.at_lateral[loc]) for loc in BOUNCE_AT) > 0.1
    assert max(abs(bounce.at_lateral[loc]) for loc in BOUNCE_AT) == 0.0


def _shape(
    amplitude: tuple[float, ...], phase_deg: tuple[float, ...], dominance: float = 0.95
) -> DeflectionShape:
    return DeflectionShape(('floor/front', 'floor/mid', 'floor/rear'), amplitude, phase_deg, dominance, 10)


def test_mac_and_verdicts_by_hand() -> None:
    in_phase = _shape((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))
    assert in_phase.mac(BOUNCE_AT) == pytest.approx(1.0)
    assert in_phase.mac(PITCH_AT) == pytest.approx(0.0, abs=1e-12)
    verdict, mac = in_phase.judge(BOUNCE_AT)
    assert verdict == 'confirms'
    assert mac == pytest.approx(1.0)
    assert in_phase.judge(PITCH_AT)[0] == 'rules out'
    # front 1, mid 0.5, rear 0 in phase: MAC with bounce (1 + 0.5)^2 / (3 x 1.25) = 0.6
    half = _shape((1.0, 0.5, 0.0), (0.0, 0.0, 0.0))
    assert half.mac(BOUNCE_AT) == pytest.approx(0.6)
    assert half.judge(BOUNCE_AT)[0] == 'not decisive'
    # a quarter period between front and rear, u = (1, 0, i): |1 + i|^2 / (3 x 2) with bounce,
    # |-1 + i|^2 / (2 x 2) with pitch
    quarter = _shape((1.0, 0.0, 1.0), (0.0, 0.0, 90.0))
    assert quarter.mac(BOUNCE_AT) == pytest.approx(1 / 3)
    assert quarter.mac(PITCH_AT) == pytest.approx(1 / 2)
    # no shape carries the response: nothing is ruled out
    assert _shape((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), dominance=0.4).judge(PITCH_AT)[0] == 'not decisive'
    # one shared sensor is no shape
    assert in_phase.mac({'floor/mid': 1.0}) is None


def test_the_twins_car_body_shapes_at_the_floor() -> None:
    modes = {m.kind: m for m in modal_analysis(build_model(load_preset('suspended_monorail')))}
    bounce, pitch = modes['carbody_bounce'].at_sensors, modes['carbody_pitch'].at_sensors
    floor = ('floor/front', 'floor/mid', 'floor/rear')
    assert [bounce[k] for k in floor] == pytest.approx([1.0, 1.0, 1.0], abs=0.01)
    assert pitch['floor/mid'] == pytest.approx(0.0, abs=1e-9)  # floor/mid sits on the pitch node
    assert pitch['floor/front'] == pytest.approx(-pitch['floor/rear'])
    assert _shape((1.0, 1.0, 1.0), (0.0,) * 3).mac(pitch) == pytest.approx(0.0, abs=1e-9)
