"""``calibrate``: from a recording and a preset to a calibrated preset, with its evidence.

Steps (each in its own module):

1. order tracking of every vertical channel against the recorded distance
   (:mod:`railtwin.calibration.ordertrack`), and the effective rolling radius from the order
   line itself;
2. the fit of the dynamic parameters and of the wheels' out-of-roundness in the frequency
   domain (:mod:`railtwin.calibration.fit`);
3. the check of the calibrated twin with the time-domain simulator on the recorded speed
   history, order-tracked like the recording;
4. the comparison before and after, per channel and speed bin, and the resonance speed of
   the floor's order-1 amplitude (measured, twin before, twin after).

The calibrated preset (:func:`railtwin.calibration.presetfile.write_preset`) is an ordinary
preset file: every command and node takes its path where a preset name goes.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from railtwin.calibration.fit import FitResult, fit
from railtwin.calibration.mitigate import offending_mode
from railtwin.calibration.ordertrack import (
    WINDOW_S,
    ComplexArray,
    FloatArray,
    OrderTrack,
    RadiusEstimate,
    SpeedBins,
    identify_radius,
    speed_bins,
    track_bag,
)
from railtwin.dynamics.freq import line_response
from railtwin.dynamics.modal import modal_analysis
from railtwin.dynamics.params import Param, Preset
from railtwin.dynamics.scenarios import axle_names, default_excitation
from railtwin.dynamics.simulate import Simulator
from railtwin.dynamics.vehicles import build_model
from railtwin.errors import RailtwinError
from railtwin.records import PlainRecord
from railtwin.units import kmh_to_mps, mps_to_kmh

#: Windows a speed bin needs to be a plateau row of the comparison (4 s).
PLATEAU_WINDOWS = 20
#: Coherence below which a measured order line is not a line.
MIN_LINE_COHERENCE = 0.5
#: Rolling radius match of the written preset (m).
_RADIUS_TOL = 1e-9
#: Bins of the time-domain check and of the recording within this are the same bin (m/s).
_SAME_BIN = 0.1
#: Speed bins of the measured resonance speed (m/s): 0.5 km/h, two windows (0.4 s) each.
_FINE_BIN = kmh_to_mps(0.5)
#: Speed grid step for the resonance speed of the twin (m/s).
_FINE_STEP = kmh_to_mps(0.05)

Progress = Callable[[str], None]


@dataclass(frozen=True)
class Row(PlainRecord):
    """One channel in one speed bin: measured order 1 against the twin before and after.

    Attributes:
        location: Sensor location.
        channel: Layout channel.
        speed_kmh: Mean speed of the bin.
        windows: Demodulation windows in the bin.
        status: ``ok``, ``not_modelled``, ``too_few_windows`` or ``low_coherence``.
        measured: Measured order-1 amplitude (m/s^2).
        coherence: Steadiness of the measured line in the bin (0..1).
        before: Twin amplitude before calibration (m/s^2).
        after: Twin amplitude after calibration, frequency domain (m/s^2).
        after_time_domain: After calibration, time-domain simulation order-tracked (m/s^2).
        ratio_before: before / measured.
        ratio_after: after / measured.
        frequency_error_before: Twin - measured order-1 frequency (Hz).
        frequency_error_after: Same after calibration (Hz).
    """

    location: str
    channel: int
    speed_kmh: float
    windows: int
    status: str
    measured: float
    coherence: float
    before: float
    after: float
    after_time_domain: float
    ratio_before: float
    ratio_after: float
    frequency_error_before: float
    frequency_error_after: float


@dataclass(frozen=True)
class ResonanceSpeeds(PlainRecord):
    """Speed of the largest order-1 amplitude at one location (km/h).

    Attributes:
        location: Sensor location.
        measured: From the measured bins (parabolic peak over neighbouring bins).
        before: Twin before calibration (fine speed grid, frequency domain).
        after: Twin after calibration.
        mode_hz: Undamped frequency of the mode that carries the calibrated twin's response at
            its peak (modal contributions through the input and output matrices).
        mode_kind: That mode's kind.
        damping_ratio: That mode's damping ratio.
    """

    location: str
    measured: float
    before: float
    after: float
    mode_hz: float
    mode_kind: str
    damping_ratio: float


@dataclass(frozen=True, eq=False)
class Calibration:
    """Everything ``railtwin calibrate`` found.

    Attributes:
        bag: The recording.
        prior: The preset before calibration.
        radius: Effective rolling radius from the order line.
        bins: Measured order-1 bins at that radius.
        result: The fit (its ``preset`` carries the identified values).
        calibrated: The calibrated preset (rolling radius and per-axle excitation included).
        rows: Comparison per channel and bin.
        resonance: Resonance speeds at the floor locations.
        crossed_modes: Modes of the calibrated twin whose crossing speeds lie in the run.
        notes: Findings worth a sentence (unmodelled channels, time-domain check).
    """

    bag: Path
    prior: Preset
    radius: RadiusEstimate
    bins: SpeedBins
    result: FitResult
    calibrated: Preset
    rows: tuple[Row, ...]
    resonance: tuple[ResonanceSpeeds, ...]
    crossed_modes: tuple[str, ...]
    notes: tuple[str, ...] = field(default=())

    def plateau_rows(self, location: str | None = None) -> list[Row]:
        """Rows of the bins with at least ``PLATEAU_WINDOWS`` windows."""
        return [r for r in self.rows if r.windows >= PLATEAU_WINDOWS and location in {None, r.location}]


def twin_amplitudes(
    preset: Preset, speeds: FloatArray, locations: Sequence[str]
) -> tuple[ComplexArray, float]:
    """The twin's order-1 complex amplitude (S, L) at the speeds, and its rolling radius (m).

    Locations the model does not predict are NaN. The order-1 line is the line at
    wavenumber 1 / r of the preset's excitation (wheel out-of-roundness of order 1).
    """
    model = build_model(preset)
    r = model.rolling_radius
    lines = default_excitation(preset).harmonics(model)
    out = np.full((speeds.size, len(locations)), np.nan + 0j)
    if lines.wavenumber.size == 0:
        return out, r
    near = np.abs(lines.wavenumber - 1.0 / r) <= 1e-9 / r
    if not near.any():
        return np.zeros((speeds.size, len(locations)), complex), r
    from railtwin.dynamics.excitation import Harmonics  # noqa: PLC0415  # a NamedTuple only

    order1 = Harmonics(np.array([1.0 / r]), lines.amplitude[near].sum(axis=0, keepdims=True))
    points = {o.location: o.point for o in model.outputs if o.axis == 'z'}
    for j, loc in enumerate(locations):
        if loc in points:
            out[:, j] = line_response(model, order1, np.abs(speeds), model.vector(points[loc]))[:, 0]
    return out, r


def calibrated_preset(result: FitResult, radius: float) -> Preset:
    """The fit's preset with the per-axle excitation and the wheel radius that gives ``radius``."""
    changes: dict[str, float | str] = {}
    P_owner = {name: g for g, name in enumerate(result.groups)}
    for axle in axle_names(8):
        group = {'axle': axle, 'bogie': axle.split('_')[0], 'all': 'all'}[result.grouping]
        c = result.excitation[P_owner[group]]
        changes[f'excitation.oor.{axle}.amplitude'] = float(abs(c))
        changes[f'excitation.oor.{axle}.phase'] = float(np.angle(1j * c))
    preset = result.preset
    for key in changes:
        if not preset.has(key):
            preset = with_new_param(preset, key, 'm' if key.endswith('amplitude') else 'rad')
    preset = preset.with_overrides(changes)
    # Wheel radius: the unloaded radius whose loaded rolling radius is the identified one
    # (the compression depends on the calibrated contact stiffness, not on the radius).
    for _ in range(3):
        model_r = build_model(preset).rolling_radius
        if abs(model_r - radius) < _RADIUS_TOL:
            break
        preset = preset.with_overrides({'wheel.radius': preset.value('wheel.radius') + radius - model_r})
    return preset


