"""Vehicle presets: TOML files where every parameter carries a value, a unit and a source.

A preset file has four top-level strings (``name``, ``description``, ``source``, ``model``,
the last naming the model builder) and any number of parameter tables. A table with a
``value`` key is a parameter; its dotted path is its key, e.g.::

    [secondary.stiffness]
    value = 1.0e6
    unit = "N/m"
    source = "seed 000 Table 2 (one side)"

Optional keys of a parameter: ``check`` (``positive``, ``nonnegative``, ``ratio``, ``flag``,
``any``; by default derived from the unit) and ``choices`` (for text options). Assumptions
say so: ``source = "assumption: <why>"``.

Overrides (what-ifs) are ``key=value`` pairs with the same dotted keys; they are validated
(unknown key, not a number, impossible value) and marked in the effective parameter list.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Literal, NamedTuple, get_args

from railtwin.errors import PresetError
from railtwin.text import read_text_file

Check = Literal['positive', 'nonnegative', 'ratio', 'flag', 'any']
CHECKS: tuple[Check, ...] = get_args(Check)

#: Checks implied by a unit when a parameter names none.
_UNIT_CHECKS: dict[str, Check] = {
    'kg': 'positive',
    'kg m^2': 'positive',
    'N/m': 'positive',
    'N/m^2': 'positive',
    'Pa': 'positive',
    'm^4': 'positive',
    'kg/m': 'positive',
    'kg/m^3': 'positive',
    'Hz': 'positive',
    'N s/m': 'nonnegative',
    'bool': 'flag',
    '1': 'nonnegative',
}

_HEADER = ('name', 'description', 'source', 'model')
_PACKAGE = 'railtwin.data.presets'

Value = float | str


class PresetInfo(NamedTuple):
    """A bundled preset in one line."""

    name: str
    description: str
    source: str


@dataclass(frozen=True)
class Param:
    """One preset parameter.

    Attributes:
        key: Dotted key, e.g. ``secondary.stiffness``.
        value: Value in ``unit`` (a float), or a text option.
        unit: SI unit (``1`` for ratios, ``bool`` for 0/1 flags, ``text`` for options).
        source: Where the value comes from (seed table, formula, or ``assumption: ...``).
        check: Validation rule applied to overrides and to the file itself.
        choices: Allowed values of a text option.
        overridden: True when the value was set by an override.
        default: The file's value when overridden.
    """

    key: str
    value: Value
    unit: str
    source: str
    check: Check = 'any'
    choices: tuple[str, ...] = ()
    overridden: bool = False
    default: Value | None = None


@dataclass(frozen=True)
class Preset:
    """A validated vehicle preset with its effective parameters."""

    name: str
    description: str
    source: str
    model: str
    params: Mapping[str, Param] = field(repr=False)
    origin: str = ''

    def value(self, key: str) -> float:
        """The numeric value of a parameter (in its unit)."""
        param = self._param(key)
        if isinstance(param.value, str):
            msg = f'preset {self.name}: parameter {key} is a text option, not a number'
            raise PresetError(msg)
        return float(param.value)

    def text(self, key: str) -> str:
        """The value of a text option."""
        param = self._param(key)
        return str(param.value)

    def flag(self, key: str) -> bool:
        """A 0/1 flag as a bool."""
        return self.value(key) != 0.0

    def has(self, key: str) -> bool:
        """True when the preset defines ``key``."""
        return key in self.params

    def keys_under(self, prefix: str) -> list[str]:
        """Keys that start with ``prefix.``, in file order."""
        return [k for k in self.params if k.startswith(prefix + '.')]

    def track_spacings(self) -> dict[str, float]:
        """Spacings of the periodic track features, e.g. ``{'ribs': 1.6}`` (m).

        Every ``feature.<name>.spacing``, and the fastener spacing (``fasteners``) and the beam
        span (``beams``, joined by finger plates) where the preset has them.
        """
        out: dict[str, float] = {}
        for key in self.keys_under('feature'):
            parts = key.split('.')
            if len(parts) == 3 and parts[2] == 'spacing':  # noqa: PLR2004  # feature.<name>.spacing
                out[parts[1]] = self.value(key)
        for name, key in (('fasteners', 'fastener.spacing'), ('beams', 'beam.span')):
            if self.has(key):
                out[name] = self.value(key)
        return out

    def with_overrides(self, overrides: Mapping[str, Value] | Sequence[str]) -> Preset:
        """A copy with validated overrides applied (``{'k': v}`` or ``['k=v', ...]``)."""
        pairs = _parse_pairs(overrides) if not isinstance(overrides, Mapping) else dict(overrides)
        params = dict(self.params)
        for key, raw in pairs.items():
            if key not in params:
                msg = f'preset {self.name}: unknown parameter {key!r}{_suggest(key, list(params))}'
                raise PresetError(msg)
            old = params[key]
            value = _coerce(old, raw, f'preset {self.name}: parameter {key}')
            default = old.default if old.overridden else old.value
            params[key] = replace(old, value=value, overridden=True, default=default)
        return replace(self, params=params)

    def records(self) -> list[dict[str, object]]:
        """Every effective parameter as a plain record (for JSON and tables)."""
        return [
            {
                'key': p.key,
                'value': p.value,
                'unit': p.unit,
                'source': p.source,
                'overridden': p.overridden,
                'default': p.default,
            }
            for p in self.params.values()
        ]

    def _param(self, key: str) -> Param:
        try:
            return self.params[key]
        except KeyError:
            msg = f'preset {self.name}: has no parameter {key!r}'
            raise PresetError(msg) from None


def _suggest(key: str, known: list[str]) -> str:
    close = difflib.get_close_matches(key, known, n=3)
    return f' (did you mean {", ".join(close)}?)' if close else ''


def _parse_pairs(items: Sequence[str]) -> dict[str, str]:
    if isinstance(items, str):
        items = [items]
    pairs: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition('=')
        if not sep or not key.strip():
            msg = f'override {item!r}: expected key=value'
            raise PresetError(msg)
        pairs[key.strip()] = value.strip()
    return pairs


def _coerce(param: Param, raw: object, where: str) -> Value:
    """Validate a new value for ``param``; the message names the key and the reason."""
    if param.unit == 'text':
        text = str(raw)
        if param.choices and text not in param.choices:
            msg = f'{where}: {text!r} is not one of {", ".join(param.choices)}'
            raise PresetError(msg)
        return text
    if isinstance(raw, bool | int | float):
        value = float(raw)
    else:
        try:
            value = float(str(raw))
        except ValueError:
            msg = f'{where}: {raw!r} is not a number (unit {param.unit})'
            raise PresetError(msg) from None
    _check_value(param.check, value, where, param.unit)
    return value


def _check_value(check: Check, value: float, where: str, unit: str) -> None:
    if not math.isfinite(value):
        msg = f'{where}: {value} is not finite'
        raise PresetError(msg)
    bad = {
        'positive': (value <= 0.0, f'must be > 0 {unit}'),
        'nonnegative': (value < 0.0, f'must be >= 0 {unit}'),
        'ratio': (not 0.0 <= value < 1.0, 'must be a ratio in [0, 1)'),
        'flag': (value not in {0.0, 1.0}, 'must be 0 or 1'),
        'any': (False, ''),
    }[check]
    if bad[0]:
        msg = f'{where}: {value:g} {bad[1]}'
        raise PresetError(msg)


def parse_preset(text: str, *, origin: str) -> Preset:
    """Parse and validate preset TOML text; ``origin`` names the input in messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        msg = f'{origin}: not valid TOML: {err}'
        raise PresetError(msg) from err
    for name in _HEADER:
        if not isinstance(data.get(name), str) or not data[name]:
            msg = f'{origin}: top-level string {name!r} is missing'
            raise PresetError(msg)
    params: dict[str, Param] = {}
    _collect(data, '', params, origin)
    if not params:
        msg = f'{origin}: no parameters'
        raise PresetError(msg)
    return Preset(
        name=data['name'],
        description=data['description'],
        source=data['source'],
        model=data['model'],
        params=params,
        origin=origin,
    )


