"""Benchmark section ``nonlinear``: the micro-suspended monorail (seed 003) in the nonlinear engine.

Case: Pacejka driving tyres, guide and stable wheels across their clearance, the R 12 m right
curve at 15 km/h (AW0) with its transitions and the class-A profile, 2 kHz output, streamed in
1 s blocks as sim_node steps. Targets (issue 16): >= 200x real time on one core; >= 20x faster
than ``solve_ivp`` Radau (rtol 1e-6) on the same model and inputs at < 1 % deviation of the
peak; memory flat as the duration grows. The baseline runs in the same process, on the same
sampled inputs (linear between samples, as the engine sees them).
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np
from railtwin.dynamics import default_excitation, load_preset
from railtwin.dynamics.nonlinear import NonlinearBlock, NonlinearSimulator
from railtwin.dynamics.nonlinear.micro_suspended import build_micro_suspended
from railtwin.units import kmh_to_mps
from scipy.integrate import solve_ivp
from streaming import stream_memory_peak, timed_stream

RATE = 2000.0
BLOCK = 2000
SPEED = kmh_to_mps(15)
#: Output peaks below this (m/s^2) are not compared (channels the case does not excite).
SILENT = 1e-6
OVERRIDES = ['route.start=1.0']  # the curve entry 0.24 s after the start: the baseline sees it


def _simulator() -> NonlinearSimulator:
    preset = load_preset('micro_suspended_monorail', OVERRIDES)
    return NonlinearSimulator(build_micro_suspended(preset), default_excitation(preset), sample_rate=RATE)


def _streamed(seconds: float) -> dict[str, Any]:
    sim = _simulator()
    sim.step(1, SPEED)  # the static start and the compiled kernel's first call
    lifted = 0

    def count_lifted(block: NonlinearBlock) -> None:
        nonlocal lifted
        lifted += int(np.sum(block.force('bogie1.wheel1L') == 0.0))

    timing = timed_stream(sim, seconds=seconds, speed=SPEED, rate=RATE, block=BLOCK, each=count_lifted)
    return {**timing, 'substeps_per_sample': sim.substeps, 'samples_front_left_wheel_lifted': lifted}


def _memory(seconds: float) -> int:
    sim = _simulator()
    sim.step(1, SPEED)
    return stream_memory_peak(sim, seconds=seconds, speed=SPEED, rate=RATE, block=BLOCK)


def _baseline(seconds: float, engine_s_per_s: float) -> dict[str, Any]:
    """Radau (rtol 1e-6) on the same model and sampled inputs; peak deviations of the outputs."""
    sim = _simulator()
    n = round(seconds * RATE)
    block = sim.step(n, SPEED)
    model = sim.model
    system = model.system
    t = block.time
    W, F = sim._inputs(block.distance, block.speed, t)  # noqa: SLF001  # the inputs the engine used
    F = F - system.constant_force
    minv = system.packed.minv
    nd = system.n

    def rhs(tt: float, x: np.ndarray) -> np.ndarray:
        f = tt * RATE
        i = min(int(f), n - 2)
        frac = f - i
        w = W[i] + frac * (W[i + 1] - W[i])
        fe = F[i] + frac * (F[i + 1] - F[i])
        g, _ = system.force(x[:nd], x[nd:], w, fe, SPEED)
        return np.concatenate([x[nd:], g * minv])

    assert block.displacement is not None
    x0 = np.concatenate([block.displacement[0], np.zeros(nd)])
    started = time.perf_counter()
    sol = solve_ivp(rhs, (t[0], t[-1]), x0, method='Radau', rtol=1e-6, atol=1e-10, t_eval=t)
    ivp_s = time.perf_counter() - started
    acc = np.array([rhs(tt, x)[nd:] for tt, x in zip(t, sol.y.T, strict=True)])
    y_ivp = acc @ model.output_matrix().T
    if model.frame is not None:  # the lateral channels' specific force, as the engine reads it
        y_ivp += model.frame(block.distance, block.speed, sol.y[:nd].T)
    y_sim = block.accel
    peak_ivp = np.max(np.abs(y_ivp), axis=0)
    peak_sim = np.max(np.abs(y_sim), axis=0)
    live = peak_ivp > SILENT
    peak_dev = float(np.max(np.abs(peak_sim[live] - peak_ivp[live]) / peak_ivp[live]))
    pointwise = float(np.max(np.abs(y_sim - y_ivp)[:, live] / peak_ivp[live]))
    names = system.element_names
    wheel = names.index('bogie1.wheel1R')
    fo = np.array(
        [system.force(x[:nd], x[nd:], W[k], F[k], SPEED)[1][wheel, 0] for k, x in enumerate(sol.y.T)]
    )
    wheel_dev = abs(float(block.force('bogie1.wheel1R').max()) - float(fo.max())) / float(fo.max())
    return {
        'radau_simulated_s': seconds,
        'radau_wall_s': round(ivp_s, 3),
        'radau_nfev': int(sol.nfev),
        'radau_njev': int(sol.njev),
        'speedup_vs_radau': round((ivp_s / seconds) / engine_s_per_s, 1),
        'max_peak_deviation_rel': peak_dev,
        'max_pointwise_deviation_rel_peak': pointwise,
        'front_right_wheel_peak_force_deviation_rel': wheel_dev,
        'channels_compared': int(live.sum()),
    }


def run_nonlinear_benchmark() -> dict[str, Any]:
    """Real-time factor, the Radau baseline and memory of the nonlinear engine (JSON-able)."""
    streamed = _streamed(10.0)
    per_s = streamed['wall_s'] / streamed['simulated_s']
    baseline = _baseline(1.0, per_s)
    memory = {f'tracemalloc_peak_bytes_{d:g}s': _memory(d) for d in (5.0, 20.0)}
    return {
        'case': 'micro_suspended_monorail AW0, R 12 m right curve at 15 km/h, class-A profile, '
        'Pacejka tyres, guide and stable wheels',
        'block_samples': BLOCK,
        'sample_rate_hz': RATE,
        'load_average_1min_at_start': round(os.getloadavg()[0], 2),
        'targets': 'RTF >= 200 on one core; >= 20x faster than Radau rtol 1e-6 at < 1 % peak deviation; '
        'memory flat',
        **streamed,
        **baseline,
        **memory,
        # Memory flat: the longer run peaks within 10 % of the shorter one.
        'meets_target': bool(
            streamed['realtime_factor_cpu'] >= 200  # noqa: PLR2004  # the issue's figures
            and baseline['speedup_vs_radau'] >= 20  # noqa: PLR2004
            and baseline['max_peak_deviation_rel'] < 0.01  # noqa: PLR2004
            and memory['tracemalloc_peak_bytes_20s'] <= 1.1 * memory['tracemalloc_peak_bytes_5s']
        ),
    }


if __name__ == '__main__':
    import json

    print(json.dumps(run_nonlinear_benchmark(), indent=2))
