"""Dynamics throughput: the streamed modal simulator against scipy on the same linear model.

For each preset, at the speed its seed studies:

- headline: the real-time factor of the 13-location 2 kHz simulation (every channel the model
  has: 26 for the suspended monorail with its lateral plane) streamed in blocks of
  ``BLOCK`` samples with EVERY mode of the model run (``all_modes``: where the preset's default
  excitation cannot reach some modes, an eccentricity with a different phase on every wheel is
  used so that all are reached). Beside it, labelled ``pruned``, the preset's default excitation,
  whose unreachable modes (zero modal input, zero state) are skipped, which is exact for that
  excitation; ``modes_run`` says how many ran. Wall clock and process CPU time, one BLAS thread;
- baselines on the same span, with the same inputs (the twin's basis signals, linear between
  samples: the first-order hold the twin is exact for) and the same quasi-static start: scipy's
  exact discretisation (``cont2discrete(method='foh')`` + ``dlsim``), which is also the reference
  answer, and ``solve_ivp`` RK45 and LSODA, each at the loosest rtol of a ladder whose deviation
  from the reference is within the twin's own (``equal_accuracy``), and within 1 % of the peak
  (``at_1_percent``, the twin's accuracy target). Deviation: max |y - y_ref| / max |y_ref| over
  the model's outputs;
- memory: tracemalloc peak of the streamed run for two durations (flat = constant memory).

Not a test; ``bench/run.py`` calls :func:`run_dynamics_benchmark`.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from railtwin.dynamics import (
    Excitation,
    Simulator,
    WheelOutOfRoundness,
    build_model,
    default_excitation,
    load_preset,
)
from railtwin.dynamics.modal import state_space
from railtwin.units import kmh_to_mps, mps_to_kmh
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.signal import cont2discrete, dlsim
from streaming import stream_memory_peak, timed_stream

RATE = 2000.0
BLOCK = 2000  # 1 s blocks, as a ROS node would step

#: preset -> (speed m/s, streamed seconds, RK45 seconds, memory durations s)
CASES: dict[str, tuple[float, float, float, tuple[float, float]]] = {
    'suspended_monorail': (kmh_to_mps(20), 600.0, 4.0, (60.0, 240.0)),
    'high_speed_slab_track': (kmh_to_mps(400), 120.0, 0.25, (30.0, 120.0)),
    'straddle_monorail': (kmh_to_mps(43), 120.0, 4.0, (30.0, 120.0)),
}


_SETTERS = ('scipy_openblas_set_num_threads64_', 'scipy_openblas_set_num_threads', 'openblas_set_num_threads')


def _blas_setters() -> list[tuple[Any, Any]]:
    """(set, get) pairs of every OpenBLAS loaded in this process (numpy's and scipy's)."""
    with Path('/proc/self/maps').open(encoding='utf-8') as fh:
        libs = sorted(
            {line.split()[-1] for line in fh if 'openblas' in line and line.rstrip().endswith('.so')}
        )
    pairs = []
    for lib in libs:
        handle = ctypes.CDLL(lib)
        for name in _SETTERS:
            setter = getattr(handle, name, None)
            getter = getattr(handle, name.replace('set_', 'get_'), None)
            if setter is not None and getter is not None:
                pairs.append((setter, getter))
                break
    return pairs


@contextlib.contextmanager
def one_blas_thread() -> Iterator[int]:
    """Run on one core: every loaded OpenBLAS limited to one thread (restored afterwards)."""
    pairs = _blas_setters()
    before = [int(get()) for _, get in pairs]
    for setter, _ in pairs:
        setter(1)
    try:
        yield len(pairs)
    finally:
        for (setter, _), n in zip(pairs, before, strict=True):
            setter(n)


def _all_modes_excitation(name: str) -> Excitation:
    """An excitation that reaches every mode of the preset's model.

    Eccentricity with a different phase on every running wheel, and the guiding track's
    alignment where the vehicle has guide wheels (a bogie's yaw couples to them only).
    """
    model = build_model(load_preset(name))
    n = model.n_wheels
    amp = load_preset(name).value('excitation.oor.amplitude') or 1e-3
    # Phases 2 pi frac(i phi), phi the golden ratio: no subset of them cancels in a mode's input, as
    # evenly spaced ones do (the bounce modes would get none).
    golden = (1.0 + math.sqrt(5.0)) / 2.0
    wheels = Excitation(
        tuple(
            WheelOutOfRoundness(1, amp, 2.0 * math.pi * ((i * golden) % 1.0), wheels=(i,)) for i in range(n)
        )
    )
    if not model.contacts_on('y'):
        return wheels
    guided = load_preset(name, ['alignment.spectrum=iso8608', 'excitation.oor.amplitude=0'])
    return wheels.plus(*default_excitation(guided).components)


def _streamed(
    name: str, speed: float, seconds: float, excitation: Excitation | None = None
) -> dict[str, float]:
    preset = load_preset(name)
    excitation = default_excitation(preset) if excitation is None else excitation
    sim = Simulator(build_model(preset), excitation, sample_rate=RATE)
    active = int(np.sum(~sim._bound.silent))  # noqa: SLF001  # reported: modes actually run
    sim.step(BLOCK, speed)  # warm-up: first block builds the quasi-static start
    return {
        **timed_stream(sim, seconds=seconds, speed=speed, rate=RATE, block=BLOCK),
        'modes_run': active,
        'modes_total': int(sim._bound.silent.size),  # noqa: SLF001
    }


def _memory(name: str, speed: float, seconds: float) -> int:
    preset = load_preset(name)
    sim = Simulator(build_model(preset), default_excitation(preset), sample_rate=RATE)
    return stream_memory_peak(sim, seconds=seconds, speed=speed, rate=RATE, block=BLOCK)


def _inputs(
    model: Any, excitation: Excitation, seconds: float, speed: float
) -> tuple[Any, np.ndarray, np.ndarray]:
    """The twin's block over ``seconds`` and the inputs it used, [u; u'] per sample."""
    sim = Simulator(model, excitation, sample_rate=RATE)
    block = sim.step(round(seconds * RATE), speed)
    fresh = Simulator(model, excitation, sample_rate=RATE)
    evaluators = fresh._bound.evaluators  # noqa: SLF001  # the bench reads the simulator's inputs
    w = np.sum([e.matrix @ e.basis(block.distance, block.speed) for e in evaluators], axis=0)
    nd = len(model.dofs)
    q0 = np.linalg.solve(model.K, model.Kw @ w[: len(model.contacts), 0])  # quasi-static start
    return block, np.asarray(w), np.concatenate([q0, np.zeros(nd)])


def _exact(model: Any, w: np.ndarray, x0: np.ndarray) -> tuple[np.ndarray, float]:
    """The exact discretisation of scipy with a first-order hold (cont2discrete 'foh' + dlsim)."""
    A, B = state_space(model)
    nd = len(model.dofs)
    S = model.output_matrix()
    # Accelerations, plus gravity along a tilted sensor (the lateral channels: Model.tilt_matrix).
    C = S @ A[nd:] + np.hstack([model.tilt_matrix(), np.zeros((S.shape[0], nd))])
    D = S @ B[nd:]
    started = time.perf_counter()
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, D), 1.0 / RATE, method='foh')
    # cont2discrete's foh state is xi = x - G u with G = the third block of its matrix
    # exponential (scipy's own construction, repeated here to start from the same x0).
    n, m, dt = x0.size, B.shape[1], 1.0 / RATE
    em = np.zeros((n + 2 * m, n + 2 * m))
    em[:n, :n], em[:n, n : n + m], em[n : n + m, n + m :] = A * dt, B * dt, np.eye(m)
    x0d = x0 - expm(em)[:n, n + m :] @ w[:, 0]
    _, y, _ = dlsim((Ad, Bd, Cd, Dd, 1.0 / RATE), w.T, x0=x0d)
    return np.asarray(y), time.perf_counter() - started


def _deviation(y: np.ndarray, ref: np.ndarray) -> float:
    peak = float(np.max(np.abs(ref)))
    return float(np.max(np.abs(y - ref))) / peak if peak > 0 else 0.0


def _ivp(
    model: Any, w: np.ndarray, x0: np.ndarray, t: np.ndarray, *, method: str, rtol: float
) -> tuple[np.ndarray, float, int]:
    """solve_ivp of x' = A x + B w(t), w linear between samples (the same first-order hold)."""
    A, B = state_space(model)
    nd = len(model.dofs)
    n = w.shape[1]

    def rhs(tt: float, x: np.ndarray) -> np.ndarray:
        f = (tt - t[0]) * RATE
        i = min(max(int(f), 0), n - 2)
        frac = f - i
        return np.asarray(A @ x + B @ (w[:, i] + frac * (w[:, i + 1] - w[:, i])))

    scale = max(float(np.max(np.abs(x0))), 1e-6)
    started = time.perf_counter()
    options: dict[str, Any] = {'jac': lambda _t, _x: A} if method in {'LSODA', 'Radau', 'BDF'} else {}
    sol = solve_ivp(
        rhs, (t[0], t[-1]), x0, method=method, rtol=rtol, atol=rtol * 1e-3 * scale, t_eval=t, **options
    )
    wall = time.perf_counter() - started
    acc = (A @ sol.y + B @ w[:, : sol.y.shape[1]])[nd:]
    return model.output_matrix() @ acc + model.tilt_matrix() @ sol.y[:nd], wall, int(sol.nfev)


