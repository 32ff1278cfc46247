"""What would fix it: candidate fixes evaluated on the (calibrated) twin along a speed history.

For the report and other callers::

    from railtwin.calibration.mitigate import rank_fixes, speed_history
    from railtwin.dynamics import load_preset
    history = speed_history('bags/suspended_monorail_reference')      # or SpeedHistory(speeds, seconds)
    ranking = rank_fixes(load_preset('calibrated.toml'), history)     # location='floor/mid' by default
    ranking.baseline            # a Fix: the twin as it is
    ranking.fixes               # list[Fix], best first (rank 1 ...)
    ranking.as_dict()           # JSON-serialisable (dataclasses.asdict of everything)

Each :class:`Fix` is JSON-serialisable (``dataclasses.asdict``): its name, the parameter changes
(preset keys and values, or ``speed_band_avoided_kmh``), the predicted floor RMS and Sperling
Wz at its worst speed and over the run, and their reductions in % against the twin as it is.

Method: the steady-state response (frequency domain, :func:`railtwin.dynamics.freq.sweep`) at
every speed bin of the recorded history, weighted by the time spent there. Over the run:
RMS = sqrt(sum_b t_b rms_b^2 / sum_b t_b) (the run's mean square); Wz = (sum_b t_b Wz_b^10 /
sum_b t_b)^(1/10) (the tenth-power mean, the same combination the index uses over lines). The
worst speed is the speed bin of the history where that fix's RMS is largest. Ranking: by the
mean of the four reductions (RMS and Wz, worst speed and run).

Candidates (each stated with its range and source):

- wheel renewal: out-of-roundness down to ``RENEWED_RESIDUAL`` on every wheel (seed 000 section
  4: renewing the wheels removed the 20 km/h peak);
- secondary stiffness: seed 000's own 0.3 MN/m case (section 3.4), and half the current value;
- secondary damping: half and twice the current value (seed 000 Fig. 12(b): damping helps below
  the resonance and hurts above it, so both directions are tried);
- an absorber tuned to the offending mode (seed 001's design rule), where the preset models one;
  otherwise it is listed in ``not_evaluated`` with the reason;
- a speed band to avoid: the run without the speeds within ``AVOID_HALF_WIDTH`` of the offending
  mode's crossing speed (an operating restriction, not a parameter).

The offending mode is the mode that carries most of the floor response at the worst speed of
the twin as it is (:func:`railtwin.dynamics.freq.modal_contributions`: the model's input and
output matrices), so a mode the wheels cannot drive or the channel cannot see is never blamed.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from railtwin.bag.reader import BagReader
from railtwin.campaign.studies import Mapper, serial_map
from railtwin.dynamics.freq import modal_contributions, sweep
from railtwin.dynamics.modal import Mode
from railtwin.dynamics.model import FloatArray
from railtwin.dynamics.params import Preset, Value
from railtwin.dynamics.scenarios import default_excitation, wheels_renewed
from railtwin.dynamics.vehicles import build_model
from railtwin.errors import RailtwinError
from railtwin.units import kmh_to_mps, mps_to_kmh

#: Residual out-of-roundness after renewing the wheels (m). Assumption: 0.1 mm, a usual
#: re-profiling tolerance on radial run-out; the seed gives no figure.
RENEWED_RESIDUAL = 1e-4
#: Seed 000 section 3.4: with 0.3 MN/m secondary stiffness the abnormal vibration disappears.
SEED000_SECONDARY = 0.3e6
#: Half width of the avoided speed band around the crossing speed (m/s): 2.5 km/h.
AVOID_HALF_WIDTH = kmh_to_mps(2.5)
#: Width of the speed bins of the history (m/s): 0.5 km/h.
BIN_WIDTH = kmh_to_mps(0.5)
#: Slowest speed counted (m/s): standstill and creeping carry no wheel order worth ranking.
MIN_SPEED = kmh_to_mps(1.0)


@dataclass(frozen=True)
class SpeedHistory:
    """Time spent at each speed.

    Attributes:
        speeds: Bin speeds (m/s).
        seconds: Time in each bin (s).
        source: Where the history comes from.
    """

    speeds: FloatArray
    seconds: FloatArray
    source: str = ''


@dataclass(frozen=True)
class Fix:
    """One candidate fix and its predicted effect.

    Attributes:
        name: Short name.
        description: What is changed, with its source or assumption.
        changes: Preset keys and new values (``speed_band_avoided_kmh`` for a speed band).
        worst_speed_kmh: Speed of the largest floor RMS with the fix.
        rms_worst: Floor RMS there (m/s^2).
        wz_worst: Sperling Wz there.
        rms_run: Floor RMS over the run (m/s^2).
        wz_run: Sperling Wz over the run.
        reduction_rms_worst_pct: 100 (1 - rms_worst / baseline rms_worst).
        reduction_wz_worst_pct: Same for Wz.
        reduction_rms_run_pct: Same for the run RMS.
        reduction_wz_run_pct: Same for the run Wz.
        score_pct: Mean of the four reductions (the ranking key).
        rank: 1 = best; 0 for the baseline.
    """

    name: str
    description: str
    changes: dict[str, Value | list[float]]
    worst_speed_kmh: float
    rms_worst: float
    wz_worst: float
    rms_run: float
    wz_run: float
    reduction_rms_worst_pct: float = 0.0
    reduction_wz_worst_pct: float = 0.0
    reduction_rms_run_pct: float = 0.0
    reduction_wz_run_pct: float = 0.0
    score_pct: float = 0.0
    rank: int = 0


@dataclass(frozen=True)
class Ranking:
    """Ranked fixes.

    Attributes:
        preset: Preset name.
        location: Sensor location judged.
        offending_mode: The mode nearest the worst speed (kind, undamped Hz, crossing km/h).
        baseline: The twin as it is.
        fixes: Candidates, best first.
        not_evaluated: Candidates the preset cannot express, with the reason.
        history: Where the speed history comes from.
    """

    preset: str
    location: str
    offending_mode: str
    baseline: Fix
    fixes: list[Fix]
    not_evaluated: list[str] = field(default_factory=list)
    history: str = ''

    def as_dict(self) -> dict[str, object]:
        """Plain JSON-serialisable record."""
        return asdict(self)


def speed_history(path: Path | str, topic: str = '/measured/odom') -> SpeedHistory:
    """Time spent per speed bin, from a bag's odometry.

    Raises:
        RailtwinError: No odometry topic, or no time above ``MIN_SPEED``.
    """
    bag = Path(path)
    with BagReader(bag) as reader:
        if topic not in reader.topics:
            msg = f'{bag}: no speed history (no topic {topic})'
            raise RailtwinError(msg)
        samples = list(reader.odometry(topic))
    if len(samples) < 2:  # noqa: PLR2004
        msg = f'{bag}: the speed history on {topic} has fewer than two samples'
        raise RailtwinError(msg)
    t = np.array([s.stamp_ns for s in samples], dtype=np.float64) / 1e9
    v = np.abs(np.array([s.speed for s in samples]))
    return history_from_samples(t, v, str(bag))


def history_from_samples(time_s: FloatArray, speed: FloatArray, source: str = '') -> SpeedHistory:
    """Bin a speed signal (s, m/s) into ``BIN_WIDTH`` bins weighted by time."""
    dt = np.diff(time_s)
    mid = 0.5 * (speed[1:] + speed[:-1])
    keep = mid >= MIN_SPEED
    if not keep.any():
        msg = f'{source}: the speed history never exceeds {mps_to_kmh(MIN_SPEED):g} km/h'
        raise RailtwinError(msg)
    index = np.floor(mid[keep] / BIN_WIDTH + 0.5).astype(np.int64)
    seconds: FloatArray = np.bincount(index, weights=dt[keep]).astype(np.float64)
    used = np.flatnonzero(seconds > 0)
    return SpeedHistory(used.astype(np.float64) * BIN_WIDTH, seconds[used], source)


@dataclass(frozen=True)
class Candidate:
    """A fix to evaluate: a name, what it is (with its source), and its parameter changes."""

    name: str
    description: str
    changes: dict[str, Value]


def _evaluate(preset: Preset, history: SpeedHistory, location: str, cand: Candidate) -> Fix:
    name, description, changes = cand.name, cand.description, cand.changes
    candidate = preset.with_overrides(changes) if changes else preset
    model = build_model(candidate)
    result = sweep(model, default_excitation(candidate), history.speeds, location)
    return _summary(name, description, dict(changes), history, rms=result.rms, wz=result.sperling)


def _summary(
    name: str,
    description: str,
    changes: dict[str, Value | list[float]],
    history: SpeedHistory,
    *,
    rms: FloatArray,
    wz: FloatArray,
) -> Fix:
    w = history.seconds
    k = int(np.argmax(rms))
    return Fix(
        name=name,
        description=description,
        changes=changes,
        worst_speed_kmh=mps_to_kmh(float(history.speeds[k])),
        rms_worst=float(rms[k]),
        wz_worst=float(wz[k]),
        rms_run=float(np.sqrt(np.sum(w * rms**2) / np.sum(w))),
        wz_run=float((np.sum(w * wz**10) / np.sum(w)) ** 0.1),
    )


def _against(fix: Fix, base: Fix) -> Fix:
    def red(new: float, old: float) -> float:
        return 100.0 * (1.0 - new / old) if old > 0 else 0.0

    reductions = (
        red(fix.rms_worst, base.rms_worst),
        red(fix.wz_worst, base.wz_worst),
        red(fix.rms_run, base.rms_run),
        red(fix.wz_run, base.wz_run),
    )
    return Fix(
        **{
            **asdict(fix),
            'reduction_rms_worst_pct': reductions[0],
            'reduction_wz_worst_pct': reductions[1],
            'reduction_rms_run_pct': reductions[2],
            'reduction_wz_run_pct': reductions[3],
            'score_pct': float(np.mean(reductions)),
        }
    )


def offending_mode(preset: Preset, speed: float, location: str = 'floor/mid') -> Mode:
    """The mode that carries most of ``location``'s response at ``speed`` (m/s).

    Raises:
        RailtwinError: The model does not predict the location, or the excitation is empty.
    """
    model = build_model(preset)
    points = {o.location: o.point for o in model.outputs if o.axis == 'z'}
    if location not in points:
        msg = f'preset {preset.name} does not predict {location} z'
        raise RailtwinError(msg)
    lines = default_excitation(preset).harmonics(model)
    if lines.wavenumber.size == 0:
        msg = f'preset {preset.name}: no periodic excitation to attribute'
        raise RailtwinError(msg)
    ranked = [(m, c) for m, c in modal_contributions(model, lines, speed, model.vector(points[location]))]
    return ranked[0][0]


def _secondary_candidates(preset: Preset) -> list[Candidate]:
    """Changes of the secondary suspension: seed 000's stiffness, and halving or doubling."""
    k_sec, c_sec = preset.value('secondary.stiffness'), preset.value('secondary.damping')
    return [
        Candidate(
            'secondary stiffness 0.3 MN/m',
            'seed 000 section 3.4: the abnormal low-speed vibration disappears at 0.3 MN/m',
            {'secondary.stiffness': SEED000_SECONDARY},
        ),
        Candidate(
            'secondary stiffness x0.5',
            f'half the current {k_sec:.3g} N/m',
            {'secondary.stiffness': 0.5 * k_sec},
        ),
        Candidate(
            'secondary damping x0.5',
            f'half the current {c_sec:.3g} N s/m',
            {'secondary.damping': 0.5 * c_sec},
        ),
        Candidate(
            'secondary damping x2', f'twice the current {c_sec:.3g} N s/m', {'secondary.damping': 2.0 * c_sec}
        ),
    ]


