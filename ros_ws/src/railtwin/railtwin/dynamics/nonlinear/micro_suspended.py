"""Seed 003's micro-suspended monorail: 20 DOFs, Pacejka driving tyres, guide and stable wheels.

Bodies (seed 003 Fig. 1): the power bogie (``bogie1``, leading, x = +d/2), the non-power bogie
(``bogie2``, x = -d/2), the U-type suspender and the car body, each with lateral, vertical,
roll, pitch and yaw DOFs (4 x 5 = the paper's 20; no longitudinal DOF, so the x channels are
not modelled and the tyres' longitudinal slip is zero: free rolling at the imposed speed).

Heights are measured from the running surface of the driving wheels (z up; the vehicle hangs
below the beam): bogie centre at the wheel centre (+r), guide wheels and stable wheels
against the box girder's inner walls above it, the joint to the suspender below the slot,
suspender and car body further down.

Force elements of each bogie: four driving wheels (:class:`PacejkaTyre`, seed 003 eq. 1 and its
coefficients: radial load with lift-off, side force, aligning moment, camber from the roll);
four guide and four stable wheels (unilateral, across a clearance to the walls); the joint to
the suspender (translational springs, a roll spring and soft pitch and yaw springs: the bogies
steer under the suspender). Car body on the suspender: four rubber mounts (vertical and lateral).

Inputs: the vertical profile under each driving wheel (columns 0..7, the linear model's
contacts, fed by the usual excitations), then the route: curvature and cant at the two bogie
centres and the car centre, and the curve's slip velocity at each axle (see
:mod:`railtwin.dynamics.nonlinear.route`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railtwin.dynamics.model import G0, Dof, DofGroup, FloatArray, OutputPoint, Point
from railtwin.dynamics.nonlinear.engine import NonlinearModel
from railtwin.dynamics.nonlinear.linear import TrackInput, linearise
from railtwin.dynamics.nonlinear.route import Crosswind, Route
from railtwin.dynamics.nonlinear.system import (
    Element,
    NonlinearSystem,
    PacejkaTyre,
    SpringDamper,
    UnilateralContact,
    combine,
)
from railtwin.dynamics.params import Preset
from railtwin.layout import Axis, load_layout

BOGIES = (1, 2)
AXLES = (1, 2)
SIDES = (('L', 1.0), ('R', -1.0))
AXES = ('y', 'z', 'roll', 'pitch', 'yaw')
_GROUPS: dict[str, dict[str, DofGroup]] = {
    'carbody': {
        'y': 'carbody_lateral',
        'z': 'carbody_bounce',
        'roll': 'carbody_roll',
        'pitch': 'carbody_pitch',
        'yaw': 'carbody_yaw',
    },
    'suspender': dict.fromkeys(AXES, 'suspender'),
    'bogie': {
        'y': 'bogie_lateral',
        'z': 'bogie_bounce',
        'roll': 'bogie_roll',
        'pitch': 'bogie_pitch',
        'yaw': 'bogie_yaw',
    },
}
#: The 8 vertical track inputs come first; then per bogie j (0, 1) the route columns: curvature
#: at the bogie (walls), the centreline's offset and turn at the bogie from the suspender's
#: tangent, the cant difference bogie - centre, and the slip velocity V kappa at the bogie.
_N_TRACK = 8
_KAPPA, _OFFSET, _TURN, _CANT, _SLIP = (_N_TRACK + 2 * i for i in range(5))
_N_INPUTS = _N_TRACK + 10


def lateral(body: str, x: float, y: float, z: float) -> Point:  # noqa: ARG001  # y: no x DOF
    """Lateral displacement of the body point (x, y, z) from its centre: ``y + x yaw - z roll``."""
    return {f'{body}.y': 1.0, f'{body}.yaw': x, f'{body}.roll': -z}


def vertical(body: str, x: float, y: float) -> Point:
    """Vertical displacement of the body point (x, y): ``z + y roll - x pitch``."""
    return {f'{body}.z': 1.0, f'{body}.roll': y, f'{body}.pitch': -x}


@dataclass(frozen=True)
class _Geometry:
    d: float  # bogie distance
    b: float  # wheel base
    r: float  # wheel radius
    w: float  # driving wheels' lateral offset
    z_b: float  # bogie centre height
    z_s: float  # suspender centre height
    z_c: float  # car-body centre height
    z_j: float  # joint height
    z_m: float  # mount height

    def bogie_x(self, j: int) -> float:
        return self.d / 2 if j == 1 else -self.d / 2

    def axle_dx(self, k: int) -> float:
        return self.b / 2 if k == 1 else -self.b / 2


def _geometry(p: Preset) -> _Geometry:
    r = p.value('wheel.radius')
    return _Geometry(
        d=p.value('bogie.distance'),
        b=p.value('bogie.wheel_base'),
        r=r,
        w=p.value('wheel.lateral_offset'),
        z_b=r,
        z_s=-p.value('suspender.depth'),
        z_c=-p.value('carbody.depth'),
        z_j=-p.value('joint.depth'),
        z_m=-p.value('mount.depth'),
    )


def _dofs(p: Preset) -> list[Dof]:
    payload = p.value('load.aw3_payload') if p.text('load.case') == 'AW3' else 0.0
    scale = 1.0 + payload / p.value('carbody.mass')  # payload spread like the body (assumption)
    bodies = [('bogie1', 'bogie', 1.0), ('bogie2', 'bogie', 1.0), ('suspender', 'suspender', 1.0)]
    bodies.append(('carbody', 'carbody', scale))
    dofs = []
    for body, kind, s in bodies:
        inertia = {
            'y': p.value(f'{kind}.mass') * s,
            'z': p.value(f'{kind}.mass') * s,
            'roll': p.value(f'{kind}.roll_inertia') * s,
            'pitch': p.value(f'{kind}.pitch_inertia') * s,
            'yaw': p.value(f'{kind}.yaw_inertia') * s,
        }
        dofs += [Dof(f'{body}.{a}', body, a, _GROUPS[kind][a], inertia[a]) for a in AXES]  # type: ignore[arg-type]
    return dofs


def _bogie_elements(p: Preset, g: _Geometry, j: int, tyre_s0: float) -> list[Element]:
    body = f'bogie{j}'
    els: list[Element] = []
    k_t, c_t, v_min = p.value('tyre.stiffness'), p.value('tyre.damping'), p.value('tyre.v_min')
    k_g, c_g = p.value('guide.stiffness'), p.value('guide.damping')
    gap = p.value('guide.clearance')
    wall = p.value('guide.wall_offset')
    for k in AXLES:
        dx = g.axle_dx(k)
        col = 4 * (j - 1) + 2 * (k - 1)
        for n, (side, sy) in enumerate(SIDES):
            els.append(
                PacejkaTyre(
                    f'{body}.wheel{k}{side}',
                    radial={key: -v for key, v in vertical(body, dx, sy * g.w).items()},
                    lateral=lateral(body, dx, sy * g.w, -g.z_b),
                    yaw={f'{body}.yaw': 1.0},
                    roll={f'{body}.roll': 1.0},
                    stiffness=k_t,
                    damping=c_t,
                    s0=tyre_s0,
                    input=(col + n, 1.0),
                    lateral_input=(_SLIP + j - 1, dx),
                    v_min=v_min,
                )
            )
        # Guide (upper) and stable (lower) wheels against the walls, across the clearance; the
        # walls follow the curve: at dx from the bogie centre they are displaced by kappa dx^2 / 2.
        kappa_col = _KAPPA + j - 1
        for kind, height in (('guide', p.value('guide.height')), ('stable', p.value('stable.height'))):
            for side, sy in SIDES:
                row = {key: sy * v for key, v in lateral(body, dx, sy * wall, height - g.z_b).items()}
                els.append(
                    UnilateralContact.with_clearance(
                        f'{body}.{kind}{k}{side}',
                        row,
                        k_g,
                        c_g,
                        clearance=gap,
                        track_input=(kappa_col, -sy * dx * dx / 2.0),
                    )
                )
    return els


def _joint(p: Preset, g: _Geometry, j: int) -> list[Element]:
    """Bogie to suspender at the bogie centre, below the slot; the route's offsets between frames."""
    body, x = f'bogie{j}', g.bogie_x(j)
    z_jb, z_js = g.z_j - g.z_b, g.z_j - g.z_s
    lat = combine((1, lateral(body, 0.0, 0.0, z_jb)), (-1, lateral('suspender', x, 0.0, z_js)))
    ver = combine((1, vertical(body, 0.0, 0.0)), (-1, vertical('suspender', x, 0.0)))
    kj, cj = p.value('joint.stiffness'), p.value('joint.damping')
    cr = p.value('joint.rotational_damping')
    els: list[Element] = [
        SpringDamper(f'joint{j}.y', lat, kj, cj, input=(_OFFSET + j - 1, 1.0)),
        # The joint sits y_c beside the suspender's axis in a curve: its roll moves it vertically.
        SpringDamper(f'joint{j}.z', ver, kj, cj, coupling=({'suspender.roll': -1.0}, _OFFSET + j - 1)),
    ]
    rot = {
        'roll': (p.value('joint.roll_stiffness'), (_CANT + j - 1, 1.0)),
        'pitch': (p.value('joint.pitch_stiffness'), None),
        'yaw': (p.value('joint.yaw_stiffness'), (_TURN + j - 1, 1.0)),
    }
    for axis, (k, inp) in rot.items():
        row = combine((1, {f'{body}.{axis}': 1.0}), (-1, {f'suspender.{axis}': 1.0}))
        els.append(SpringDamper(f'joint{j}.{axis}', row, k, cr, input=inp))
    return els


