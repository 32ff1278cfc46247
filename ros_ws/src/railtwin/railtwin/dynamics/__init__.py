"""Vehicle-track dynamics core (ROS-free): presets, linear models, modes, excitations, solvers.

Typical use (``tests/railtwin/dynamics/test_docs.py`` runs these examples)::

    from railtwin.dynamics import Simulator, build_model, default_excitation, load_preset
    from railtwin.layout import load_layout
    from railtwin.units import kmh_to_mps

    preset = load_preset('suspended_monorail', ['secondary.stiffness=0.3e6'])
    model = build_model(preset)
    sim = Simulator(model, default_excitation(preset), sample_rate=2000.0)
    block = sim.step(2000, kmh_to_mps(20))                     # one second at 20 km/h
    blocks = block.to_accel_blocks(load_layout(), stamp_ns=0)  # one AccelBlock per location

A ROS node following a measured speed and changing parameters on the fly::

    import numpy as np

    sim = Simulator.from_preset(preset, seed=0)       # excitation follows the preset
    speeds = np.full(200, kmh_to_mps(20))             # the measured speed of each sample (m/s)
    block = sim.step(200, speeds)
    sim.update(preset.with_overrides({'secondary.stiffness': 0.3e6}))   # state kept
"""

from __future__ import annotations

from railtwin.comfort import rms, sperling, sperling_weight
from railtwin.dynamics.beam import BeamDeflection
from railtwin.dynamics.excitation import (
    CrossLevel,
    Excitation,
    Harmonics,
    PeriodicFeature,
    TrackIrregularity,
    WheelOutOfRoundness,
)
from railtwin.dynamics.freq import SweepResult, attributable_modes, axle_positions, sweep
from railtwin.dynamics.irregularity import realise
from railtwin.dynamics.modal import MODE_KINDS, Mode, ModeKind, modal_analysis
from railtwin.dynamics.model import Dof, Model, OutputPoint
from railtwin.dynamics.params import Param, Preset, PresetInfo, list_presets, load_preset
from railtwin.dynamics.scenarios import default_excitation, wheels_renewed, with_absorber, without_absorber
from railtwin.dynamics.simulate import SimBlock, Simulator
from railtwin.dynamics.speed import ConstantSpeed, RampSpeed, RecordedSpeed, StepSpeed, load_speed_profile
from railtwin.dynamics.vehicles import build_model, checked_model, rolling_radius

__all__ = [
    'MODE_KINDS',
    'BeamDeflection',
    'ConstantSpeed',
    'CrossLevel',
    'Dof',
    'Excitation',
    'Harmonics',
    'Mode',
    'ModeKind',
    'Model',
    'OutputPoint',
    'Param',
    'PeriodicFeature',
    'Preset',
    'PresetInfo',
    'RampSpeed',
    'RecordedSpeed',
    'SimBlock',
    'Simulator',
    'StepSpeed',
    'SweepResult',
    'TrackIrregularity',
    'WheelOutOfRoundness',
    'attributable_modes',
    'axle_positions',
    'build_model',
    'checked_model',
    'default_excitation',
    'list_presets',
    'load_preset',
    'load_speed_profile',
    'modal_analysis',
    'realise',
    'rms',
    'rolling_radius',
    'sperling',
    'sperling_weight',
    'sweep',
    'wheels_renewed',
    'with_absorber',
    'without_absorber',
]
