"""Presets: every parameter has a unit and a source; overrides are validated and marked."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from railtwin.dynamics import build_model, list_presets, load_preset, wheels_renewed, with_absorber
from railtwin.errors import PresetError

NAMES = ['suspended_monorail', 'high_speed_slab_track', 'straddle_monorail']
NONLINEAR = ['micro_suspended_monorail']  # tested in tests/railtwin/dynamics/nonlinear


def test_the_presets_are_bundled() -> None:
    assert sorted(p.name for p in list_presets()) == sorted(NAMES + NONLINEAR)


@pytest.mark.parametrize('name', NONLINEAR)
def test_every_nonlinear_parameter_has_a_unit_and_a_source(name: str) -> None:
    for param in load_preset(name).params.values():
        assert param.unit, param.key
        assert param.source.strip(), param.key


#: Where a value may come from (BRIEF: a seed table, a formula or a stated assumption; a standard
#: such as ISO 8608 or EN 1991-2 is a published formula or table).
SOURCE = re.compile(r'^(seed 00[0-3]\b|assumption: \S|(ISO|EN) \d{4}\b|Den Hartog: \S)')
#: The unit a parameter's name implies (last part of its key); units of the SI or "1".
UNIT_OF = {
    'mass': 'kg', 'axle_load': 'kg', 'pitch_inertia': 'kg m^2', 'stiffness': 'N/m',
    'damping': 'N s/m', 'damping_ratio': '1', 'mass_ratio': '1', 'frequency': 'Hz',
    'target_frequency': 'Hz', 'radius': 'm', 'amplitude': 'm', 'spacing': 'm', 'length': 'm',
    'span': 'm', 'wheel_base': 'm', 'phase': 'rad', 'youngs_modulus': 'Pa', 'density': 'kg/m^3',
    'second_moment': 'm^4', 'mass_per_length': 'kg/m', 'hertz_coefficient': 'm/N^(2/3)',
    'preload': 'N',
}  # fmt: skip
UNITS = {*UNIT_OF.values(), '1', 'bool', 'text', 'm/s^2'}


@pytest.mark.parametrize('name', NAMES)
def test_every_parameter_has_a_unit_and_a_source(name: str) -> None:
    preset = load_preset(name)
    assert len(preset.params) > 20  # the walk below sees the real table
    for param in preset.params.values():
        assert SOURCE.match(param.source), (
            f'{param.key}: source {param.source!r} names no seed/formula/assumption'
        )
        assert param.unit in UNITS, f'{param.key}: unit {param.unit!r}'
        expected = UNIT_OF.get(param.key.rsplit('.', 1)[-1], param.unit)
        assert param.unit == expected, f'{param.key}: unit {param.unit!r}, expected {expected!r}'


#: The channels each preset's model predicts: 13 vertical everywhere, and the lateral channels of
#: the vehicles with a lateral plane (none longitudinal: no preset has an x DOF).
AXES = {name: {'y', 'z'} for name in ('suspended_monorail', 'micro_suspended_monorail', 'straddle_monorail')}


@pytest.mark.parametrize('name', NAMES)
def test_every_preset_builds_with_13_vertical_outputs(name: str) -> None:
    model = build_model(load_preset(name))
    axes = AXES.get(name, {'z'})
    assert len(model.outputs) == 13 * len(axes)
    assert {o.axis for o in model.outputs} == axes
    assert sum(o.axis == 'z' for o in model.outputs) == 13


def test_override_is_applied_and_marked() -> None:
    preset = load_preset('suspended_monorail', ['secondary.stiffness=0.3e6'])
    param = preset.params['secondary.stiffness']
    assert preset.value('secondary.stiffness') == 0.3e6
    assert param.overridden
    assert param.default == 1.0e6
    assert not preset.params['secondary.damping'].overridden


def test_mapping_overrides_and_text_options() -> None:
    preset = load_preset('straddle_monorail', {'irregularity.spectrum': 'german_high', 'tyre.damping': 0})
    assert preset.text('irregularity.spectrum') == 'german_high'
    assert preset.value('tyre.damping') == 0.0


@pytest.mark.parametrize(
    ('override', 'message'),
    [
        (
            'secondary.stifness=1e6',
            r"unknown parameter 'secondary.stifness' \(did you mean secondary.stiffness",
        ),
        ('secondary.stiffness=soft', r"secondary.stiffness: 'soft' is not a number"),
        ('carbody.mass=-7500', r'carbody.mass: -7500 must be > 0 kg'),
        ('tyre.stiffness=0', r'tyre.stiffness: 0 must be > 0 N/m'),
        ('secondary.damping=-1', r'secondary.damping: -1 must be >= 0 N s/m'),
        ('noise.std=nan', r'noise.std: nan is not finite'),
        ('irregularity.spectrum=pink', r"irregularity.spectrum: 'pink' is not one of none, iso8608"),
        ('secondary.stiffness', r"override 'secondary.stiffness': expected key=value"),
    ],
)
def test_bad_overrides_are_refused_naming_key_and_reason(override: str, message: str) -> None:
    with pytest.raises(PresetError, match=message):
        load_preset('suspended_monorail', [override])


def test_flags_and_ratios_are_checked() -> None:
    with pytest.raises(PresetError, match=r'absorber.enabled: 2 must be 0 or 1'):
        load_preset('high_speed_slab_track', ['absorber.enabled=2'])
    with pytest.raises(PresetError, match=r'absorber.mass_ratio: 1.5 must be a ratio'):
        load_preset('high_speed_slab_track', ['absorber.mass_ratio=1.5'])


def test_impossible_combination_is_refused_at_build() -> None:
    # A tyre so soft that it would be compressed by more than the wheel radius.
    preset = load_preset('suspended_monorail', ['tyre.stiffness=1e4'])
    with pytest.raises(PresetError, match=r'tyre compression .* exceeds wheel.radius'):
        build_model(preset)


def test_unknown_preset_and_broken_file(tmp_path: Path) -> None:
    with pytest.raises(PresetError, match="unknown preset 'tram'"):
        load_preset('tram')
    broken = tmp_path / 'broken.toml'
    broken.write_text('name = "x"\n[carbody.mass]\nvalue = 1\n', encoding='utf-8')
    with pytest.raises(PresetError, match=r'broken.toml: top-level string'):
        load_preset(str(broken))
    no_source = tmp_path / 'nosource.toml'
    no_source.write_text(
        'name = "x"\ndescription = "d"\nsource = "s"\nmodel = "suspended_monorail"\n'
        '[carbody.mass]\nvalue = 1\nunit = "kg"\n',
        encoding='utf-8',
    )
    with pytest.raises(PresetError, match=r'carbody.mass: every parameter needs a unit and a source'):
        load_preset(str(no_source))


def test_track_spacings_expose_the_periodic_features() -> None:
    assert load_preset('suspended_monorail').track_spacings() == {'ribs': 1.6}
    assert load_preset('high_speed_slab_track').track_spacings() == {'rail_joints': 100.0, 'fasteners': 0.65}
    assert load_preset('straddle_monorail').track_spacings() == {'beams': 22.0}


def test_what_if_helpers() -> None:
    renewed = wheels_renewed(load_preset('suspended_monorail'))
    assert renewed.value('excitation.oor.amplitude') == 0.0
    tuned = with_absorber(
        load_preset('high_speed_slab_track'), mass_ratio=0.2, frequency_hz=35.0, damping_ratio=0.15
    )
    assert tuned.flag('absorber.enabled')
    assert tuned.text('absorber.tuning') == 'explicit'
    assert tuned.value('absorber.frequency') == 35.0