def _mounts(p: Preset, g: _Geometry) -> list[Element]:
    """Four rubber mounts between the suspender and the car body (same route frame: no inputs)."""
    mx, my = p.value('mount.x'), p.value('mount.y')
    kz, cz = p.value('mount.vertical_stiffness'), p.value('mount.vertical_damping')
    ky, cy = p.value('mount.lateral_stiffness'), p.value('mount.lateral_damping')
    els: list[Element] = []
    for sx, end in ((1.0, 'front'), (-1.0, 'rear')):
        for side, sy in SIDES:
            x, y = sx * mx, sy * my
            els.append(
                SpringDamper(
                    f'mount.{end}{side}.z',
                    combine((1, vertical('suspender', x, y)), (-1, vertical('carbody', x, y))),
                    kz,
                    cz,
                )
            )
            els.append(
                SpringDamper(
                    f'mount.{end}{side}.y',
                    combine(
                        (1, lateral('suspender', x, y, g.z_m - g.z_s)),
                        (-1, lateral('carbody', x, y, g.z_m - g.z_c)),
                    ),
                    ky,
                    cy,
                )
            )
    return els


def _sensors(p: Preset, g: _Geometry) -> tuple[tuple[OutputPoint, ...], tuple[tuple[str, float], ...]]:
    """The sensors, and the body and route offset (m ahead of the car centre) of each."""
    layout = load_layout()
    floor_dx = p.value('sensors.floor_offset')
    floor_z = -p.value('sensors.floor_depth') - g.z_c
    mx, my = p.value('mount.x'), p.value('mount.y')
    points: dict[str, tuple[str, float, float, float, str]] = {
        'floor/mid': ('carbody', 0.0, 0.0, floor_z, 'car-body floor at x = 0'),
        'floor/front': ('carbody', floor_dx, 0.0, floor_z, f'car-body floor at x = +{floor_dx:g} m'),
        'floor/rear': ('carbody', -floor_dx, 0.0, floor_z, f'car-body floor at x = -{floor_dx:g} m'),
    }
    for j in BOGIES:
        points[f'bogie{j}/frame'] = (f'bogie{j}', 0.0, 0.0, 0.0, 'bogie frame centre')
        for k in AXLES:
            points[f'bogie{j}/axle{k}'] = (
                f'bogie{j}',
                g.axle_dx(k),
                0.0,
                0.0,
                'bogie frame at the driving-wheel axle',
            )
        sx = mx if j == 1 else -mx
        for side, sy in (('left', my), ('right', -my)):
            points[f'bogie{j}/air_spring_{side}'] = (
                'suspender',
                sx,
                sy,
                g.z_m - g.z_s,
                'U-type suspender at the car-body mount (the micro vehicle has no air springs)',
            )
    outputs, places = [], []
    centre = {'carbody': 0.0, 'suspender': 0.0, 'bogie1': g.bogie_x(1), 'bogie2': g.bogie_x(2)}
    for loc in layout.locations:
        if loc not in points:
            continue
        body, x, y, z, text = points[loc]
        rows: tuple[tuple[Axis, Point], ...] = (('y', lateral(body, x, y, z)), ('z', vertical(body, x, y)))
        for axis, row in rows:
            if layout.find(loc, axis) is not None:
                outputs.append(OutputPoint(loc, axis, row, text))
                places.append((body, centre[body] + x))
    return tuple(outputs), tuple(places)