def _collect(table: Mapping[str, object], prefix: str, out: dict[str, Param], origin: str) -> None:
    for name, item in table.items():
        if not isinstance(item, dict):
            if prefix:
                msg = f'{origin}: {prefix}{name} is not a parameter table'
                raise PresetError(msg)
            continue
        key = f'{prefix}{name}'
        if 'value' in item:
            out[key] = _make_param(key, item, origin)
        else:
            _collect(item, key + '.', out, origin)


def _make_param(key: str, item: Mapping[str, object], origin: str) -> Param:
    where = f'{origin}: {key}'
    unit, source = item.get('unit'), item.get('source')
    if not isinstance(unit, str) or not isinstance(source, str) or not source:
        msg = f'{where}: every parameter needs a unit and a source'
        raise PresetError(msg)
    check = item.get('check', _UNIT_CHECKS.get(unit, 'any'))
    if check not in CHECKS:
        msg = f'{where}: unknown check {check!r}'
        raise PresetError(msg)
    choices = item.get('choices', [])
    if not isinstance(choices, list) or not all(isinstance(c, str) for c in choices):
        msg = f'{where}: choices must be a list of strings'
        raise PresetError(msg)
    raw = item['value']
    if unit == 'text' and not isinstance(raw, str):
        msg = f'{where}: a text option needs a string value'
        raise PresetError(msg)
    param = Param(key=key, value=0.0, unit=unit, source=source, check=check, choices=tuple(choices))
    return replace(param, value=_coerce(param, raw, where))


def _bundled() -> list[str]:
    root = resources.files(_PACKAGE)
    return sorted(p.name[: -len('.toml')] for p in root.iterdir() if p.name.endswith('.toml'))


def list_presets() -> list[PresetInfo]:
    """The bundled presets, by name."""
    infos = []
    for name in _bundled():
        preset = load_preset(name)
        infos.append(PresetInfo(preset.name, preset.description, preset.source))
    return infos


def load_preset(name_or_path: str | Path, overrides: Mapping[str, Value] | Sequence[str] = ()) -> Preset:
    """Load a bundled preset by name, or a preset file by path, with validated overrides.

    Raises:
        PresetError: Unknown preset, unreadable or malformed file, or a bad override.
    """
    text_name = str(name_or_path)
    if text_name in _bundled():
        res = resources.files(_PACKAGE).joinpath(f'{text_name}.toml')
        preset = parse_preset(res.read_text(encoding='utf-8'), origin=f'{text_name}.toml')
    else:
        path = Path(name_or_path)
        if not path.suffix and not path.exists():
            msg = f'unknown preset {text_name!r} (bundled: {", ".join(_bundled())})'
            raise PresetError(msg)
        preset = parse_preset(read_text_file(path, 'preset file', PresetError), origin=str(path))
    return preset.with_overrides(overrides) if overrides else preset