def with_new_param(preset: Preset, key: str, unit: str) -> Preset:
    """The preset with a new parameter ``key`` (value 0, source ``railtwin calibrate``)."""
    params = dict(preset.params)
    check = 'nonnegative' if unit == 'm' else 'any'
    params[key] = Param(key=key, value=0.0, unit=unit, source='railtwin calibrate', check=check)  # type: ignore[arg-type]
    return replace(preset, params=params)


def simulate_track(preset: Preset, track: OrderTrack, radius: float) -> OrderTrack:
    """The calibrated twin simulated along the recorded speed history, order-tracked alike.

    Runs the time-domain simulator (no sensor noise) at the recording's windows: every
    window of the track is one block of ``WINDOW_S`` seconds at the window's speeds.
    """
    rate = 2000.0
    per = round(WINDOW_S * rate)
    model = build_model(preset)
    sim = Simulator(model, default_excitation(preset), sample_rate=rate, noise_std=0.0)
    t_end = float(track.time[-1] + WINDOW_S)
    n_win = math.ceil(t_end / WINDOW_S)
    # The recorded speed at every sample, from the windows' mean speeds (piecewise linear).
    t_all = np.arange(n_win * per) / rate
    v_all = np.interp(t_all, track.time, np.abs(track.speed))
    locs = track.locations
    index = [sim.outputs.index((loc, 'z')) if (loc, 'z') in sim.outputs else -1 for loc in locs]
    sums = np.zeros((n_win, len(locs), 1), complex)
    dist = np.zeros(n_win)
    for w in range(n_win):
        block = sim.step(per, v_all[w * per : (w + 1) * per])
        phase = np.exp(-1j * block.distance / radius)
        for j, col in enumerate(index):
            if col >= 0:
                sums[w, j, 0] = np.mean(block.accel[:, col] * phase)
        dist[w] = float(block.distance.mean())
    centre = (np.arange(n_win) + 0.5) * WINDOW_S
    keep = np.isin(np.round(centre / WINDOW_S), np.round(track.time / WINDOW_S))
    return OrderTrack(
        source='twin (time domain)',
        radius=radius,
        orders=(1,),
        channels=track.channels,
        time=centre[keep],
        distance=dist[keep],
        speed=np.interp(centre[keep], track.time, track.speed),
        sums=sums[keep],
        counts=np.full((int(keep.sum()), len(locs)), per, np.int64),
    )


