"""The coupled straddle train on its track beams: throughput, and the same model by ``solve_ivp``.

The preset's 4-car train with its spans in the state (two-way vehicle-bridge interaction,
:mod:`railtwin.dynamics.coupled`) at seed 002's 43 km/h with the preset's excitation (class A
roughness, finger plates), 2 kHz output of the 13 sensor locations, streamed in 1 s blocks:

- real-time factor on one core (process CPU time, every OpenBLAS limited to one thread);
- in the same run, the same equations (:meth:`CoupledSystem.reference_derivative`: dense numpy,
  one state per span instead of the reused slots) integrated by ``scipy.integrate.solve_ivp``
  (RK45, rtol 1e-8) over a shorter span from the same state, with the same track inputs (those
  of the samples, where the RK4 stages lie; linear in between for solve_ivp's own stages): the
  maximum deviation of the 13 outputs relative to their peak, and the speed-up per simulated
  second;
- memory: tracemalloc peak of the streamed run for two durations (flat = bounded memory).

Not a test; ``bench/run.py`` calls :func:`run_straddle_benchmark`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from dynamics import one_blas_thread
from railtwin.dynamics import load_preset
from railtwin.dynamics.coupled import CoupledSimulator
from railtwin.units import kmh_to_mps
from scipy.integrate import solve_ivp
from streaming import stream_memory_peak, timed_stream

RATE = 2000.0
BLOCK = 2000
SPEED = kmh_to_mps(43)
STREAMED_S = 60.0
REFERENCE_S = 1.5
MEMORY_S = (10.0, 40.0)


def _streamed(seconds: float) -> dict[str, float]:
    sim = CoupledSimulator.from_preset(load_preset('straddle_monorail'), sample_rate=RATE)
    sim.step(BLOCK, SPEED)  # warm-up: compiles (or loads) the stepping loop, static start
    return timed_stream(sim, seconds=seconds, speed=SPEED, rate=RATE, block=BLOCK)


def _reference(seconds: float) -> dict[str, Any]:
    """RK4 stream against solve_ivp on the same coupled equations, from the same state."""
    preset = load_preset('straddle_monorail')
    sim = CoupledSimulator.from_preset(preset, sample_rate=RATE)
    sim.step(BLOCK, SPEED)  # leave the static start behind: a state with motion in it
    problem = sim.reference_problem(round(seconds * RATE), SPEED)
    started = time.process_time()
    block = sim.step(problem.t.size - 1, SPEED)
    rk4_cpu = time.process_time() - started
    t = problem.t
    started = time.process_time()
    sol = solve_ivp(
        problem.rhs,
        (0.0, t[-1]),
        problem.x0,
        method='RK45',
        t_eval=t[1:],
        rtol=1e-8,
        atol=1e-12,
        max_step=2 * t[1],
    )
    ivp_cpu = time.process_time() - started
    ref = problem.outputs(sol.y)
    peak = np.max(np.abs(ref), axis=0)
    deviation = float(np.max(np.abs(block.accel - ref) / peak))
    return {
        'simulated_s': seconds,
        'solver': 'RK45 rtol 1e-8, max_step 1 ms',
        'rk4_cpu_s': round(rk4_cpu, 4),
        'solve_ivp_cpu_s': round(ivp_cpu, 3),
        'speed_up': round(ivp_cpu / rk4_cpu, 1),
        'max_deviation_rel_peak': deviation,
        'solve_ivp_status': sol.message,
    }


def _memory(seconds: float) -> float:
    sim = CoupledSimulator.from_preset(load_preset('straddle_monorail'), sample_rate=RATE)
    sim.step(BLOCK, SPEED)
    return round(stream_memory_peak(sim, seconds=seconds, speed=SPEED, rate=RATE, block=BLOCK) / 2**20, 2)


def run_straddle_benchmark() -> dict[str, Any]:
    """The coupled straddle train: real-time factor, solve_ivp comparison, memory."""
    with one_blas_thread() as libs:
        streamed = _streamed(STREAMED_S)
        reference = _reference(REFERENCE_S)
        memory = {f'{s:g}_s_mib': _memory(s) for s in MEMORY_S}
    return {
        'case': '4-car straddle train on 22 m spans, two-way coupling, 43 km/h, 2 kHz, 13 locations, y and z',
        'blas_libraries_limited_to_one_thread': libs,
        'target_real_time_factor': 100,
        'streamed': streamed,
        'solve_ivp': reference,
        'memory_peak': memory,
    }