#: rtol ladder of the solver baselines, loose to tight: the first that meets the deviation is used.
RTOLS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)


def _tuned(
    model: Any, w: np.ndarray, x0: np.ndarray, t: np.ndarray, *, ref: np.ndarray, method: str, target: float
) -> dict[str, Any]:
    """The loosest rtol of RTOLS at which ``method`` is within ``target`` of the exact answer."""
    tried = []
    for rtol in RTOLS:
        y, wall, nfev = _ivp(model, w, x0, t, method=method, rtol=rtol)
        dev = _deviation(y, ref)
        tried.append({'rtol': rtol, 'deviation': dev, 'wall_s': round(wall, 3)})
        if dev <= target:
            return {'rtol': rtol, 'deviation': dev, 'wall_s': round(wall, 3), 'nfev': nfev, 'tried': tried}
    return {'rtol': None, 'deviation': None, 'wall_s': None, 'met': False, 'tried': tried}


def _baselines(name: str, speed: float, seconds: float, excitation: Excitation) -> dict[str, Any]:
    """The twin and every baseline on the same span, inputs and start; deviations from the exact answer."""
    model = build_model(load_preset(name))
    block, w, x0 = _inputs(model, excitation, seconds, speed)
    y_twin = block.accel.T
    ref, exact_wall = _exact(model, w, x0)
    ref = ref.T
    twin_dev = _deviation(y_twin, ref)
    # The twin on the same span, timed alone (best of three: the span is short).
    walls = []
    for _ in range(3):
        sim = Simulator(model, excitation, sample_rate=RATE)
        left = round(seconds * RATE)
        started = time.perf_counter()
        while left > 0:  # blocks of BLOCK samples, the last one shorter (a span under 1 s too)
            sim.step(min(BLOCK, left), speed)
            left -= BLOCK
        walls.append(time.perf_counter() - started)
    twin_wall = min(walls)
    # Equal accuracy: the solvers are held to the twin's own deviation from the exact answer,
    # floored at 1e-6 of the peak (the twin is exact to round-off, about 1e-14, which no
    # adaptive solver reaches in reasonable time); and, as the looser case, to the twin's 1 %
    # accuracy target.
    target = max(twin_dev, 1e-6)
    out: dict[str, Any] = {
        'span_s': seconds,
        'reference': 'scipy.signal cont2discrete(method="foh") + dlsim: exact for inputs linear '
        'between samples',
        'twin_wall_s': round(twin_wall, 6),
        'twin_deviation_from_exact': twin_dev,
        'exact_discretisation_wall_s': round(exact_wall, 3),
        'speedup_vs_exact_discretisation': round(exact_wall / twin_wall, 1),
        'solver_target_deviation': target,
    }
    for method in ('RK45', 'LSODA'):
        for label, goal in (('equal_accuracy', target), ('at_1_percent', 0.01)):
            tuned = _tuned(model, w, x0, block.time, ref=ref, method=method, target=goal)
            if tuned.get('wall_s'):
                tuned['speedup_of_twin'] = round(tuned['wall_s'] / twin_wall, 1)
            out[f'{method.lower()}_{label}'] = tuned
    return out


