"""The excitation a preset's seed studies, and what-if helpers.

``default_excitation`` reads the preset's ``excitation.oor.*`` (out-of-roundness on every wheel;
``excitation.oor.bogie<j>_axle<k>.amplitude|phase``, where present, give one axle's wheels their
own amplitude and phase, as ``railtwin calibrate`` writes them),
``feature.<name>.*`` (periodic track features), ``irregularity.*`` (random vertical profile),
``alignment.*`` (random lateral position of the guiding track, for presets with guide wheels),
``crosslevel.*`` (random height difference of the left and right running surfaces) and, for
beam presets, ``beam.deflection`` and ``beam.finger_plate.*``. Components with zero
amplitude are left out.
"""

from __future__ import annotations

from dataclasses import replace

from railtwin.dynamics.beam import BeamDeflection
from railtwin.dynamics.excitation import (
    Component,
    CrossLevel,
    Excitation,
    PeriodicFeature,
    TrackIrregularity,
    WheelOutOfRoundness,
)
from railtwin.dynamics.irregularity import RandomProfile, realise
from railtwin.dynamics.params import Param, Preset


def default_excitation(preset: Preset, *, seed: int | None = 0) -> Excitation:
    """What the preset's seed studies (e.g. 2 mm eccentricity for the suspended monorail).

    Args:
        preset: The effective preset.
        seed: Seed of the random irregularity (phases).
    """
    parts: list[tuple[Component, str]] = []
    parts += _oor_parts(preset)
    for name, spacing in preset.track_spacings().items():
        base = f'feature.{name}'
        if preset.has(f'{base}.amplitude') and preset.value(f'{base}.amplitude') > 0.0:
            feature = PeriodicFeature(
                name,
                spacing,
                preset.value(f'{base}.amplitude'),
                preset.text(f'{base}.shape'),  # type: ignore[arg-type]  # validated by choices
                preset.value(f'{base}.length'),
            )
            parts.append(
                (feature, f'{name} every {spacing:g} m ({feature.shape}, {feature.amplitude * 1e3:g} mm)')
            )
    if preset.has('beam.span'):
        parts += _beam_parts(preset)
    spectrum = preset.text('irregularity.spectrum')
    profile = _realised(preset, 'irregularity', seed)
    if profile is not None:
        text = (
            f'ISO 8608 class {preset.text("irregularity.iso_class")}' if spectrum == 'iso8608' else spectrum
        )
        parts.append((TrackIrregularity(profile, text), f'{text} irregularity, seed {seed}'))
    if preset.has('alignment.spectrum'):
        parts += _alignment_parts(preset, seed)
    if preset.has('crosslevel.spectrum'):
        parts += _crosslevel_parts(preset, seed)
    return Excitation(tuple(p for p, _ in parts), tuple(d for _, d in parts))


def _realised(preset: Preset, key: str, seed: int | tuple[int, int] | None) -> RandomProfile | None:
    """The random profile the preset's ``<key>.*`` spectrum, class, scale and band describe."""
    return realise(
        preset.text(f'{key}.spectrum'),  # type: ignore[arg-type]  # validated by choices
        iso_class=preset.text(f'{key}.iso_class'),
        scale=preset.value(f'{key}.scale'),
        wavelength_min=preset.value(f'{key}.wavelength_min'),
        wavelength_max=preset.value(f'{key}.wavelength_max'),
        seed=seed,
    )


def _alignment_parts(preset: Preset, seed: int | None) -> list[tuple[Component, str]]:
    """The guiding track's random alignment, realised apart from the vertical profile (its own stream)."""
    profile = _realised(preset, 'alignment', None if seed is None else (seed, 1))
    if profile is None:
        return []
    text = f'ISO 8608 class {preset.text("alignment.iso_class")} alignment'
    return [(TrackIrregularity(profile, text, 'y'), f'{text} of the guiding track, seed {seed}')]


def _crosslevel_parts(preset: Preset, seed: int | None) -> list[tuple[Component, str]]:
    """The running surfaces' random cross-level, realised apart from the others (its own stream)."""
    profile = _realised(preset, 'crosslevel', None if seed is None else (seed, 2))
    if profile is None:
        return []
    text = f'ISO 8608 class {preset.text("crosslevel.iso_class")} cross-level'
    return [(CrossLevel(profile, text), f'{text} of the running surfaces, seed {seed}')]


#: Wheels per axle position (left, right), in the contacts' order of every builder.
WHEELS_PER_AXLE = 2


