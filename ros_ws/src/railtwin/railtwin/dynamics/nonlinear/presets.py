"""Which presets run in the nonlinear engine, and their builders."""

from __future__ import annotations

from collections.abc import Callable

from railtwin.dynamics.nonlinear.engine import NonlinearModel
from railtwin.dynamics.nonlinear.micro_suspended import build_micro_suspended
from railtwin.dynamics.nonlinear.route import Route
from railtwin.dynamics.params import Preset
from railtwin.dynamics.vehicles import NONLINEAR_MODELS

#: Model name (the preset's ``model``) -> builder of its nonlinear model (the route: None for
#: the preset's own ``route.*``).
NONLINEAR_BUILDERS: dict[str, Callable[[Preset, Route | None], NonlinearModel]] = {
    'micro_suspended_monorail': build_micro_suspended,
}


def is_nonlinear(preset: Preset) -> bool:
    """True when the preset's model is a nonlinear one (it streams in the nonlinear engine)."""
    return preset.model in NONLINEAR_MODELS


def build_nonlinear(preset: Preset, route: Route | None = None) -> NonlinearModel:
    """The nonlinear model of a preset (raises KeyError for a linear one: see ``is_nonlinear``).

    ``route`` replaces the preset's one-curve route (a route file, ``Route.from_csv``).
    """
    return NONLINEAR_BUILDERS[preset.model](preset, route)