def _peak_speed(speeds: FloatArray, amp: FloatArray) -> float:
    """Speed of the largest amplitude, refined by a parabola through its neighbours (km/h)."""
    ok = np.isfinite(amp)
    if not ok.any():
        return math.nan
    s, a = speeds[ok], amp[ok]
    k = int(np.argmax(a))
    if 0 < k < s.size - 1:
        x, y = s[k - 1 : k + 2], a[k - 1 : k + 2]
        c2, c1, _ = np.polyfit(x, y, 2)
        if c2 < 0:
            v = -c1 / (2 * c2)
            if x[0] <= v <= x[2]:
                return mps_to_kmh(float(v))
    return mps_to_kmh(float(s[k]))


def calibrate(
    bag: Path | str,
    prior: Preset,
    *,
    params: Sequence[str] | None = None,
    match: str = 'magnitude',
    progress: Progress | None = None,
) -> Calibration:
    """Calibrate ``prior`` to the recording ``bag`` (module docstring).

    Raises:
        RailtwinError: No speed history, no modelled channel, unknown keys, or a run whose
            order-1 frequencies cross no mode of the preset.
    """
    say = progress or (lambda _text: None)
    path = Path(bag)
    model0 = build_model(prior)
    say('order tracking')
    track = track_bag(path, model0.rolling_radius, orders=(1, 2))
    say('rolling radius')
    radius = identify_radius(track)
    track = track.with_radius(radius.radius)
    bins = speed_bins(track, order=1)
    modelled = {o.location for o in model0.outputs if o.axis == 'z'}
    missing = [loc for loc, _ in bins.channels if loc not in modelled]
    if len(missing) == len(bins.channels):
        have = ', '.join(loc for loc, _ in bins.channels)
        msg = f'{path}: preset {prior.name} models none of the recorded channels ({have})'
        raise RailtwinError(msg)
    f_lo = float(np.min(np.abs(bins.speed))) / (2 * math.pi * radius.radius)
    f_hi = float(np.max(np.abs(bins.speed))) / (2 * math.pi * radius.radius)
    crossed = [
        m for m in modal_analysis(model0) if f_lo <= m.frequency_hz <= f_hi and m.kind != 'beam_bending'
    ]
    if not crossed:
        modes = ', '.join(f'{m.kind} {m.frequency_hz:.2f} Hz' for m in modal_analysis(model0)[:4])
        msg = (
            f"{path}: the run's order-1 frequencies ({f_lo:.2f}-{f_hi:.2f} Hz) cross no mode of preset "
            f'{prior.name} ({modes} ...): its resonance parameters cannot be identified from this run'
        )
        raise RailtwinError(msg)
    say('fit')
    result = fit(prior, bins, radius.radius, params=params, match=match)
    calibrated = calibrated_preset(result, radius.radius)
    say('time-domain check')
    td = speed_bins(simulate_track(calibrated, track, radius.radius), order=1)
    locations = tuple(loc for loc, _ in bins.channels)
    before, r_before = twin_amplitudes(prior, bins.speed, locations)
    after, r_after = twin_amplitudes(calibrated, bins.speed, locations)
    td_amp = np.full(before.shape, np.nan)
    for b, v in enumerate(bins.speed):
        k = int(np.argmin(np.abs(td.speed - v)))
        if abs(td.speed[k] - v) < _SAME_BIN:
            td_amp[b] = np.abs(td.amplitude[k])
    rows = _rows(
        bins,
        before,
        after,
        td_amp,
        r_meas=radius.radius,
        r_before=r_before,
        r_after=r_after,
        modelled=modelled,
    )
    # The resonance speed needs the ramps between plateaus: finer bins, fewer windows each.
    fine_bins = speed_bins(track, order=1, width=_FINE_BIN, min_windows=2)
    resonance = _resonances(prior, calibrated, fine_bins, locations)
    calib_modes = modal_analysis(build_model(calibrated))
    circumference_kmh = mps_to_kmh(2 * math.pi * radius.radius)
    crossed_after = tuple(
        f'{m.kind} {m.frequency_hz:.2f} Hz (zeta {m.damping_ratio:.2f}) '
        f'at {m.frequency_hz * circumference_kmh:.1f} km/h'
        for m in calib_modes
        if f_lo <= m.frequency_hz <= f_hi and m.kind != 'beam_bending'
    )
    notes = []
    if missing:
        notes.append(f'not modelled by {prior.name}, not fitted: {", ".join(missing)}')
    ok = [r for r in rows if r.status == 'ok' and r.windows >= PLATEAU_WINDOWS and r.after > 0]
    if ok:
        dev = max(abs(r.after_time_domain / r.after - 1.0) for r in ok)
        notes.append(
            f'time-domain check on the recorded speed history: within {dev:.1%} of the frequency domain'
        )
    return Calibration(
        path, prior, radius, bins, result, calibrated, rows, resonance, crossed_after, tuple(notes)
    )


