"""Rate ladders of the DDS benchmarks: climb until a rung fails, then refine below the failure.

A rung is one trial at one rate (a multiple of real time), sustained for at least
``SUSTAIN_S`` seconds of wall time so that the reliable queues (at most a fraction of a second
of data at these rates) cannot absorb a shortfall. The ladder doubles the rate from ``start``
until a rung fails (when the first rung fails, it halves the rate until one passes), then tries
``REFINE`` finer rungs spaced geometrically between the last rung that passed and the first
that failed, from the bottom up, stopping at the first failure among them. The figure is the
highest rate that passed; ``first_failed_rate`` is the lowest that failed above it. A ladder
that reaches ``ceiling`` without failing says so (``reached_ceiling``: the figure is then a
lower bound).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

#: Wall time each rung is sustained (s).
SUSTAIN_S = 10.0
#: Finer rungs between the last pass and the first failure.
REFINE = 3
#: Halvings tried below a first rung that fails.
DESCENT = 6


def climb(
    trial: Callable[[float], dict[str, Any]], start: float, ceiling: float, *, target: float | None = None
) -> dict[str, Any]:
    """Run the ladder; ``trial(rate)`` returns a dict with a boolean ``passed``."""
    trials: list[dict[str, Any]] = []

    def passes(rung: float) -> bool:
        trials.append(trial(rung))
        return bool(trials[-1]['passed'])

    best, failed = 0.0, math.inf
    rate = start
    while rate <= ceiling:
        if not passes(rate):
            failed = rate
            break
        best = rate
        rate *= 2.0
    rate = start / 2.0
    while best == 0 and rate >= start / 2.0**DESCENT:  # the first rung failed: halve until one passes
        if passes(rate):
            best = rate
        else:
            failed = rate
            rate /= 2.0
    if math.isfinite(failed) and best > 0:
        ratio = failed / best
        for k in range(1, REFINE + 1):
            rung = round(best * ratio ** (k / (REFINE + 1)), 3)
            if not passes(rung):
                failed = rung
                break
            best = rung
    out: dict[str, Any] = {
        'max_rate_x_realtime': best,
        'first_failed_rate': failed if math.isfinite(failed) else None,
        'reached_ceiling': not math.isfinite(failed),
        'sustained_wall_s_per_rung': SUSTAIN_S,
        'trials': trials,
    }
    if target is not None:
        out['target_x_realtime'] = target
        out['meets_target'] = best >= target
    return out
