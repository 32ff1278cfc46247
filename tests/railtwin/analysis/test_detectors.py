"""Each detector fires on its own synthetic signature and stays silent on the others.

All runs are SYNTHETIC (tests/railtwin/analysis/synth.py): lines of known wavelength or
frequency in white noise, on two axle boxes and the mid floor, over speed ramps.
"""

from __future__ import annotations

import math

import pytest
from railtwin.analysis.engine import Analyzer

from tests.railtwin.analysis.synth import T0, LineSpec, Mode, Outcome, drive, ramp, run, steps

R = 0.263  # rolling radius of seed 000 (m); 2 pi r = 1.652 m, 3.3 % from the 1.6 m ribs
CIRC = 2 * math.pi * R
AXLES_AND_FLOOR = {'bogie1/axle1': 1.0, 'bogie1/axle2': 1.0, 'floor/mid': 0.5}
BODY_MODE = Mode(3.0, 'carbody_bounce', 'car body bounce')
ALL_KINDS = {'wheel_eccentricity', 'wheel_polygon', 'periodic_track', 'resonance', 'fixed_band'}


def _outcome(analyzer: Analyzer, lines: list[LineSpec], seconds: float = 90.0) -> Outcome:
    return drive(analyzer, run(seconds, ramp(10, 30, seconds), lines))


def test_eccentricity_over_a_speed_ramp_is_wheel_order_one_and_nothing_else() -> None:
    an = Analyzer(rolling_radius=R, modes=[Mode(12.0, 'bogie_pitch', 'far away mode')])
    out = _outcome(an, [LineSpec(0.3, wavelength=CIRC, locations=AXLES_AND_FLOOR)])
    assert out.kinds() == {'wheel_eccentricity'}
    final = [f for f in an.bank.all_findings() if f.kind == 'wheel_eccentricity']
    assert len(final) == 1
    f = final[0]
    assert f.state == 'active'
    assert abs(f.wavelength / CIRC - 1) < 0.01
    assert f.order == pytest.approx(1.0, abs=0.01)
    assert f.speed_max / f.speed_min > 2.5  # seen over the ramp 10-30 km/h
    assert set(f.channels) == {3, 6, 33}
    root = an.bank.root_causes()['measured']
    assert root.verdict == 'wheel_eccentricity'  # the 1.6 m ribs are ruled out
    assert [r.label for r in root.ranked] == ['order 1']


def test_track_spacing_line_is_periodic_track_and_not_a_wheel() -> None:
    an = Analyzer(rolling_radius=2.0 / (2 * math.pi))  # circumference 2.0 m, far from 1.6 m
    out = _outcome(an, [LineSpec(0.3, wavelength=1.6, locations=AXLES_AND_FLOOR)])
    assert out.kinds() == {'periodic_track'}
    (f,) = [f for f in an.bank.all_findings() if f.kind == 'periodic_track']
    assert f.label == 'ribs (1.6 m)'
    assert abs(f.wavelength / 1.6 - 1) < 0.01
    assert math.isnan(f.order)
    assert an.bank.root_causes()['measured'].verdict == 'periodic_track'


def test_fixed_40_hz_at_the_axle_boxes_is_a_fixed_band_and_not_a_speed_line() -> None:
    an = Analyzer(rolling_radius=R)
    out = _outcome(an, [LineSpec(0.5, frequency=40.0, locations={'bogie1/axle1': 1.0, 'bogie1/axle2': 1.0})])
    assert out.kinds() == {'fixed_band'}
    (f,) = an.bank.all_findings()
    assert f.frequency == pytest.approx(40.0, rel=0.01)
    assert math.isnan(f.wavelength)
    assert f.speed_max / f.speed_min > 2.5
    assert set(f.channels) == {3, 6}
    assert 'stays put' in f.summary


def test_fixed_band_on_the_floor_only_is_not_p2() -> None:
    an = Analyzer(rolling_radius=R)
    out = _outcome(an, [LineSpec(0.5, frequency=40.0, locations={'floor/mid': 1.0})], seconds=40.0)
    assert out.kinds() == set()


