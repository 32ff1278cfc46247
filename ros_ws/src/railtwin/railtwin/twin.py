"""The twin as a stream: what ``sim_node`` runs, free of ROS.

A :class:`Twin` holds the effective preset (file values plus what-if overrides), the streaming
simulator (:func:`~railtwin.dynamics.coupled.simulator_for`: the linear modal one, or the coupled
train-beam one of the straddle preset; for a nonlinear preset the
:class:`~railtwin.dynamics.nonlinear.NonlinearSimulator`, same contract), and turns each due block
of the run it follows (:class:`~railtwin.follow.BlockSlot`) and the vehicle speed at its samples
into one ``AccelBlock`` per layout location and an odometry sample. Parameter changes are validated
when they are proposed and take effect at the next block, without a gap in the sample index and
without losing the model's state; a restart (the followed run jumped back) begins a new stream at
index 0.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from railtwin.blocks import AccelBlock
from railtwin.dynamics import (
    ConstantSpeed,
    Param,
    Preset,
    RampSpeed,
    RecordedSpeed,
    StepSpeed,
    default_excitation,
    load_preset,
)
from railtwin.dynamics.coupled import StreamSimulator, simulator_for, validate
from railtwin.dynamics.scenarios import per_axle_oor
from railtwin.dynamics.speed import SpeedProfile
from railtwin.dynamics.vehicles import NONLINEAR_MODELS
from railtwin.errors import PresetError, RailtwinError
from railtwin.follow import BlockSlot, FloatArray
from railtwin.layout import Layout
from railtwin.odometry import OdomSample

if TYPE_CHECKING:
    from railtwin.dynamics.nonlinear import NonlinearSimulator
    from railtwin.dynamics.nonlinear.route import Route
from railtwin.units import kmh_to_mps

Value = float | str


@dataclass(frozen=True)
class TwinOutput:
    """What one block of the twin produces.

    Attributes:
        blocks: One block per layout location (unmodelled channels listed as unavailable).
        odom: Distance and speed at the block's first sample.
    """

    blocks: dict[str, AccelBlock]
    odom: OdomSample


class Twin:
    """A preset, its overrides and the simulator that streams it.

    Args:
        preset: Preset name or TOML path.
        overrides: Start-up what-ifs, ``{'secondary.stiffness': 0.3e6}`` or ``['k=v', ...]``.
        layout: The sensor layout of the output blocks.
        sample_rate: Output sampling rate (Hz).
        seed: Seed of the random parts (irregularity phases, sensor noise).
        per_axle: Give the out-of-roundness per axle (the same excitation; a calibration's
            per-axle values can then be applied as changes: ``dynamics.scenarios.per_axle_oor``).

    Raises:
        PresetError: Unknown preset, unknown key or impossible value (named).
    """

    def __init__(
        self,
        preset: str,
        overrides: Mapping[str, Value] | Sequence[str] = (),
        *,
        layout: Layout,
        sample_rate: float = 2000.0,
        seed: int = 0,
        per_axle: bool = False,
        route: Route | None = None,
    ) -> None:
        self.route = route
        self._base = per_axle_oor(load_preset(preset)) if per_axle else load_preset(preset)
        self.preset = self._base.with_overrides(overrides)
        self.layout = layout
        self.sample_rate = sample_rate
        self.seed = seed
        self._pending: Preset | None = None
        self.changes = 0
        self._sim = self._new_simulator()

    @property
    def parameters(self) -> list[Param]:
        """Every effective parameter (key, value, unit, source)."""
        return list(self.preset.params.values())

    def propose(self, changes: Mapping[str, Value]) -> Preset:
        """Validate changes against the effective preset (raises PresetError); nothing applied."""
        pending = self._pending or self.preset
        candidate = pending.with_overrides(dict(changes))
        validate(candidate)  # the same validation as --set (and the coupled system's own build)
        return candidate

    def apply(self, changes: Mapping[str, Value]) -> None:
        """Validate and queue changes; they take effect at the next block."""
        self._pending = self.propose(changes)

    def restart(self) -> None:
        """Begin a new stream (index 0, model at rest in its static state)."""
        self._apply_pending()
        self._sim = self._new_simulator()

    def step(self, slot: BlockSlot, speeds: FloatArray) -> TwinOutput:
        """Simulate one due block at the given speeds (m/s, one per sample)."""
        if self._pending is not None:
            self._apply_pending(update=True)
        if self._sim.next_index != slot.first_index:
            msg = f'twin: block starts at sample {slot.first_index}, simulator is at {self._sim.next_index}'
            raise RailtwinError(msg)
        sim_block = self._sim.step(slot.times_s.size, np.asarray(speeds, dtype=np.float64))
        blocks = sim_block.to_accel_blocks(self.layout, slot.stamp_ns, slot.first_index)
        odom = OdomSample(slot.stamp_ns, float(sim_block.distance[0]), float(sim_block.speed[0]))
        return TwinOutput(blocks=blocks, odom=odom)

    def _apply_pending(self, *, update: bool = False) -> None:
        if self._pending is None:
            return
        self.preset, self._pending = self._pending, None
        self.changes += 1
        if update:
            self._sim.update(self.preset, default_excitation(self.preset, seed=self.seed))

    def _new_simulator(self) -> StreamSimulator | NonlinearSimulator:
        if self.route is not None and self.preset.model not in NONLINEAR_MODELS:
            msg = f'route {self.route.origin}: preset {self.preset.name} is a vertical model without curves'
            raise PresetError(msg)
        if self.preset.model in NONLINEAR_MODELS:  # lift-off, guide contacts, lateral DOFs
            from railtwin.dynamics.nonlinear import NonlinearSimulator  # noqa: PLC0415  # numba only here
            from railtwin.dynamics.nonlinear.presets import build_nonlinear  # noqa: PLC0415

            return NonlinearSimulator(
                build_nonlinear(self.preset, self.route),
                default_excitation(self.preset, seed=self.seed),
                sample_rate=self.sample_rate,
                seed=self.seed,
            )
        # The straddle preset runs its train and beams as one system (beam.coupling).
        return simulator_for(
            self.preset,
            default_excitation(self.preset, seed=self.seed),
            sample_rate=self.sample_rate,
            seed=self.seed,
        )


def speed_profile(
    kind: str,
    *,
    speed_kmh: float,
    end_kmh: float = 0.0,
    ramp_s: float = 0.0,
    steps_kmh: Sequence[float] = (),
    step_s: float = 0.0,
) -> SpeedProfile:
    """A speed profile from the simple descriptions a node parameter can hold (km/h, s).

    ``constant`` at ``speed_kmh``; ``ramp`` from ``speed_kmh`` to ``end_kmh`` over ``ramp_s``;
    ``steps``: each of ``steps_kmh`` held ``step_s``, joined by ramps of ``ramp_s``.
    """
    if kind == 'constant':
        return ConstantSpeed(kmh_to_mps(speed_kmh))
    if kind == 'ramp':
        if not ramp_s > 0:
            msg = f'ramp speed profile needs a ramp duration > 0 s, not {ramp_s}'
            raise RailtwinError(msg)
        return RampSpeed(kmh_to_mps(speed_kmh), kmh_to_mps(end_kmh), 0.0, ramp_s)
    if kind == 'steps':
        if not steps_kmh or not step_s > 0 or ramp_s < 0:
            msg = 'steps speed profile needs speeds and a step duration > 0 s (ramps >= 0 s)'
            raise RailtwinError(msg)
        v = kmh_to_mps(np.asarray(steps_kmh, dtype=np.float64))
        starts = np.arange(v.size) * (step_s + ramp_s)
        if ramp_s == 0:
            return StepSpeed(starts, v)
        # Breakpoints: each step's start and end, linear in between (the ramps).
        return RecordedSpeed(np.column_stack([starts, starts + step_s]).ravel(), np.repeat(v, 2))
    msg = f'unknown speed profile {kind!r} (expected constant, ramp or steps)'
    raise RailtwinError(msg)