def rank_fixes(
    preset: Preset,
    history: SpeedHistory,
    *,
    location: str = 'floor/mid',
    extra: Sequence[Candidate] = (),
    map_fn: Mapper[Candidate, Fix] = serial_map,
) -> Ranking:
    """Evaluate and rank the candidate fixes (module docstring) on ``preset`` along ``history``.

    Args:
        preset: The (calibrated) twin.
        history: Time spent per speed.
        location: Sensor location judged (vertical).
        extra: More candidates.
        map_fn: How the candidates are evaluated: in this process, or one task each on a Dask
            cluster (:func:`railtwin.campaign.studies.mapper`); the same numbers either way.

    Raises:
        RailtwinError: The model does not predict ``location``, or a candidate's change is invalid.
    """
    model = build_model(preset)
    base_sweep = sweep(model, default_excitation(preset), history.speeds, location)
    base = _summary('as is', 'the twin as it is', {}, history, rms=base_sweep.rms, wz=base_sweep.sperling)
    radius = model.rolling_radius
    worst_v = kmh_to_mps(base.worst_speed_kmh)
    mode = offending_mode(preset, worst_v, location)
    v_cross = 2 * math.pi * radius * mode.frequency_hz
    offending = (
        f'{mode.label} ({mode.kind}, {mode.frequency_hz:.2f} Hz undamped), '
        f'crossing at {mps_to_kmh(v_cross):.1f} km/h'
    )
    candidates: list[Candidate] = []
    renewed = dict(wheels_renewed(preset, RENEWED_RESIDUAL).params)
    changes_renew = {
        k: renewed[k].value for k in preset.keys_under('excitation.oor') if k.endswith('amplitude')
    }
    candidates.append(
        Candidate(
            'wheel renewal',
            (
                f'out-of-roundness down to {RENEWED_RESIDUAL * 1e3:g} mm on every wheel (assumption: a '
                're-profiling tolerance; seed 000 section 4: the 20 km/h peak disappears after '
                'renewing the wheels)'
            ),
            changes_renew,
        )
    )
    not_evaluated: list[str] = []
    if preset.has('secondary.stiffness') and preset.has('secondary.damping'):
        candidates += _secondary_candidates(preset)
    else:
        not_evaluated.append(f'secondary suspension changes: preset {preset.name} has no secondary.* stage')
    if preset.has('absorber.enabled'):
        candidates.append(
            Candidate(
                f'absorber tuned to {mode.frequency_hz:.1f} Hz',
                f"seed 001 design: the absorber's own frequency at the offending mode ({mode.kind}), "
                f'mass ratio {preset.value("absorber.mass_ratio"):g}, '
                f'damping ratio {preset.value("absorber.damping_ratio"):g}',
                {
                    'absorber.enabled': 1.0,
                    'absorber.tuning': 'seed001',
                    'absorber.target_frequency': mode.frequency_hz,
                },
            )
        )
    else:
        not_evaluated.append(
            f'absorber tuned to {mode.frequency_hz:.2f} Hz: preset {preset.name} models no absorber '
            '(only the '
            'high-speed slab-track preset has axle-box absorbers)'
        )
    candidates += list(extra)
    fixes = map_fn(functools.partial(_evaluate, preset, history, location), candidates)
    # A speed band to avoid: the run without the bins near the crossing.
    outside = np.abs(history.speeds - v_cross) > AVOID_HALF_WIDTH
    if outside.any() and not outside.all():
        sub = SpeedHistory(history.speeds[outside], history.seconds[outside], history.source)
        lo, hi = mps_to_kmh(v_cross - AVOID_HALF_WIDTH), mps_to_kmh(v_cross + AVOID_HALF_WIDTH)
        fixes.append(
            _summary(
                f'avoid {lo:.1f}-{hi:.1f} km/h',
                f'operating restriction: no running within {mps_to_kmh(AVOID_HALF_WIDTH):g} km/h '
                'of the crossing speed',
                {'speed_band_avoided_kmh': [float(lo), float(hi)]},
                sub,
                rms=base_sweep.rms[outside],
                wz=base_sweep.sperling[outside],
            )
        )
    judged = sorted((_against(f, base) for f in fixes), key=lambda f: -f.score_pct)
    ranked = [Fix(**{**asdict(f), 'rank': i + 1}) for i, f in enumerate(judged)]
    return Ranking(
        preset=preset.name,
        location=location,
        offending_mode=offending,
        baseline=base,
        fixes=ranked,
        not_evaluated=not_evaluated,
        history=history.source,
    )