def test_resonance_where_the_order_one_line_crosses_the_mode() -> None:
    an = Analyzer(rolling_radius=R, modes=[BODY_MODE, Mode(9.0, 'bogie_bounce', 'not crossed')])
    line = LineSpec(0.1, wavelength=CIRC, locations=AXLES_AND_FLOOR, resonance=(3.0, 0.1))
    out = _outcome(an, [line], seconds=120.0)
    assert out.kinds() == {'wheel_eccentricity', 'resonance'}
    (f,) = [f for f in an.bank.all_findings() if f.kind == 'resonance']
    assert f.mode_frequency == 3.0
    assert f.mode_kind == 'carbody_bounce'
    v_cross = 3.0 * CIRC  # the order-1 line meets 3 Hz at v = f lambda (m/s)
    assert f.speed_min <= v_cross * 1.05
    assert f.speed_max >= v_cross * 0.95
    assert f.frequency == pytest.approx(3.0, rel=0.1)


def test_the_same_line_without_amplification_is_no_resonance() -> None:
    an = Analyzer(rolling_radius=R, modes=[BODY_MODE])
    out = _outcome(an, [LineSpec(0.3, wavelength=CIRC, locations=AXLES_AND_FLOOR)], seconds=120.0)
    assert 'resonance' not in out.kinds()


def test_three_minutes_of_noise_give_no_finding() -> None:
    an = Analyzer(rolling_radius=R, modes=[BODY_MODE])
    out = drive(an, run(180.0, ramp(10, 30, 180.0), [], seed=7))
    assert out.findings == []
    assert 'measured' not in an.bank.root_causes()
    status = out.last.detector_status if out.last else {}
    assert {s.level for s in status.values()} == {'OK'}


def test_a_wavelength_between_ribs_and_circumference_is_undecided() -> None:
    an = Analyzer(rolling_radius=R)
    out = _outcome(an, [LineSpec(0.3, wavelength=1.626, locations=AXLES_AND_FLOOR)])
    root = an.bank.root_causes()['measured']
    assert root.verdict == 'undecided'
    assert {r.kind for r in root.ranked} == {'wheel_eccentricity', 'periodic_track'}
    assert all(r.confidence < 0.7 for r in root.ranked)
    assert {'wheel_eccentricity', 'periodic_track'} <= out.kinds()
    assert all('undecided' in f.summary for f in out.findings if f.state == 'active')


def test_without_a_rolling_radius_the_wheel_detectors_are_disabled() -> None:
    an = Analyzer(rolling_radius=None)
    out = _outcome(an, [LineSpec(0.3, wavelength=CIRC, locations=AXLES_AND_FLOOR)], seconds=40.0)
    assert 'wheel_eccentricity' not in out.kinds()
    assert out.last is not None
    assert out.last.detector_status['measured/wheel_eccentricity'].message.startswith('disabled')
    assert out.last.root_causes['measured'].verdict == 'unexplained'  # 1.652 m is no seed track spacing


def test_the_second_wheel_order_is_a_polygon() -> None:
    an = Analyzer(rolling_radius=R, track_spacings={})
    out = _outcome(an, [LineSpec(0.3, wavelength=CIRC / 3, locations=AXLES_AND_FLOOR)], seconds=60.0)
    assert out.kinds() == {'wheel_polygon'}
    (f,) = an.bank.all_findings()
    assert f.label == 'order 3'
    assert f.order == pytest.approx(3.0, abs=0.03)


def test_alarm_clears_once_after_the_signature_goes_and_does_not_chatter() -> None:
    an = Analyzer(rolling_radius=R)
    line = LineSpec(0.3, wavelength=CIRC, locations=AXLES_AND_FLOOR, end_s=40.0)
    out = drive(an, run(70.0, ramp(10, 20, 70.0), [line]))
    states = [(f.state, f.stamp_ns) for f in out.findings]
    assert [s for s, _ in states].count('cleared') == 1
    cleared_at = next(t for s, t in states if s == 'cleared')
    assert all(t < cleared_at for s, t in states if s == 'active')  # never raised again
    clear_delay_s = (cleared_at - (T0 + 40 * 10**9)) / 1e9
    assert an.config.detector.stale_s <= clear_delay_s <= an.config.detector.stale_s + 6


