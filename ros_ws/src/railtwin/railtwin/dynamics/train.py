"""The straddle-monorail train as seed 002 ran it: identical cars joined by couplers.

Every car is the preset's one-car model (:func:`~railtwin.dynamics.vehicles.build_straddle`:
body and two bogies in bounce, pitch, sway, roll and yaw, on air springs, running tyres and
guide and stabilising wheels), its DOFs and elements renamed ``car<c>.<name>``; car 1 leads. Seed 002
models the mid-train because "the dynamics of the mid-train is the same" and gives one set of
car parameters (Table 1), so the head and tail cars are the middle car too (assumption: the
cab ends and the non-powered bogie of the end cars change their mass distribution, which the
seed does not give).

Positions are measured from the body centre of the measured car (``train.measured_car``,
seed 002: the second car), forward positive, so that the excitations' convention (contact i is
over the track point ``s + x_i``) holds for the whole train and ``s`` is the distance of the
measured car. Car c has its centre at ``(measured - c) * train.car_spacing``.

Couplers (seed 002 section 2.2): rubber elements that transmit "only the longitudinal force",
the torsional stiffness being very small, with the pull acting at an arm ``f`` from the body
centre (the moments ``T = F f`` of eq. 1). In a vertical model at constant speed the coupler
force comes from the bodies' pitch alone: a coupler head at the arm ``f`` below the body centre
moves ``f * pitch`` longitudinally, so the coupler is a spring of stiffness ``K_T`` on the
coordinate ``f (pitch_c - pitch_c+1)``: a pitch-pitch coupling of ``K_T f^2`` (N m/rad), and no
vertical force. The coupler head on the body's centre line does not move longitudinally with
its yaw, and it carries no side force: laterally the cars are independent.

The sensor outputs are those of the measured car.
"""

from __future__ import annotations

from railtwin.dynamics.model import Contact, Dof, Model, OutputPoint, Point, Spring
from railtwin.dynamics.params import Preset
from railtwin.dynamics.vehicles import build_straddle
from railtwin.errors import PresetError


def car_prefix(car: int) -> str:
    """DOF-name prefix of car ``car`` (1 = leading car)."""
    return f'car{car}.'


def _renamed(point: Point, prefix: str) -> Point:
    return {prefix + name: coef for name, coef in point.items()}


def _car_of(model: Model, prefix: str, dx: float) -> tuple[list[Dof], list[Spring], list[Contact]]:
    dofs = [Dof(prefix + d.name, prefix + d.body, d.axis, d.group, d.inertia) for d in model.dofs]
    springs = [
        Spring(prefix + s.name, _renamed(s.a, prefix), _renamed(s.b, prefix), s.stiffness, s.damping)
        for s in model.springs
    ]
    contacts = [
        Contact(
            prefix + c.name,
            _renamed(c.a, prefix),
            _renamed(c.b, prefix),
            c.stiffness,
            c.damping,
            c.x + dx,
            c.y,
            c.static_load,
            c.axis,
        )
        for c in model.contacts
    ]
    return dofs, springs, contacts


def train_geometry(preset: Preset) -> tuple[int, int, float]:
    """(number of cars, measured car, body-centre spacing in m) of the preset, checked."""
    cars = round(preset.value('train.cars'))
    measured = round(preset.value('train.measured_car'))
    spacing = preset.value('train.car_spacing')
    if cars < 1 or not 1 <= measured <= cars:
        msg = f'preset {preset.name}: train.measured_car {measured} must be a car of the {cars}-car train'
        raise PresetError(msg)
    if cars > 1 and spacing < preset.value('bogie.distance') + preset.value('bogie.wheel_base'):
        msg = (
            f'preset {preset.name}: train.car_spacing {spacing:g} m is shorter than a car '
            f'(bogie distance + wheel base)'
        )
        raise PresetError(msg)
    return cars, measured, spacing


def build_train(preset: Preset) -> Model:
    """The train model of a straddle preset: every car, couplers, outputs on the measured car."""
    car = build_straddle(preset)
    cars, measured, spacing = train_geometry(preset)
    dofs: list[Dof] = []
    springs: list[Spring] = []
    contacts: list[Contact] = []
    for c in range(1, cars + 1):
        d, s, k = _car_of(car, car_prefix(c), (measured - c) * spacing)
        dofs += d
        springs += s
        contacts += k
    arm = preset.value('coupler.arm')
    for c in range(1, cars):
        springs.append(
            Spring(
                f'coupler{c}',
                {f'{car_prefix(c)}carbody.pitch': arm},
                {f'{car_prefix(c + 1)}carbody.pitch': arm},
                preset.value('coupler.stiffness'),
                preset.value('coupler.damping'),
            )
        )
    prefix = car_prefix(measured)
    outputs = tuple(
        OutputPoint(o.location, o.axis, _renamed(o.point, prefix), f'car {measured}: {o.description}')
        for o in car.outputs
    )
    pitch = preset.value('coupler.stiffness') * arm**2
    notes = (
        (
            f'{cars}-car train, body centres {spacing:g} m apart, couplers K_T f^2 = {pitch:.4g} N m/rad '
            f'in pitch; sensors on car {measured}'
        ),
    )
    # Every car's running tyres first, then the guide and stabilising wheels (the Model's order).
    contacts = [c for c in contacts if c.axis == 'z'] + [c for c in contacts if c.axis != 'z']
    return Model.assembled(
        preset,
        dofs,
        springs,
        contacts,
        outputs,
        rolling_radius=car.rolling_radius,
        beam=car.beam,
        notes=car.notes + notes,
    )