class _Frame:
    """What a lateral accelerometer feels beyond its point's acceleration in the track frame.

    The DOFs are measured in the track frame (tangent and cant at each body's place), which
    turns with the curve; an accelerometer measures the specific force in its own axes, the
    body's rolled by ``theta`` (the body's roll DOF) on the cant ``phi``. Its lateral reading
    is, to first order in ``theta``, the point's acceleration in the track frame plus

        V^2 kappa cos(phi) + g sin(phi) + g theta cos(phi)

    (the frame's centripetal acceleration and the share of gravity the cant and the roll tip
    into the sensor's y axis), with ``kappa`` and ``phi`` at the sensor's place along the route.
    The vertical outputs stay the dynamic acceleration (gravity and the curve's vertical share
    are left out, as an AC-coupled sensor records them); the lateral ones carry the quasi-static
    part, as a DC-coupled sensor does, which is what the analysis's curve check reads.
    """

    def __init__(
        self,
        system: NonlinearSystem,
        route: Route,
        outputs: tuple[OutputPoint, ...],
        places: tuple[tuple[str, float], ...],
    ) -> None:
        names = system.dof_names
        self.route = route
        self.n_outputs = len(outputs)
        self.lateral = tuple(
            (i, x, names.index(f'{body}.roll'))
            for i, (o, (body, x)) in enumerate(zip(outputs, places, strict=True))
            if o.axis == 'y'
        )
        # The sensors share a few places along the car: the route is read once at each.
        self._offsets = np.unique([x for _, x, _ in self.lateral])
        self._place = np.searchsorted(self._offsets, [x for _, x, _ in self.lateral])
        self._columns = np.array([i for i, _, _ in self.lateral], dtype=np.intp)
        self._rolls = np.array([roll for _, _, roll in self.lateral], dtype=np.intp)

    def __call__(self, s: FloatArray, v: FloatArray, q: FloatArray) -> FloatArray:
        out = np.zeros((s.size, self.n_outputs))
        k, _, phi, _ = self.route.at(s[None, :] + self._offsets[:, None])
        cos, sin = np.cos(phi), np.sin(phi)
        frame = (v * v * k * cos + G0 * sin)[self._place].T  # per sensor, by its place
        out[:, self._columns] = frame + G0 * q[:, self._rolls] * cos[self._place].T
        return out