def test_a_jump_back_in_time_resets_the_findings() -> None:
    an = Analyzer(rolling_radius=R)
    line = LineSpec(0.3, wavelength=CIRC, locations=AXLES_AND_FLOOR)
    drive(an, run(30.0, ramp(10, 20, 30.0), [line]))
    assert an.bank.active_findings()
    quiet = drive(an, run(20.0, ramp(20, 20, 1.0), [], seed=3))  # the clock starts again at T0
    assert an.resets >= 1
    assert quiet.findings == []
    assert an.bank.active_findings() == []


def test_seed_000_measured_frequencies_cannot_separate_wheel_from_ribs() -> None:
    # Synthetic steps whose line frequencies are the *measured* dominant frequencies of seed 000
    # (car-body floor, 1.73 / 2.58 / 3.48 / 4.27 / 5.08 Hz at 10 / 15 / 20 / 25 / 30 km/h).
    # lambda = v / f scatters over 1.596-1.640 m: between the ribs (1.6 m) and the rolling
    # circumference 2 pi 0.263 = 1.652 m. With the speed known to 1 %, the honest verdict is
    # undecided (seed 000 needed new wheels to decide).
    speeds = [10.0, 15.0, 20.0, 25.0, 30.0]
    freqs = [1.73, 2.58, 3.48, 4.27, 5.08]
    step = 12.0
    lines = [
        LineSpec(0.3, frequency=f, locations=AXLES_AND_FLOOR, start_s=i * step, end_s=(i + 1) * step)
        for i, f in enumerate(freqs)
    ]
    an = Analyzer(rolling_radius=R, track_spacings={'ribs': 1.6})
    drive(an, run(step * len(speeds), steps(speeds, step), lines))
    root = an.bank.root_causes()['measured']
    assert root.several_speeds
    assert 1.59 < root.wavelength < 1.65
    assert root.verdict == 'undecided'
    assert {r.label for r in root.ranked} == {'order 1', 'ribs (1.6 m)'}


def test_a_line_reaching_a_mode_at_the_top_speed_is_a_one_sided_resonance() -> None:
    # Synthetic, seed-001-like: the order-1 line rises onto a 3.0 Hz mode at the end of the
    # ramp (10 -> 18.5 km/h: 1.68 -> 3.11 Hz) and is never seen above it.
    an = Analyzer(rolling_radius=R, modes=[BODY_MODE, Mode(3.3, 'carbody_pitch', 'close but further')])
    line = LineSpec(0.1, wavelength=CIRC, locations=AXLES_AND_FLOOR, resonance=(3.0, 0.1))
    drive(an, run(90.0, ramp(10, 18.5, 90.0), [line]))
    res = [f for f in an.bank.all_findings() if f.kind == 'resonance' and f.state == 'active']
    assert [f.mode_kind for f in res] == ['carbody_bounce']  # the peak belongs to the closer mode
    assert 'reaches' in res[0].summary
    two_sided = Analyzer(rolling_radius=R, modes=[BODY_MODE])
    drive(two_sided, run(120.0, ramp(10, 30, 120.0), [line]))
    (crossed,) = [f for f in two_sided.bank.all_findings() if f.kind == 'resonance']
    assert 'crosses' in crossed.summary
    assert crossed.confidence > res[0].confidence


def test_the_f2_growth_at_the_axle_boxes_is_no_resonance() -> None:
    # Synthetic: an order-1 line whose acceleration grows as f^2 (2 mm-like eccentricity),
    # only at the axle boxes, rising to a 3.0 Hz mode at the top speed: no amplification.
    an = Analyzer(rolling_radius=R, modes=[BODY_MODE])
    line = LineSpec(0.03, wavelength=CIRC, locations={'bogie1/axle1': 1.0, 'bogie1/axle2': 1.0}, growth=2.0)
    out = drive(an, run(90.0, ramp(10, 18.5, 90.0), [line]))
    assert 'wheel_eccentricity' in out.kinds()
    assert 'resonance' not in out.kinds()