def _rows(
    bins: SpeedBins,
    before: ComplexArray,
    after: ComplexArray,
    td_amp: FloatArray,
    *,
    r_meas: float,
    r_before: float,
    r_after: float,
    modelled: set[str],
) -> tuple[Row, ...]:
    out = []
    for b, v in enumerate(bins.speed):
        f_meas = abs(v) / (2 * math.pi * r_meas)
        for c, (loc, ch) in enumerate(bins.channels):
            meas = float(abs(bins.amplitude[b, c]))
            coh = float(bins.coherence[b, c])
            status = 'ok'
            if loc not in modelled:
                status = 'not_modelled'
            elif bins.windows[b] < 5:  # noqa: PLR2004  # speed_bins' minimum
                status = 'too_few_windows'
            elif coh < MIN_LINE_COHERENCE:
                status = 'low_coherence'
            good = status == 'ok'
            bef, aft = float(abs(before[b, c])), float(abs(after[b, c]))
            nan = math.nan
            out.append(
                Row(
                    location=loc,
                    channel=ch,
                    speed_kmh=mps_to_kmh(float(abs(v))),
                    windows=int(bins.windows[b]),
                    status=status,
                    measured=meas,
                    coherence=coh,
                    before=bef if loc in modelled else nan,
                    after=aft if loc in modelled else nan,
                    after_time_domain=float(td_amp[b, c]) if loc in modelled else nan,
                    ratio_before=bef / meas if good and meas > 0 else nan,
                    ratio_after=aft / meas if good and meas > 0 else nan,
                    frequency_error_before=abs(v) / (2 * math.pi * r_before) - f_meas if good else nan,
                    frequency_error_after=abs(v) / (2 * math.pi * r_after) - f_meas if good else nan,
                )
            )
    return tuple(out)


def _resonances(
    prior: Preset, calibrated: Preset, bins: SpeedBins, locations: tuple[str, ...]
) -> tuple[ResonanceSpeeds, ...]:
    out = []
    fine = np.arange(float(np.min(np.abs(bins.speed))), float(np.max(np.abs(bins.speed))) + 1e-9, _FINE_STEP)
    floor = [j for j, loc in enumerate(locations) if loc.startswith('floor/')]
    if not floor:
        return ()
    before, _ = twin_amplitudes(prior, fine, [locations[j] for j in floor])
    after, _ = twin_amplitudes(calibrated, fine, [locations[j] for j in floor])
    for i, j in enumerate(floor):
        measured = _peak_speed(np.abs(bins.speed), np.abs(bins.amplitude[:, j]))
        after_peak = _peak_speed(fine, np.abs(after[:, i]))
        # The mode that carries the twin's response there (input and output matrices).
        mode = offending_mode(calibrated, kmh_to_mps(after_peak), locations[j])
        out.append(
            ResonanceSpeeds(
                location=locations[j],
                measured=measured,
                before=_peak_speed(fine, np.abs(before[:, i])),
                after=after_peak,
                mode_hz=mode.frequency_hz,
                mode_kind=mode.kind,
                damping_ratio=mode.damping_ratio,
            )
        )
    return tuple(out)
