"""Model builders of the vehicle presets, and ``build_model``.

The slab-track car is a vertical model; the suspended and the straddle monorail have a lateral
plane as well (:func:`build_suspended`, :func:`build_straddle`); the micro-suspended monorail is
the linearisation of its nonlinear model.

Common layout of the car: bogie 1 leads at ``x = +d/2``, bogie 2 trails at ``x = -d/2`` (d the
bogie distance); axle 1 of a bogie leads at ``x_bogie + b/2``, axle 2 trails at ``x_bogie - b/2``
(b the wheel base). Two wheels (left, right) sit side by side at each axle position.

Lumping: in the suspended monorail the bolster and the hanging device are lumped into the car
body vertically (the hanging device joins bolster and body through pins turning about x only, so
vertically they move with the body; seed 000 gives them no mass of their own) and into the bogie
laterally (:func:`_suspended_lateral`), and the driving wheels into the bogie frame (the solid
tyres are the primary suspension). In the slab-track car
the axle boxes are lumped into their wheelset (they follow it vertically), and the two rails
under a wheelset into one track body (left and right move alike in a vertical model).

Sensor points (layout locations; the vertical channels here, the lateral ones in
:func:`_lateral_sensors`):

- ``bogieN/axleK``: the wheelset (axle box) where the vehicle has one (slab track: the axle
  boxes follow the wheelset vertically); for the tyred monorails the bogie frame above the
  axle (the tyre is the only spring between axle and track, the axle has no DOF of its own).
- ``bogieN/frame``: the bogie frame centre.
- ``bogieN/air_spring_left|right``: the bogie frame at the secondary-spring seat (the seat on
  the frame side; the spring is above the bogie centre longitudinally; where roll is not
  modelled, left and right read the same vertical motion).
- ``floor/mid|front|rear``: the car body at x = 0 and ``+-sensors.floor_offset``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from railtwin.dynamics.modal import modal_form
from railtwin.dynamics.model import (
    G0,
    GROUND,
    Contact,
    Dof,
    Model,
    OutputPoint,
    Point,
    Spring,
    body_point,
)
from railtwin.dynamics.params import Preset
from railtwin.dynamics.track import BeamSpan, hertz_coefficient, hertz_stiffness, winkler_track
from railtwin.errors import PresetError, RailtwinError
from railtwin.layout import load_layout

BOGIES = (1, 2)
AXLES = (1, 2)
SIDES = ('L', 'R')

SensorMap = dict[str, tuple[Point, str]]


def _bogie_x(preset: Preset, bogie: int) -> float:
    half = preset.value('bogie.distance') / 2.0
    return half if bogie == 1 else -half


def _axle_dx(preset: Preset, axle: int) -> float:
    half = preset.value('bogie.wheel_base') / 2.0
    return half if axle == 1 else -half


def _rigid_dofs(preset: Preset) -> list[Dof]:
    dofs = [
        Dof('carbody.z', 'carbody', 'z', 'carbody_bounce', preset.value('carbody.mass')),
        Dof('carbody.pitch', 'carbody', 'pitch', 'carbody_pitch', preset.value('carbody.pitch_inertia')),
    ]
    for j in BOGIES:
        dofs.append(Dof(f'bogie{j}.z', f'bogie{j}', 'z', 'bogie_bounce', preset.value('bogie.mass')))
        dofs.append(
            Dof(f'bogie{j}.pitch', f'bogie{j}', 'pitch', 'bogie_pitch', preset.value('bogie.pitch_inertia'))
        )
    return dofs


def _secondary(preset: Preset) -> list[Spring]:
    """Two secondary springs per bogie, between the body above the bogie centre and the frame."""
    k, c = preset.value('secondary.stiffness'), preset.value('secondary.damping')
    return [
        Spring(
            f'secondary{j}{side}',
            body_point('carbody', _bogie_x(preset, j)),
            body_point(f'bogie{j}', 0.0),
            k,
            c,
        )
        for j in BOGIES
        for side in SIDES
    ]


def _sensors(preset: Preset, axle_point: Callable[[int, int], Point], axle_text: str) -> SensorMap:
    floor = preset.value('sensors.floor_offset')
    sensors: SensorMap = {
        'floor/mid': (body_point('carbody', 0.0), 'car body at x = 0'),
        'floor/front': (body_point('carbody', floor), f'car body at x = +{floor:g} m'),
        'floor/rear': (body_point('carbody', -floor), f'car body at x = -{floor:g} m'),
    }
    for j in BOGIES:
        sensors[f'bogie{j}/frame'] = (body_point(f'bogie{j}', 0.0), 'bogie frame centre')
        for side in ('left', 'right'):
            sensors[f'bogie{j}/air_spring_{side}'] = (
                body_point(f'bogie{j}', 0.0),
                'bogie frame at the secondary-spring seat (roll not modelled)',
            )
        for k in AXLES:
            sensors[f'bogie{j}/axle{k}'] = (axle_point(j, k), axle_text)
    return sensors


#: A lateral sensor: its point (lateral displacement over the DOFs), its tilt (roll), in words.
LateralMap = dict[str, tuple[Point, Point, str]]


def _outputs(sensors: SensorMap, lateral: LateralMap | None = None) -> tuple[OutputPoint, ...]:
    """Outputs at the layout locations the model knows (z, and y where given); the rest is not modelled."""
    layout = load_layout()
    outputs = []
    for loc in layout.locations:
        if loc in sensors and layout.find(loc, 'z') is not None:
            point, text = sensors[loc]
            outputs.append(OutputPoint(loc, 'z', point, text))
        if lateral and loc in lateral and layout.find(loc, 'y') is not None:
            point, tilt, text = lateral[loc]
            outputs.append(OutputPoint(loc, 'y', point, text, tilt))
    return tuple(outputs)


def _static_wheel_load(dofs: list[Dof], n_wheels: int) -> float:
    return sum(d.inertia for d in dofs if d.axis == 'z') * G0 / n_wheels


def _tyred_bogies(
    preset: Preset, dofs: list[Dof], wheel: str, sensor_text: str, *, lateral_offset: float = 0.0
) -> tuple[tuple[Contact, ...], SensorMap]:
    """Contacts of two bogies on four rubber tyres each (two axles, two sides), and their sensors.

    The tyres are the primary suspension: each is a spring-damper from the bogie frame, above its
    axle, to the running surface, carrying an equal share of the static load. With a
    ``lateral_offset`` (m) the left and right tyres sit at ``y = +-lateral_offset`` and the
    bogie's roll moves them (``z + y roll``); without, the model has no roll.
    """
    k_t, c_t = preset.value('tyre.stiffness'), preset.value('tyre.damping')
    load = _static_wheel_load(dofs, len(BOGIES) * len(AXLES) * len(SIDES))

    def point(j: int, k: int, y: float) -> Point:
        base = body_point(f'bogie{j}', _axle_dx(preset, k))
        return {**base, f'bogie{j}.roll': y} if y else base

    contacts = tuple(
        Contact(
            f'bogie{j}.{wheel}{k}{side}',
            point(j, k, y),
            GROUND,
            k_t,
            c_t,
            _bogie_x(preset, j) + _axle_dx(preset, k),
            y,
            load,
        )
        for j in BOGIES
        for k in AXLES
        for side, y in zip(SIDES, (lateral_offset, -lateral_offset), strict=True)
    )
    sensors = _sensors(preset, lambda j, k: body_point(f'bogie{j}', _axle_dx(preset, k)), sensor_text)
    return contacts, sensors


def build_suspended(preset: Preset) -> Model:
    """Suspended monorail (seed 000): body and two bogies on solid-rubber driving tyres, vertical and lateral.

    The vertical plane is :func:`_tyred_bogies` with the secondary springs; the lateral plane
    (sway, roll and yaw of every body) is :func:`_suspended_lateral`. The driving wheels sit at
    ``+-wheel.lateral_offset``, so a left-right difference of the wheels' inputs rolls the bogie.
    """
    dofs = _rigid_dofs(preset)
    dofs += _lateral_dofs(preset)
    contacts, sensors = _tyred_bogies(
        preset,
        dofs,
        'wheel',
        'bogie frame above the driving-wheel axle (the tyre is the primary suspension)',
        lateral_offset=preset.value('wheel.lateral_offset'),
    )
    springs, guides, lateral = _suspended_lateral(preset, dofs)
    _rolling_seats(preset, sensors, 'secondary-spring seat')
    return Model.assembled(
        preset,
        dofs,
        _secondary(preset) + springs,
        contacts + guides,
        _outputs(sensors, lateral),
        rolling_radius=tyre_rolling_radius(preset),
    )


def lateral(body: str, x: float, z: float) -> Point:
    """Lateral displacement of the point (x, z) of a body from its centre: ``y + x yaw - z roll`` (REP 103).

    Zero terms are left out: a point on a body's axis needs none of its roll or yaw DOFs.
    """
    point = {f'{body}.y': 1.0}
    if x:
        point[f'{body}.yaw'] = x
    if z:
        point[f'{body}.roll'] = -z
    return point


def _lateral_dofs(preset: Preset) -> list[Dof]:
    """Sway, roll and yaw of the car body and of each bogie."""
    dofs = [
        Dof('carbody.y', 'carbody', 'y', 'carbody_lateral', preset.value('carbody.mass')),
        Dof('carbody.roll', 'carbody', 'roll', 'carbody_roll', preset.value('carbody.roll_inertia')),
        Dof('carbody.yaw', 'carbody', 'yaw', 'carbody_yaw', preset.value('carbody.yaw_inertia')),
    ]
    for j in BOGIES:
        dofs.append(Dof(f'bogie{j}.y', f'bogie{j}', 'y', 'bogie_lateral', preset.value('bogie.mass')))
        dofs.append(
            Dof(f'bogie{j}.roll', f'bogie{j}', 'roll', 'bogie_roll', preset.value('bogie.roll_inertia'))
        )
        dofs.append(Dof(f'bogie{j}.yaw', f'bogie{j}', 'yaw', 'bogie_yaw', preset.value('bogie.yaw_inertia')))
    return dofs


def _suspended_lateral(
    preset: Preset, dofs: list[Dof]
) -> tuple[list[Spring], tuple[Contact, ...], LateralMap]:
    """The lateral plane of the suspended monorail (seed 000 section 3.1, Figs. 6-7).

    Returns its elements, its guide wheels and its lateral sensors.

    Heights: a bogie's points from its frame centre (the driving-wheel axle height), the car
    body's from its centre of mass; z up. MODEL.md gives the reasoning and what it leaves out.

    - Guide wheels: four per bogie, one each side at ``+-guide.wheel_base / 2``, preloaded against
      the guiding track, so that both of a pair stay in contact in the linear range: one lateral
      contact of twice the wheel's radial stiffness per position, whose input is the guiding
      track's lateral position there (alignment).
    - Hanging device (seed 000: pins a, b to the bolster and c, d to the car body, all turning
      about x; the lateral damper C_y and the stopper K_y between the car body and the hanging
      device, limiting the car body's turn). The hanging device moves with the bogie (the seed
      gives it no mass; the bolster's roll on the secondary springs is an order stiffer than the
      car body's pendulum), and the car body turns about the lower pins, ``hanger.depth`` below
      the frame centre and ``carbody.pin_height`` above its centre of mass. The pins are a stiff
      lateral spring (``hanger.stiffness``); C_y spans the turn with the lever
      ``lateral_damper.lever``. The stopper works beyond a clearance the seed does not give: not
      in the linear model.
    - Gravity: the car body hangs below the pins, so a roll theta raises its centre of mass by
      ``h theta^2 / 2``: a restoring stiffness ``m_c g0 h`` on its roll (the pendulum). On a bogie
      the half car hanging below adds ``m_c / 2 g0 depth``, and the load on its tyres, at the
      rolling radius below the axle, takes ``(m_b + m_c / 2) g0 r`` away (the overturning term).
    - The driving tyres carry no side force: their slip forces (Pacejka, speed-dependent) are in
      the nonlinear micro-suspended model only. Bogie lateral motion is held by the guide wheels.
    """
    mass = {d.name: d.inertia for d in dofs}
    k_g, c_g = preset.value('guide.stiffness'), preset.value('guide.damping')
    gx, gz = preset.value('guide.wheel_base') / 2.0, preset.value('guide.height')
    depth, h = preset.value('hanger.depth'), preset.value('carbody.pin_height')
    k_pin = preset.value('hanger.stiffness')
    c_y, lever = preset.value('lateral_damper.damping'), preset.value('lateral_damper.lever')
    radius = tyre_rolling_radius(preset)
    half_car = mass['carbody.z'] / len(BOGIES)
    springs = [Spring('carbody.gravity', {'carbody.roll': 1.0}, GROUND, mass['carbody.z'] * G0 * h, 0.0)]
    guides: list[Contact] = []
    for j in BOGIES:
        b, x = f'bogie{j}', _bogie_x(preset, j)
        guides += [
            Contact(
                f'{b}.guide_{pos}',
                lateral(b, sign * gx, gz),
                GROUND,
                2.0 * k_g,
                2.0 * c_g,
                x + sign * gx,
                0.0,
                0.0,
                'y',
            )
            for pos, sign in (('front', 1.0), ('rear', -1.0))
        ]
        springs += [
            Spring(f'hanger{j}.pins', lateral('carbody', x, h), lateral(b, 0.0, -depth), k_pin, 0.0),
            # The damper's ends, ``lever`` below the pins, part by lever * (roll_c - roll_b).
            Spring(
                f'hanger{j}.lateral_damper',
                lateral('carbody', x, h - lever),
                lateral(b, 0.0, -depth - lever),
                0.0,
                c_y,
            ),
            Spring(
                f'{b}.gravity',
                {f'{b}.roll': 1.0},
                GROUND,
                G0 * (half_car * depth - (mass[f'{b}.z'] + half_car) * radius),
                0.0,
            ),
        ]
    sensors = _lateral_sensors(
        preset,
        -preset.value('sensors.floor_depth'),
        floor='car-body floor',
        seat='secondary-spring seat',
        wheel='driving-wheel',
    )
    return springs, tuple(guides), sensors


def tyre_rolling_radius(preset: Preset) -> float:
    """R - Fz / k_tyre with Fz = axle load * g0 / 2 (the suspended-monorail convention, seed 000)."""
    fz = preset.value('wheel.axle_load') * G0 / 2.0
    return _checked_radius(preset, fz / preset.value('tyre.stiffness'))


def _checked_radius(preset: Preset, compression: float) -> float:
    radius = preset.value('wheel.radius')
    if compression >= radius:
        msg = f'preset {preset.name}: tyre compression {compression:.4g} m exceeds wheel.radius {radius:g} m'
        raise PresetError(msg)
    return radius - compression


def build_straddle(preset: Preset) -> Model:
    """Straddle monorail (seed 002): body and two bogies on running tyres, vertical and lateral.

    The vertical plane is :func:`_tyred_bogies` (tyres at ``+-tyre.lateral_offset`` on the
    beam top) under the air springs of :func:`_straddle_secondary`; the lateral plane is held by
    the guide and stabilising wheels (:func:`_straddle_guides`). The beam enters as the tyres'
    input: its deflection (one-way) or its modes in the train's state (two-way coupling).
    """
    dofs = _rigid_dofs(preset) + _lateral_dofs(preset)
    contacts, sensors = _tyred_bogies(
        preset,
        dofs,
        'tyre',
        'bogie frame above the running-wheel axle',
        lateral_offset=preset.value('tyre.lateral_offset'),
    )
    width, height = preset.value('beam.width'), preset.value('beam.height')
    beam = BeamSpan(
        span=preset.value('beam.span'),
        bending_stiffness=preset.value('beam.youngs_modulus') * width * height**3 / 12.0,
        mass_per_length=preset.value('beam.density') * width * height,
        damping_ratio=preset.value('beam.damping_ratio'),
        n_modes=round(preset.value('beam.modes')),
    )
    tyre = contacts[0]  # all tyres alike: the static compression of one
    radius = _checked_radius(preset, tyre.static_load / tyre.stiffness)
    heights = _StraddleHeights.of(preset, radius)
    springs = _straddle_secondary(preset, dofs, heights)
    guides = _straddle_guides(preset, heights)
    _rolling_seats(preset, sensors, 'air-spring seat')
    return Model.assembled(
        preset,
        dofs,
        springs,
        contacts + guides,
        _outputs(
            sensors,
            _lateral_sensors(
                preset, heights.floor, floor='car floor', seat='air-spring seat', wheel='running-wheel'
            ),
        ),
        rolling_radius=radius,
        beam=beam,
    )


class _StraddleHeights(NamedTuple):
    """Heights (m, z up) of the straddle's elements from the centre of their body.

    Attributes:
        spring_body: The air springs' mid-height from the car body's centre of mass (negative).
        spring_bogie: The same from the bogie frame centre.
        guide: The guide-wheel centres from the bogie frame centre (negative).
        stabilizing: The stabilising-wheel centres from the bogie frame centre (negative).
        floor: The car floor from the car body's centre of mass.
        radius: The rolling radius: the running surface is this far below the frame centre.
    """

    spring_body: float
    spring_bogie: float
    guide: float
    stabilizing: float
    floor: float
    radius: float

    @classmethod
    def of(cls, preset: Preset, radius: float) -> _StraddleHeights:
        """From the preset's heights above the beam top; the frame centre is at the running axle."""
        cg, spring = preset.value('carbody.cg_height'), preset.value('secondary.height')
        if not radius < spring < cg:
            msg = (
                f'preset {preset.name}: secondary.height {spring:g} m must lie between the running axle '
                f'({radius:.4g} m above the beam top) and carbody.cg_height {cg:g} m'
            )
            raise PresetError(msg)
        return cls(
            spring_body=spring - cg,
            spring_bogie=spring - radius,
            guide=-radius - preset.value('guide.depth'),
            stabilizing=-radius - preset.value('stabilizing.depth'),
            floor=preset.value('sensors.floor_height') - cg,
            radius=radius,
        )


def _straddle_secondary(preset: Preset, dofs: list[Dof], heights: _StraddleHeights) -> list[Spring]:
    """The air springs of the straddle car (seed 002 eqs. 1, 3), and gravity on the rolls.

    Two per bogie at ``y = +-secondary.lateral_offset``: vertically (bounce, pitch, and roll of
    body against bogie: ``2 K_c c^2`` per bogie), laterally at their mid-height (sway, and the
    roll its height couples in), and longitudinally against the bogie's yaw (the two springs'
    antisymmetric shear, ``2 K_t c^2``; their symmetric shear works on longitudinal motions the
    model does not have). Gravity: the car body stands on the springs, its mass centre
    ``-spring_body`` above them, so a roll theta moves its weight's line of action by that
    lever: the negative stiffness ``-m_c g0 h`` on its roll; on a bogie the half car bearing
    down on its springs above the frame centre and its tyres' reaction the rolling radius below
    give ``-g0 (m_c / 2 spring_bogie + (m_b + m_c / 2) radius)`` (the guide and stabilising wheels,
    preloaded in opposite pairs, carry no vertical load).
    """
    k_v, c_v = preset.value('secondary.stiffness'), preset.value('secondary.damping')
    k_t, c_t = preset.value('secondary.lateral_stiffness'), preset.value('secondary.lateral_damping')
    offset = preset.value('secondary.lateral_offset')
    mass = {d.name: d.inertia for d in dofs}
    half_car = mass['carbody.z'] / len(BOGIES)
    # spring_body < 0: the body's weight acts below its mass centre, a negative roll stiffness.
    springs = [
        Spring(
            'carbody.gravity',
            {'carbody.roll': 1.0},
            GROUND,
            mass['carbody.z'] * G0 * heights.spring_body,
            0.0,
        )
    ]
    for j in BOGIES:
        b, x = f'bogie{j}', _bogie_x(preset, j)
        for side, y in zip(SIDES, (offset, -offset), strict=True):
            springs += [
                Spring(
                    f'secondary{j}{side}',
                    {**body_point('carbody', x), 'carbody.roll': y},
                    {**body_point(b, 0.0), f'{b}.roll': y},
                    k_v,
                    c_v,
                ),
                Spring(
                    f'secondary{j}{side}.lateral',
                    lateral('carbody', x, heights.spring_body),
                    lateral(b, 0.0, heights.spring_bogie),
                    k_t,
                    c_t,
                ),
            ]
        springs += [
            Spring(f'secondary{j}.yaw', {'carbody.yaw': offset}, {f'{b}.yaw': offset}, 2.0 * k_t, 2.0 * c_t),
            Spring(
                f'{b}.gravity',
                {f'{b}.roll': 1.0},
                GROUND,
                -G0 * (half_car * heights.spring_bogie + (mass[f'{b}.z'] + half_car) * heights.radius),
                0.0,
            ),
        ]
    return springs


def _straddle_guides(preset: Preset, heights: _StraddleHeights) -> tuple[Contact, ...]:
    """Guide and stabilising wheels of the straddle bogies (seed 002 section 2.3, eq. 3).

    Per bogie four guide wheels (two each side, at ``+-guide.wheel_base / 2``) on the upper part
    of the beam's side faces and two stabilising wheels (one each side, at the bogie centre) on
    the lower part, all alike (Table 1) and preloaded (5 kN) so that both wheels of a pair stay
    on the beam in the linear range: one lateral contact of twice a wheel's radial stiffness per
    position, whose input is the beam's lateral position there (alignment). Their sums are the
    seed's bogie terms: ``6 K_d`` laterally, ``4 K_d e^2`` in yaw and
    ``(4 h_d^2 + 2 h_w^2) K_d`` in roll.
    """
    k_g, c_g = preset.value('guide.stiffness'), preset.value('guide.damping')
    gx = preset.value('guide.wheel_base') / 2.0
    guides: list[Contact] = []
    for j in BOGIES:
        b, x = f'bogie{j}', _bogie_x(preset, j)
        for name, dx, z in (
            ('guide_front', gx, heights.guide),
            ('guide_rear', -gx, heights.guide),
            ('stabilizing', 0.0, heights.stabilizing),
        ):
            guides.append(
                Contact(f'{b}.{name}', lateral(b, dx, z), GROUND, 2.0 * k_g, 2.0 * c_g, x + dx, 0.0, 0.0, 'y')
            )
    return tuple(guides)


def _lateral_sensors(preset: Preset, floor_z: float, *, floor: str, seat: str, wheel: str) -> LateralMap:
    """Lateral channels of a car with body and bogie roll: floor, bogie frame centres, seats, axles.

    The floor sensors sit ``floor_z`` from the car body's mass centre and tilt with its roll; the
    bogies' are read at the frame centre's height and tilt with the frame. ``floor``, ``seat``
    and ``wheel`` name the parts in the descriptions.
    """
    floor_x = preset.value('sensors.floor_offset')
    body_tilt = {'carbody.roll': 1.0}
    sensors: LateralMap = {
        'floor/mid': (lateral('carbody', 0.0, floor_z), body_tilt, f'{floor} at x = 0, lateral'),
        'floor/front': (
            lateral('carbody', floor_x, floor_z),
            body_tilt,
            f'{floor} at x = +{floor_x:g} m, lateral',
        ),
        'floor/rear': (
            lateral('carbody', -floor_x, floor_z),
            body_tilt,
            f'{floor} at x = -{floor_x:g} m, lateral',
        ),
    }
    for j in BOGIES:
        b, tilt = f'bogie{j}', {f'bogie{j}.roll': 1.0}
        sensors[f'{b}/frame'] = (lateral(b, 0.0, 0.0), tilt, 'bogie frame centre, lateral')
        for side in ('left', 'right'):
            sensors[f'{b}/air_spring_{side}'] = (
                lateral(b, 0.0, 0.0),
                tilt,
                f'bogie frame at the {seat}, lateral',
            )
        for k in AXLES:
            sensors[f'{b}/axle{k}'] = (
                lateral(b, _axle_dx(preset, k), 0.0),
                tilt,
                f'bogie frame above the {wheel} axle, lateral',
            )
    return sensors


def _rolling_seats(preset: Preset, sensors: SensorMap, seat: str) -> None:
    """Give the seat sensors of a model with bogie roll their side: ``z +- secondary.lateral_offset roll``."""
    offset = preset.value('secondary.lateral_offset')
    for j in BOGIES:
        for side, sign in (('left', 1.0), ('right', -1.0)):
            sensors[f'bogie{j}/air_spring_{side}'] = (
                {**body_point(f'bogie{j}', 0.0), f'bogie{j}.roll': sign * offset},
                f'bogie frame at the {side} {seat}',
            )


def build_slab_track(preset: Preset) -> Model:
    """High-speed trailer car (seed 001) on a flexible slab track, with optional axle-box absorbers."""
    dofs = _rigid_dofs(preset)
    radius = preset.value('wheel.radius')
    rail = winkler_track(
        youngs_modulus=preset.value('rail.youngs_modulus'),
        second_moment=preset.value('rail.second_moment'),
        mass_per_length=preset.value('rail.mass_per_length'),
        pad_stiffness=preset.value('fastener.stiffness'),
        pad_damping=preset.value('fastener.damping'),
        spacing=preset.value('fastener.spacing'),
    )
    unsprung = preset.value('wheelset.mass') + 2.0 * preset.value('axle_box.mass')
    springs = _secondary(preset)
    wheelsets = [(j, k, 2 * (j - 1) + k) for j in BOGIES for k in AXLES]
    # Rigid track (seed 001 Fig. 7): the wheels run on the ground through the Hertz spring.
    flexible = preset.flag('track.flexible')
    absorber = absorber_design(preset, unsprung / 2.0 + (rail.mass if flexible else 0.0))
    for j, k, w in wheelsets:
        dofs.append(Dof(f'wheelset{w}.z', f'wheelset{w}', 'z', 'wheelset_bounce', unsprung))
        if flexible:
            dofs.append(Dof(f'track{w}.z', f'track{w}', 'z', 'track', 2.0 * rail.mass))
            springs.append(
                Spring(
                    f'fasteners{w}', {f'track{w}.z': 1.0}, GROUND, 2.0 * rail.stiffness, 2.0 * rail.damping
                )
            )
        frame = body_point(f'bogie{j}', _axle_dx(preset, k))
        ws = {f'wheelset{w}.z': 1.0}
        for side in SIDES:
            springs.append(
                Spring(
                    f'primary{w}{side}',
                    frame,
                    ws,
                    preset.value('primary.stiffness'),
                    preset.value('primary.damping'),
                )
            )
        if absorber is not None:
            # The two absorbers of a wheelset's axle boxes move alike: one body of twice the size.
            dofs.append(Dof(f'absorber{w}.z', f'absorber{w}', 'z', 'absorber', 2.0 * absorber.mass))
            springs.append(
                Spring(
                    f'absorber{w}',
                    ws,
                    {f'absorber{w}.z': 1.0},
                    2.0 * absorber.stiffness,
                    2.0 * absorber.damping,
                )
            )
    load = _static_wheel_load([d for d in dofs if d.group != 'track'], 8)
    hertz_g = hertz_coefficient(preset.value('contact.hertz_coefficient'), radius)
    k_h = hertz_stiffness(hertz_g, load)
    contacts = tuple(
        Contact(
            f'wheelset{w}.wheel{side}',
            {f'wheelset{w}.z': 1.0},
            {f'track{w}.z': 1.0} if flexible else GROUND,
            k_h,
            0.0,
            _bogie_x(preset, j) + _axle_dx(preset, k),
            0.0,
            load,
        )
        for j, k, w in wheelsets
        for side in SIDES
    )
    sensors = _sensors(
        preset,
        lambda j, k: {f'wheelset{2 * (j - 1) + k}.z': 1.0},
        'axle box (follows the wheelset vertically)',
    )
    notes = (
        (
            f'track under one wheel: K = {rail.stiffness:.4g} N/m, m_eff = {rail.mass:.4g} kg, '
            f'beta = {rail.beta:.4g} 1/m; Hertz k_H = {k_h:.4g} N/m at P0 = {load:.4g} N'
            if flexible
            else f'rigid track; Hertz k_H = {k_h:.4g} N/m at P0 = {load:.4g} N'
        ),
    )
    rolling = _checked_radius(preset, hertz_g * load ** (2.0 / 3.0))
    return _finish(preset, dofs, springs, contacts, sensors=sensors, rolling_radius=rolling, notes=notes)


class AbsorberDesign(NamedTuple):
    """Absorber of one axle box.

    Attributes:
        mass: Absorber mass (kg).
        stiffness: Absorber stiffness (N/m).
        damping: Absorber damping (N s/m).
        frequency: Absorber natural frequency sqrt(k/m)/(2 pi) (Hz).
    """

    mass: float
    stiffness: float
    damping: float
    frequency: float


def absorber_design(preset: Preset, modal_mass: float) -> AbsorberDesign | None:
    """The axle-box absorber of the preset, or None when it is off.

    Args:
        preset: Preset with the ``absorber.*`` parameters.
        modal_mass: M_TW, the P2 modal mass per axle box (kg): half the wheelset's unsprung
            mass plus the effective mass of one rail.

    Tunings (``absorber.tuning``) to a main mode of frequency f_t (``absorber.target_frequency``):
    ``seed001`` as seed 001 designs it, ``f_a = f_t`` with the damping ratio
    ``absorber.damping_ratio`` (recommended 0.12-0.2, mass ratio 0.15-0.2); ``den_hartog``,
    ``f_a = f_t / (1 + mu)``, ``zeta = sqrt(3 mu / (8 (1 + mu)^3))``; ``explicit``,
    ``absorber.frequency`` and ``absorber.damping_ratio``. Then ``k = m (2 pi f_a)^2``,
    ``c = 2 zeta m 2 pi f_a``.
    """
    if not preset.flag('absorber.enabled'):
        return None
    mu = preset.value('absorber.mass_ratio')
    if mu <= 0.0:
        msg = f'preset {preset.name}: absorber.mass_ratio must be > 0 when the absorber is enabled'
        raise PresetError(msg)
    mass = mu * modal_mass
    tuning = preset.text('absorber.tuning')
    if tuning == 'den_hartog':
        freq = preset.value('absorber.target_frequency') / (1.0 + mu)
        zeta = math.sqrt(3.0 * mu / (8.0 * (1.0 + mu) ** 3))
    elif tuning == 'seed001':
        freq = preset.value('absorber.target_frequency')
        zeta = preset.value('absorber.damping_ratio')
    else:
        freq = preset.value('absorber.frequency')
        zeta = preset.value('absorber.damping_ratio')
    omega = 2.0 * math.pi * freq
    return AbsorberDesign(mass, mass * omega**2, 2.0 * zeta * mass * omega, freq)


def _finish(
    preset: Preset,
    dofs: list[Dof],
    springs: list[Spring],
    contacts: tuple[Contact, ...],
    *,
    sensors: SensorMap,
    rolling_radius: float,
    beam: BeamSpan | None = None,
    notes: tuple[str, ...] = (),
) -> Model:
    outputs = _outputs(sensors)
    return Model.assembled(
        preset, dofs, springs, contacts, outputs, rolling_radius=rolling_radius, beam=beam, notes=notes
    )


#: Models that stream in the nonlinear engine (:mod:`railtwin.dynamics.nonlinear`, which imports
#: numba: import it only for these, so that the linear presets start without it).
NONLINEAR_MODELS = frozenset({'micro_suspended_monorail'})


def build_micro_suspended_linear(preset: Preset) -> Model:
    """Micro-suspended monorail (seed 003): the linearisation of its nonlinear model (modes, sweeps)."""
    from railtwin.dynamics.nonlinear.micro_suspended import build_micro_suspended  # noqa: PLC0415  # cycle

    return build_micro_suspended(preset).linear


BUILDERS: dict[str, Callable[[Preset], Model]] = {
    'suspended_monorail': build_suspended,
    'high_speed_slab_track': build_slab_track,
    'straddle_monorail': build_straddle,
    'micro_suspended_monorail': build_micro_suspended_linear,
}


def build_model(preset: Preset) -> Model:
    """Assemble the linear model of a preset (its ``model`` names the builder)."""
    try:
        builder = BUILDERS[preset.model]
    except KeyError:
        msg = f'preset {preset.name}: unknown model {preset.model!r} (known: {", ".join(BUILDERS)})'
        raise PresetError(msg) from None
    return builder(preset)


def checked_model(preset: Preset) -> Model:
    """The model of a preset, refused up front when it cannot be simulated.

    The one validation of a preset with what-ifs, for ``--set`` on the command line and for a
    parameter changed at run time in ``sim_node``: every value was checked on its own by
    :meth:`Preset.with_overrides` (a finite number in its range); here the assembled model is
    diagonalised as every simulation and modal analysis does first, so that a combination the
    solver cannot take (e.g. a stiffness of 1e30 N/m) is refused with the reason before anything
    runs, not at the next block.

    Raises:
        PresetError: The model cannot be assembled or diagonalised (named).
    """
    model = build_model(preset)
    try:
        modal_form(model)
    except (RailtwinError, np.linalg.LinAlgError, ValueError) as err:
        msg = f'preset {preset.name}: {err}'
        raise PresetError(msg) from None
    return model


def rolling_radius(preset: Preset) -> float:
    """Rolling radius under the static load (m)."""
    return build_model(preset).rolling_radius
