"""The linear vehicle(-track) model: named degrees of freedom, springs, contacts, outputs.

Conventions (written down once):

- Vehicle axes REP 103: x forward, y left, z up. Positions x are measured from the car-body
  centre (m), forward positive.
- Every DOF has a name (``carbody.z``, ``bogie1.pitch``, ``wheelset3.z`` ...), an axis and a
  group; the group says what kind of motion it is and drives the mode classification.
  Lateral DOFs (``y``, ``roll``, ``yaw``) fit the same scheme (``micro_suspended_monorail``).
- Pitch is the right-handed rotation about y (nose down positive), so a point of a body at
  ``x`` (relative to the body centre) moves ``z - x * pitch`` vertically.
- q are displacements from static equilibrium (m, rad). The equations of motion are
  ``M q'' + C q' + K q = Kw u + Cw u'`` with ``u`` (m) the wheel-contact displacement inputs
  (wheel out-of-roundness plus track profile under each contact, positive up) and ``u'`` their
  time derivatives (m/s).
- An element joins two points ``a`` and ``b`` (linear combinations of DOFs; ``b`` empty for the
  ground); a contact adds its input ``u_i`` on the ``b`` side: elongation ``a.q - b.q - u_i``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import numpy as np
import numpy.typing as npt

from railtwin.dynamics.params import Preset
from railtwin.dynamics.track import BeamSpan
from railtwin.errors import PresetError
from railtwin.layout import Axis

#: Standard gravity (m/s^2).
G0 = 9.80665

DofAxis = Literal['x', 'y', 'z', 'roll', 'pitch', 'yaw']
DofGroup = Literal[
    'carbody_bounce',
    'carbody_pitch',
    'bogie_bounce',
    'bogie_pitch',
    'wheelset_bounce',
    'track',
    'absorber',
    'carbody_lateral',
    'carbody_roll',
    'carbody_yaw',
    'bogie_lateral',
    'bogie_roll',
    'bogie_yaw',
    'suspender',
]
DOF_GROUPS: tuple[DofGroup, ...] = get_args(DofGroup)
#: What a contact's input moves: a running wheel (z) or a guide wheel (y).
ContactAxis = Literal['y', 'z']
FloatArray = npt.NDArray[np.floating[Any]]

#: A point of the model: vertical displacement = sum of coefficient * DOF (DOF name -> m per unit).
Point = Mapping[str, float]
GROUND: Point = {}


@dataclass(frozen=True)
class Dof:
    """One degree of freedom.

    Attributes:
        name: Unique name, ``<body>.<axis>``.
        body: The body it belongs to.
        axis: Translation or rotation axis.
        group: Kind of motion (for the mode classification).
        inertia: Mass (kg) for translations, moment of inertia (kg m^2) for rotations.
    """

    name: str
    body: str
    axis: DofAxis
    group: DofGroup
    inertia: float


@dataclass(frozen=True)
class Spring:
    """A linear spring and a parallel viscous damper between two points.

    Attributes:
        name: Element name.
        a: First point.
        b: Second point (``GROUND`` for the fixed ground).
        stiffness: Stiffness (N/m).
        damping: Damping (N s/m).
    """

    name: str
    a: Point
    b: Point
    stiffness: float
    damping: float


@dataclass(frozen=True)
class Contact:
    """A wheel contact: a spring-damper whose ``b`` side carries the input ``u_i``.

    Running wheels (``axis`` z) carry the vehicle and meet the vertical profile; guide wheels
    (``axis`` y) meet the guiding track's lateral position (alignment, positive left). Builders
    list the running wheels first, so contact ``i`` is running wheel ``i`` for ``i < n_wheels``.

    Attributes:
        name: Wheel name, e.g. ``bogie1.wheel1L``.
        a: The wheel point (on the bogie, the wheelset...), along ``axis``.
        b: The track point (``GROUND`` for a rigid track).
        stiffness: Contact stiffness: tyre, or linearised Hertz (N/m).
        damping: Contact damping (N s/m).
        x: Longitudinal position from the car-body centre (m, forward +).
        y: Lateral position (m, left +).
        static_load: Static vertical wheel load (N); 0 for a guide wheel.
        axis: ``z`` for a running wheel, ``y`` for a guide wheel.
    """

    name: str
    a: Point
    b: Point
    stiffness: float
    damping: float
    x: float
    y: float
    static_load: float
    axis: ContactAxis = 'z'


@dataclass(frozen=True)
class OutputPoint:
    """Where a sensor of the layout sits on the model.

    The output is the acceleration of ``point`` plus ``g0`` times the angle ``tilt`` (rad): a
    lateral accelerometer on a rolled body reads the component of gravity along its tilted axis
    too (specific force, ``a_y + g0 roll`` for a small roll; REP 103 signs). A vertical channel
    leaves it empty: its tilt term is of second order.

    Attributes:
        location: Layout location, e.g. ``floor/front``.
        axis: Vehicle axis of the channel.
        point: Model point (its acceleration is the output, m/s^2).
        description: What the point is, in words.
        tilt: The sensor's tilt about the axis that turns its measuring axis towards z (rad per
            unit DOF); empty for none.
    """

    location: str
    axis: Axis
    point: Point
    description: str
    tilt: Point = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Model:
    """A linear model assembled from a preset.

    Attributes:
        name: Preset name.
        preset: The effective preset it was built from.
        dofs: Degrees of freedom, in matrix order.
        springs: Suspension elements.
        contacts: Wheel contacts, in input order.
        outputs: Modelled sensor channels.
        M: Mass matrix (n, n).
        C: Damping matrix (n, n).
        K: Stiffness matrix (n, n).
        Kw: Input stiffness matrix (n, n_contacts): forces per unit contact displacement.
        Cw: Input damping matrix (n, n_contacts): forces per unit contact velocity.
        rolling_radius: Rolling radius under the static load (m).
        beam: Track-beam spans (one-way coupling), or None.
        notes: Modelling notes for reports.
    """

    name: str
    preset: Preset
    dofs: tuple[Dof, ...]
    springs: tuple[Spring, ...]
    contacts: tuple[Contact, ...]
    outputs: tuple[OutputPoint, ...]
    M: FloatArray
    C: FloatArray
    K: FloatArray
    Kw: FloatArray
    Cw: FloatArray
    rolling_radius: float
    beam: BeamSpan | None = None
    notes: tuple[str, ...] = field(default=())

    @classmethod
    def assembled(
        cls,
        preset: Preset,
        dofs: Sequence[Dof],
        springs: Sequence[Spring],
        contacts: Sequence[Contact],
        outputs: tuple[OutputPoint, ...],
        *,
        rolling_radius: float,
        beam: BeamSpan | None = None,
        notes: tuple[str, ...] = (),
    ) -> Model:
        """The model of these parts, named after the preset, its matrices assembled (:func:`assemble`)."""
        axes = [c.axis for c in contacts]
        if 'z' in axes[axes.index('y') :] if 'y' in axes else False:
            msg = f'model {preset.name}: running wheels must be listed before the guide wheels'
            raise PresetError(msg)
        parts = (tuple(dofs), tuple(springs), tuple(contacts))
        return cls(preset.name, preset, *parts, outputs, *assemble(*parts), rolling_radius, beam, notes)

    @property
    def dof_names(self) -> tuple[str, ...]:
        """DOF names in matrix order."""
        return tuple(d.name for d in self.dofs)

    @property
    def contact_x(self) -> FloatArray:
        """Longitudinal contact positions (m)."""
        return np.array([c.x for c in self.contacts])

    @property
    def n_wheels(self) -> int:
        """Number of running wheels (the vertical contacts, listed first)."""
        return sum(c.axis == 'z' for c in self.contacts)

    def contacts_on(self, axis: ContactAxis) -> tuple[int, ...]:
        """Indices of the contacts whose input is along ``axis``."""
        return tuple(i for i, c in enumerate(self.contacts) if c.axis == axis)

    def contact_mask(self, axis: ContactAxis) -> FloatArray:
        """1 for the contacts whose input is along ``axis``, 0 for the others (n_contacts,)."""
        return np.array([1.0 if c.axis == axis else 0.0 for c in self.contacts])

    def index(self, dof: str) -> int:
        """Matrix index of a DOF."""
        try:
            return self.dof_names.index(dof)
        except ValueError:
            msg = f'model {self.name}: no DOF {dof!r}'
            raise PresetError(msg) from None

    def vector(self, point: Point) -> FloatArray:
        """A point as a row vector over the DOFs."""
        row = np.zeros(len(self.dofs))
        for name, coef in point.items():
            row[self.index(name)] += coef
        return row

    def _rows(self, points: Sequence[Point]) -> FloatArray:
        """Points as rows over the DOFs (len(points), n)."""
        return np.array([self.vector(p) for p in points]).reshape(len(points), len(self.dofs))

    def output_matrix(self) -> FloatArray:
        """Rows of the modelled outputs over the DOFs (n_outputs, n)."""
        return self._rows([o.point for o in self.outputs])

    def tilt_matrix(self) -> FloatArray:
        """Gravity's share of the outputs (n_outputs, n): ``g0`` times each sensor's tilt row."""
        return G0 * self._rows([o.tilt for o in self.outputs])

    def gravity_load(self) -> FloatArray:
        """Generalised gravity forces (N, N m): -m g on every vertical translation."""
        return np.array([-d.inertia * G0 if d.axis == 'z' else 0.0 for d in self.dofs])

    def static_deflection(self) -> dict[str, float]:
        """Static displacement of every DOF under gravity (m, rad), from K q = F_gravity."""
        q = np.linalg.solve(self.K, self.gravity_load())
        return dict(zip(self.dof_names, (float(v) for v in q), strict=True))


def body_point(body: str, x: float) -> Point:
    """The point of a rigid body (bounce and pitch DOFs) at ``x`` from its centre (m)."""
    return {f'{body}.z': 1.0, f'{body}.pitch': -x}


def assemble(
    dofs: tuple[Dof, ...], springs: tuple[Spring, ...], contacts: tuple[Contact, ...]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Mass, damping, stiffness and input matrices (M, C, K, Kw, Cw) of the elements."""
    names = [d.name for d in dofs]
    n = len(dofs)

    def vec(point: Point) -> FloatArray:
        row = np.zeros(n)
        for name, coef in point.items():
            row[names.index(name)] += coef
        return row

    M = np.diag([d.inertia for d in dofs])
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    Kw = np.zeros((n, len(contacts)))
    Cw = np.zeros((n, len(contacts)))
    for s in springs:
        d = vec(s.a) - vec(s.b)
        K += s.stiffness * np.outer(d, d)
        C += s.damping * np.outer(d, d)
    for i, c in enumerate(contacts):
        d = vec(c.a) - vec(c.b)
        K += c.stiffness * np.outer(d, d)
        C += c.damping * np.outer(d, d)
        Kw[:, i] = c.stiffness * d
        Cw[:, i] = c.damping * d
    return M, C, K, Kw, Cw