def axle_names(n_contacts: int) -> list[str]:
    """Axle names ``bogie<j>_axle<k>`` of the contacts' axle positions, in contact order."""
    return [f'bogie{a // 2 + 1}_axle{a % 2 + 1}' for a in range(n_contacts // WHEELS_PER_AXLE)]


def per_axle_oor(preset: Preset) -> Preset:
    """The preset with its out-of-roundness given per axle, each with the preset's own values.

    The same excitation (every axle's wheels get ``excitation.oor.amplitude`` and ``.phase``), in
    the form a calibration identifies it (``excitation.oor.<axle>.amplitude|phase``, as
    ``railtwin calibrate`` writes them), so that a twin can adopt identified per-axle values as
    parameter changes while it runs. Per-axle values the preset already has are kept.
    """
    if not preset.has('excitation.oor.amplitude'):
        return preset
    params = dict(preset.params)
    for name in axle_names(8):
        for part, unit, check in (('amplitude', 'm', 'nonnegative'), ('phase', 'rad', 'any')):
            key = f'excitation.oor.{name}.{part}'
            if key not in params:
                params[key] = Param(
                    key=key,
                    value=preset.value(f'excitation.oor.{part}'),
                    unit=unit,
                    source=f'excitation.oor.{part} of the preset, per axle (calibration adopts it per axle)',
                    check=check,  # type: ignore[arg-type]
                )
    return replace(preset, params=params)


def _oor_parts(preset: Preset) -> list[tuple[Component, str]]:
    """Out-of-roundness on every wheel, or per axle where the preset has per-axle values."""
    order = round(preset.value('excitation.oor.order'))
    amp, phase = preset.value('excitation.oor.amplitude'), preset.value('excitation.oor.phase')
    names = [
        n
        for n in axle_names(8)
        if preset.has(f'excitation.oor.{n}.amplitude') or preset.has(f'excitation.oor.{n}.phase')
    ]
    if not names:
        if amp <= 0.0:
            return []
        return [(WheelOutOfRoundness(order, amp, phase), f'out-of-roundness order {order}, {amp * 1e3:g} mm')]
    parts: list[tuple[Component, str]] = []
    for a, name in enumerate(axle_names(8)):
        key = f'excitation.oor.{name}'
        a_amp = preset.value(f'{key}.amplitude') if preset.has(f'{key}.amplitude') else amp
        a_phase = preset.value(f'{key}.phase') if preset.has(f'{key}.phase') else phase
        if a_amp > 0.0:
            wheels = tuple(range(a * WHEELS_PER_AXLE, (a + 1) * WHEELS_PER_AXLE))
            parts.append(
                (
                    WheelOutOfRoundness(order, a_amp, a_phase, wheels),
                    f'out-of-roundness order {order} on {name}, {a_amp * 1e3:.3g} mm',
                )
            )
    return parts


def _beam_parts(preset: Preset) -> list[tuple[Component, str]]:
    parts: list[tuple[Component, str]] = []
    span = preset.value('beam.span')
    if preset.flag('beam.deflection'):
        parts.append((BeamDeflection(), f'deflection of {span:g} m beam spans under the moving static loads'))
    depth = preset.value('beam.finger_plate.amplitude')
    if depth > 0.0:
        plate = PeriodicFeature(
            'finger_plates', span, depth, 'cosine_dip', preset.value('beam.finger_plate.length')
        )
        parts.append((plate, f'finger plates every {span:g} m ({depth * 1e3:g} mm dip)'))
    return parts


def with_absorber(
    preset: Preset,
    *,
    mass_ratio: float | None = None,
    target_hz: float | None = None,
    frequency_hz: float | None = None,
    damping_ratio: float | None = None,
) -> Preset:
    """The preset with the axle-box absorber on: Den Hartog-tuned, or explicit when a frequency is given."""
    overrides: dict[str, float | str] = {'absorber.enabled': 1.0}
    if mass_ratio is not None:
        overrides['absorber.mass_ratio'] = mass_ratio
    if target_hz is not None:
        overrides['absorber.target_frequency'] = target_hz
    if frequency_hz is not None:
        overrides['absorber.tuning'] = 'explicit'
        overrides['absorber.frequency'] = frequency_hz
        if damping_ratio is not None:
            overrides['absorber.damping_ratio'] = damping_ratio
    return preset.with_overrides(overrides)


def without_absorber(preset: Preset) -> Preset:
    """The preset with the axle-box absorber off."""
    return preset.with_overrides({'absorber.enabled': 0.0})


def wheels_renewed(preset: Preset, residual: float = 0.0) -> Preset:
    """The preset with new wheels: out-of-roundness down to ``residual`` (m) on every wheel."""
    changes: dict[str, float | str] = {'excitation.oor.amplitude': residual}
    for key in preset.keys_under('excitation.oor'):
        if key.endswith('.amplitude') and key != 'excitation.oor.amplitude':
            changes[key] = residual
    return preset.with_overrides(changes)