#: preset -> span (s) of the baseline comparison (RK45 at tight tolerances is slow).
BASELINE_SPAN = {'suspended_monorail': 4.0, 'high_speed_slab_track': 0.5, 'straddle_monorail': 4.0}


def run_dynamics_benchmark() -> dict[str, Any]:
    """Real-time factors (every mode run, and the pruned case beside), baselines and memory."""
    report: dict[str, Any] = {
        'block_samples': BLOCK,
        'sample_rate_hz': RATE,
        'load_average_1min_at_start': round(os.getloadavg()[0], 2),
        'targets': {
            'suspended_monorail': 'RTF >= 2000 (every mode run), >= 100x faster than RK45 at equal accuracy '
            '(set for the vertical model); with its lateral plane (issue 16): RTF >= 1000, every mode run',
            'high_speed_slab_track': 'RTF >= 100',
            'straddle_monorail': 'with its lateral plane (issue 16): RTF >= 1000, every mode run',
            'memory': 'flat as the duration grows',
        },
        'headline': 'realtime factors with every mode of the model run (an excitation that reaches all '
        'modes); the pruned entries run the preset default excitation, whose unreachable modes '
        'are skipped (exact for it)',
    }
    with one_blas_thread() as limited:
        report['blas_libraries_limited_to_one_thread'] = limited
        for name, (speed, seconds, _, durations) in CASES.items():
            preset = load_preset(name)
            pruned = _streamed(name, speed, seconds)
            everything = _all_modes_excitation(name) if pruned['modes_run'] < pruned['modes_total'] else None
            headline = _streamed(name, speed, seconds, everything) if everything is not None else pruned
            memory = {f'tracemalloc_peak_bytes_{d:g}s': _memory(name, speed, d) for d in durations}
            report[name] = {
                'speed_kmh': round(mps_to_kmh(speed), 3),
                'all_modes': {
                    'excitation': 'eccentricity, phase 2 pi frac(i golden ratio) on wheel i, and ISO 8608 '
                    'class A '
                    'alignment where there are guide wheels (every mode reached)'
                    if everything is not None
                    else list(default_excitation(preset).description),
                    **headline,
                },
                'pruned': {'excitation': list(default_excitation(preset).description), **pruned},
                'baselines_all_modes': _baselines(
                    name, speed, BASELINE_SPAN[name], everything or default_excitation(preset)
                ),
                **memory,
            }
        target = report['suspended_monorail']
        rk = target['baselines_all_modes']['rk45_equal_accuracy']
        target['meets_target'] = bool(
            target['all_modes']['realtime_factor_cpu'] >= 2000  # noqa: PLR2004
            and (rk.get('speedup_of_twin') or 0) >= 100  # noqa: PLR2004
        )
        target['meets_lateral_target'] = bool(target['all_modes']['realtime_factor_cpu'] >= 1000)  # noqa: PLR2004
        slab = report['high_speed_slab_track']
        slab['meets_target'] = bool(slab['all_modes']['realtime_factor_cpu'] >= 100)  # noqa: PLR2004
        straddle = report['straddle_monorail']
        straddle['meets_target'] = bool(straddle['all_modes']['realtime_factor_cpu'] >= 1000)  # noqa: PLR2004
    return report


if __name__ == '__main__':
    import json

    print(json.dumps(run_dynamics_benchmark(), indent=2))
