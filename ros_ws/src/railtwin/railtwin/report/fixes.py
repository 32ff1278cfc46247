"""What would fix it: the ranked mitigations of ``railtwin mitigate`` as the report shows them.

The candidates, their evaluation along the recorded speed history and their ranking are
``railtwin.calibration.mitigate.rank_fixes`` (one truth for the terminal, ``railtwin mitigate``
and the report); this module only turns a :class:`~railtwin.calibration.mitigate.Ranking` into
rows for a person: each fix with the highest floor RMS and Sperling Wz over the run's speeds
before and after, and the run-weighted RMS.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from railtwin.errors import RailtwinError

if TYPE_CHECKING:  # the solver and the presets load scipy.signal and numba: only when ranking
    from railtwin.calibration.mitigate import Ranking


@dataclass(frozen=True)
class Fix:
    """One ranked fix and its predicted effect.

    Attributes:
        label: What to do, for a person.
        overrides: Preset changes that model it (``--set key=value``), or the speed band avoided.
        basis: Why it is a candidate (seed, formula or stated assumption).
        location: Sensor location of the prediction.
        axis: Vehicle axis of the prediction.
        speed_kmh: Speed of the highest RMS without the fix (km/h).
        rms_before: Highest steady-state RMS over the run's speeds without the fix (m/s^2).
        rms_after: Highest with the fix (m/s^2).
        wz_before: Sperling Wz at the worst speed without the fix (1).
        wz_after: With the fix (1).
        rms_run_before: RMS over the run (time-weighted) without the fix (m/s^2).
        rms_run_after: With the fix (m/s^2).
        score_pct: The ranking key (mean of the reductions, %).
    """

    label: str
    overrides: dict[str, object]
    basis: str
    location: str
    axis: str
    speed_kmh: float
    rms_before: float
    rms_after: float
    wz_before: float
    wz_after: float
    rms_run_before: float = math.nan
    rms_run_after: float = math.nan
    score_pct: float = math.nan

    @property
    def reduction(self) -> float:
        """1 - after / before of the highest RMS (1); NaN when nothing to reduce."""
        return 1.0 - self.rms_after / self.rms_before if self.rms_before > 0 else math.nan

    def as_dict(self) -> dict[str, object]:
        """Plain record for JSON."""
        return {**vars(self), 'reduction': self.reduction}

    @property
    def what_if(self) -> str:
        """The change for a person: ``secondary.stiffness=3e+05``, or the speed band avoided."""
        parts = []
        for key, value in self.overrides.items():
            if isinstance(value, list | tuple) and len(value) == 2:  # noqa: PLR2004  # a (low, high) band
                parts.append(f'avoid {value[0]:.1f}-{value[1]:.1f} km/h (operating restriction)')
            elif isinstance(value, float):
                parts.append(f'{key}={value:g}')
            else:
                parts.append(f'{key}={value}')
        return ' '.join(parts)

    @property
    def change(self) -> str:
        """Change of the worst RMS: ``-95 %`` (``+0 %`` when unchanged)."""
        pct = round(-100 * self.reduction) if math.isfinite(self.reduction) else 0
        return f'{pct:+d} %'


def from_ranking(ranking: Ranking) -> list[Fix]:
    """The report's rows of a ranking, best first."""
    base = ranking.baseline
    return [
        Fix(
            label=f.name,
            overrides=dict(f.changes),
            basis=f.description,
            location=ranking.location,
            axis='z',
            speed_kmh=base.worst_speed_kmh,
            rms_before=base.rms_worst,
            rms_after=f.rms_worst,
            wz_before=base.wz_worst,
            wz_after=f.wz_worst,
            rms_run_before=base.rms_run,
            rms_run_after=f.rms_run,
            score_pct=f.score_pct,
        )
        for f in sorted(ranking.fixes, key=lambda f: f.rank)
    ]


def ranked_fixes(
    preset_name: str, overrides: Sequence[str], bag: Path | str, location: str = 'floor/mid'
) -> tuple[list[Fix], str]:
    """The ranked fixes of a preset along a bag's recorded speeds, and where they come from.

    Falls back to ``floor/mid`` when the twin does not predict ``location``; without odometry in
    the bag there is no speed history and no fix (the reason is returned).

    Raises:
        RailtwinError: The preset cannot be loaded.
    """
    from railtwin.calibration.mitigate import rank_fixes, speed_history  # noqa: PLC0415
    from railtwin.dynamics import load_preset  # noqa: PLC0415

    preset = load_preset(preset_name, list(overrides))
    try:
        history = speed_history(bag)
    except RailtwinError as err:
        return [], f'no fix predicted: {err}'
    try:
        ranking = rank_fixes(preset, history, location=location)
    except RailtwinError:  # the twin does not model that channel: the mid-floor one
        ranking = rank_fixes(preset, history, location='floor/mid')
    source = (
        f'ranked mitigations of the preset {preset_name} (railtwin mitigate: the frequency-domain '
        f'solver along the recorded speeds); offending mode: {ranking.offending_mode}'
    )
    if ranking.not_evaluated:
        source += f'; not evaluated: {"; ".join(ranking.not_evaluated)}'
    return from_ranking(ranking), source
