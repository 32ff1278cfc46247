"""Wheel or track from the axle-box phases (``railtwin.analysis.axlephase``).

The runs are SYNTHETIC (tests/railtwin/analysis/synth.py): a speed line of wavelength 1.626 m,
between the 1.6 m ribs and the 1.652 m rolling circumference of seed 000, which the wavelength
alone leaves undecided. A track feature reaches the four axles of the suspended monorail with
the phases k x_a of their places; eccentric wheels with phases of their own.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from railtwin.analysis.axlephase import MODEL_SIGMA_DEG, PhaseEvidence
from railtwin.analysis.engine import Analyzer
from railtwin.dynamics import Preset, axle_positions, build_model, load_preset
from railtwin.dynamics.excitation import Harmonics
from railtwin.dynamics.freq import line_response
from railtwin.units import kmh_to_mps

from tests.railtwin.analysis.synth import AXLES_X, LineSpec, drive, ramp, run, track_phases

R = 0.263  # seed 000's rolling radius (m): 2 pi r = 1.652 m
BETWEEN = 1.626  # m: 1.6 % from both candidates, within their uncertainty
LOCATIONS = (*AXLES_X, 'floor/mid')
GAINS = {**dict.fromkeys(AXLES_X, 1.0), 'floor/mid': 0.5}


def _root(phases: dict[str, float], *, axles: dict[str, float] | None = AXLES_X, seed: int = 0) -> Analyzer:
    an = Analyzer(rolling_radius=R, track_spacings={'ribs': 1.6}, axle_positions=axles)
    line = LineSpec(0.3, wavelength=BETWEEN, locations=GAINS, phases=phases)
    drive(an, run(60.0, ramp(10, 30, 60.0), [line], locations=LOCATIONS, seed=seed))
    return an


def _evidence(an: Analyzer) -> PhaseEvidence:
    ev = an.bank.root_causes()['measured'].axle_phase
    assert ev is not None
    return ev


def test_without_the_axle_places_the_wavelength_alone_is_undecided() -> None:
    an = _root(track_phases(BETWEEN), axles=None)
    root = an.bank.root_causes()['measured']
    assert root.verdict == 'undecided'
    assert root.axle_phase is None


def test_a_track_feature_is_told_by_its_axle_delays() -> None:
    an = _root(track_phases(BETWEEN))
    root = an.bank.root_causes()['measured']
    assert root.verdict == 'periodic_track'
    assert [r.label for r in root.ranked] == ['ribs (1.6 m)']
    ev = _evidence(an)
    assert ev.log_factor > math.log(100.0)
    assert {p.location for p in ev.phases} == set(AXLES_X) - {ev.phases[0].reference}
    for p in ev.phases:  # the measured phase is the planted k (x_a - x_ref), within 3 sigma
        planted = math.degrees(2 * math.pi * p.offset_m / BETWEEN)
        assert abs((p.measured_deg - planted + 180) % 360 - 180) < 3 * p.sigma_deg + 1.0
        assert p.coherence > 0.9
    assert 'as a track feature would give' in root.summary
    # the detectors' findings say the same: only the track finding is left, with the phases
    found = {f.kind: f for f in an.bank.active_findings()}
    assert set(found) == {'periodic_track'}
    assert 'axle-box phases' in found['periodic_track'].summary


def test_eccentric_wheels_in_phase_are_the_wheel() -> None:
    an = _root(dict.fromkeys(AXLES_X, 0.0))  # seed 000: every wheel eccentric with no phase difference
    root = an.bank.root_causes()['measured']
    assert root.verdict == 'wheel_eccentricity'
    assert _evidence(an).log_factor < -math.log(100.0)
    assert 'not what a track feature would give' in root.summary


def test_eccentric_wheels_of_random_phase_are_the_wheel() -> None:
    rng = np.random.default_rng(11)
    phases = {loc: float(rng.uniform(0, 2 * math.pi)) for loc in AXLES_X}
    track = track_phases(BETWEEN)
    ref = min(AXLES_X)
    residuals = [
        abs((phases[a] - phases[ref] - (track[a] - track[ref]) + math.pi) % (2 * math.pi) - math.pi)
        for a in AXLES_X
        if a != ref
    ]
    assert max(residuals) > math.radians(45)  # the draw is not by chance a track pattern
    an = _root(phases, seed=3)
    assert an.bank.root_causes()['measured'].verdict == 'wheel_eccentricity'


def test_one_axle_box_gives_no_phase_evidence() -> None:
    an = _root(track_phases(BETWEEN), axles={'bogie1/axle1': 3.7})
    root = an.bank.root_causes()['measured']
    assert root.axle_phase is None
    assert root.verdict == 'undecided'


@pytest.mark.parametrize(
    ('preset', 'speeds_kmh', 'wavelengths'),
    [
        ('suspended_monorail', (10, 20, 30, 40), (0.8, 1.6, 1.652)),
        ('straddle_monorail', (20, 43, 60), (1.0, 2.0, 6.0)),
        ('high_speed_slab_track', (200, 300, 400), (0.65, 1.3, 2.9)),
    ],
)
def test_the_twins_axle_boxes_follow_their_own_wheels(
    preset: str, speeds_kmh: tuple[float, ...], wavelengths: tuple[float, ...]
) -> None:
    # The geometry is the prediction (k (x_a - x_ref)) only if each axle box moves with its own
    # wheel: the twin's frequency response to a track feature checks it, with the suspension
    # as the preset has it and with its secondary stiffness and damping each 30 % off.
    for k_scale, c_scale in ((1.0, 1.0), (0.7, 0.7), (0.7, 1.3), (1.3, 0.7), (1.3, 1.3)):
        eff = _scaled(preset, k_scale, c_scale)
        model = build_model(eff)
        places = axle_positions(eff)
        assert len(places) >= 2
        points = {(o.location, o.axis): o.point for o in model.outputs}
        ref = min(places)
        for lam in wavelengths:
            k = 2 * math.pi / lam
            lines = Harmonics(np.array([k]), np.exp(1j * k * model.contact_x)[None, :].astype(complex))
            v = kmh_to_mps(np.asarray(speeds_kmh, dtype=float))
            y = {loc: line_response(model, lines, v, model.vector(points[loc, 'z']))[:, 0] for loc in places}
            for loc, x in places.items():
                geometry = np.exp(1j * k * (x - places[ref]))
                departure = np.degrees(np.abs(np.angle(y[loc] * np.conj(y[ref]) * np.conj(geometry))))
                assert np.all(departure <= 1.25 * MODEL_SIGMA_DEG), (preset, lam, loc, departure)


def _scaled(preset: str, stiffness: float, damping: float) -> Preset:
    base = load_preset(preset)
    return load_preset(
        preset,
        [
            f'secondary.stiffness={stiffness * base.value("secondary.stiffness")}',
            f'secondary.damping={damping * base.value("secondary.damping")}',
        ],
    )