def _wind(p: Preset) -> Crosswind:
    return Crosswind(
        speed=p.value('wind.speed'),
        gust=p.value('wind.gust'),
        gust_start=p.value('wind.gust_start'),
        gust_duration=p.value('wind.gust_duration'),
        shape_coefficient=p.value('wind.shape_coefficient'),
        height_coefficient=p.value('wind.height_coefficient'),
        area=p.value('carbody.side_area'),
    )


class _Drive:
    """The route and the wind as inputs and loads of one block."""

    def __init__(self, system: NonlinearSystem, route: Route, wind: Crosswind, g: _Geometry) -> None:
        self.system, self.route, self.wind = system, route, wind
        names = system.dof_names
        self._xb = (g.bogie_x(1), g.bogie_x(2))
        bodies = (('bogie1', g.bogie_x(1)), ('bogie2', g.bogie_x(2)), ('suspender', 0.0), ('carbody', 0.0))
        self._bodies = tuple(
            (
                x,
                names.index(f'{b}.y'),
                names.index(f'{b}.yaw'),
                system.dofs[names.index(f'{b}.y')].inertia,
                system.dofs[names.index(f'{b}.yaw')].inertia,
            )
            for b, x in bodies
        )
        self._body_y = names.index('carbody.y')
        # Offsets along the car where the route is read: the centre, then each bogie.
        self._offsets = np.array([0.0, *self._xb])
        self._body_place = tuple(int(np.flatnonzero(self._offsets == x)[0]) for x, *_ in self._bodies)

    def __call__(self, s: FloatArray, v: FloatArray, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        nu, n = self.system.n_inputs, self.system.n
        W = np.zeros((s.size, 2 * nu))
        F = np.zeros((s.size, n))
        # The route at the body centre and at each bogie, read once for the block.
        kk, dkk, pp, dpp = self.route.at(s[None, :] + self._offsets[:, None])
        k0, dk0, phi0, dphi0 = kk[0], dkk[0], pp[0], dpp[0]
        for j, x in enumerate(self._xb):
            k, dk, phi, dphi = kk[j + 1], dkk[j + 1], pp[j + 1], dpp[j + 1]
            cols = {
                _KAPPA: (k, dk),
                _OFFSET: (x * x * (k0 / 3.0 + k / 6.0), x * x * (dk0 / 3.0 + dk / 6.0)),
                _TURN: (x * (k0 + k) / 2.0, x * (dk0 + dk) / 2.0),
                _CANT: (phi - phi0, dphi - dphi0),
            }
            for col, (value, slope) in cols.items():
                W[:, col + j] = value
                W[:, nu + col + j] = slope * v  # d/dt = slope along s times the speed
            W[:, _SLIP + j] = v * k
        acc = np.gradient(v, t) if s.size > 1 else np.zeros_like(v)
        for (_, iy, iyaw, mass, iz), j in zip(self._bodies, self._body_place, strict=True):
            k, dk, phi = kk[j], dkk[j], pp[j]
            F[:, iy] = -mass * (v * v * k + G0 * np.sin(phi))
            F[:, iyaw] = -iz * (acc * k + v * v * dk)
        F[:, self._body_y] += self.wind.force(t)
        return W, F


def build_micro_suspended(preset: Preset, route: Route | None = None) -> NonlinearModel:
    """The nonlinear model of seed 003's vehicle, with its linearisation at ``route.speed_ref``.

    ``route``: the route it runs (default: the preset's ``route.*`` curve).
    """
    g = _geometry(preset)
    dofs = _dofs(preset)
    # Drawn tyre compression: each driving wheel carries an eighth of the weight (the design
    # state); the equilibrium solve then shares the load as the stiffnesses say.
    weight = sum(d.inertia for d in dofs if d.axis == 'z') * G0
    tyre_s0 = weight / 8.0 / preset.value('tyre.stiffness')
    elements: list[Element] = []
    for j in BOGIES:
        elements += _bogie_elements(preset, g, j, tyre_s0)
        elements += _joint(preset, g, j)
    elements += _mounts(preset, g)
    # Joints and mounts carry the weight below them at the drawn position (preloads).
    system = NonlinearSystem.with_gravity(dofs, _with_preloads(dofs, elements), _N_INPUTS)
    outputs, places = _sensors(preset, g)
    inputs = [
        TrackInput(
            f'bogie{j}.wheel{k}{side}', g.bogie_x(j) + g.axle_dx(k), sy * g.w, f'bogie{j}.wheel{k}{side}'
        )
        for j in BOGIES
        for k in AXLES
        for side, sy in SIDES
    ]
    linear, _ = linearise(
        preset.name,
        preset,
        system,
        inputs,
        outputs,
        speed=preset.value('route.speed_ref'),
        rolling_radius=g.r - tyre_s0,
        notes=('linearised about the static equilibrium on straight track',),
    )
    runs = route or Route.of_preset(preset) or Route.straight()
    drive = _Drive(system, runs, _wind(preset), g)
    frame = _Frame(system, runs, outputs, places)
    return NonlinearModel(preset.name, preset, system, linear, outputs, loads=drive, frame=frame, route=route)


def _with_preloads(dofs: list[Dof], elements: list[Element]) -> list[Element]:
    """Vertical joint and mount springs preloaded with the weight they carry in the design state."""
    mass = {d.body: d.inertia for d in dofs if d.axis == 'z'}
    body_share = mass['carbody'] * G0 / 4.0
    joint_share = (mass['carbody'] + mass['suspender']) * G0 / 2.0
    out: list[Element] = []
    for e in elements:
        if isinstance(e, SpringDamper) and e.name.startswith('mount.') and e.name.endswith('.z'):
            out.append(SpringDamper(e.name, e.row, e.stiffness, e.damping, preload=body_share, input=e.input))
        elif isinstance(e, SpringDamper) and e.name.startswith('joint') and e.name.endswith('.z'):
            out.append(
                SpringDamper(
                    e.name,
                    e.row,
                    e.stiffness,
                    e.damping,
                    preload=joint_share,
                    input=e.input,
                    coupling=e.coupling,
                )
            )
        else:
            out.append(e)
    return out
