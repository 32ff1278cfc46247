"""Excitations: what each wheel contact sees, as displacement u_i (m, up) and velocity u_i' (m/s).

Distance convention: ``s`` is the distance travelled by the car-body centre (m); contact i at
``x_i`` (from the body centre, forward +) is over the track point ``s + x_i``, so a wheel
``d`` metres behind another sees the same profile ``d / v`` seconds later.

Components (each a frozen record, evaluated for a given model):

- :class:`WheelOutOfRoundness`: radius deviation ``dr = A sin(n theta + phi)`` per wheel, with the
  wheel angle ``theta = s / r_rolling`` (seed 000 eq. 2; order 1 is eccentricity); a larger radius
  lifts the wheel centre, so ``u_i = dr``.
- :class:`TrackIrregularity`: a random vertical profile realised from a spectrum
  (:mod:`railtwin.dynamics.irregularity`), the same for the left and right wheels; or the
  guiding track's lateral position (alignment) under the guide wheels.
- :class:`CrossLevel`: a random height difference of the left and right running surfaces.
- :class:`PeriodicFeature`: a shape repeated every ``spacing`` (ribs, rail welds, finger plates).
- :class:`~railtwin.dynamics.beam.BeamDeflection`: deflection of the track-beam spans under the
  moving static wheel loads (one-way coupling).

For the time-domain simulator a component gives an *evaluator*: a matrix ``E`` (2 n_c, n_b) and
basis signals ``b(t)`` (n_b, N) with ``[u; u'] = E b``, so that shared signals (one wheel angle
for all wheels) are computed once. For the frequency domain it gives *harmonics*:
``u_i(s) = Re sum_h U[h, i] exp(i k_h s)`` with wavenumbers k_h (rad/m); in time at speed v the
line ``k_h`` has the frequency ``k_h v / (2 pi)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal, NamedTuple, Protocol, get_args

import numpy as np

from railtwin.dynamics.irregularity import RandomProfile
from railtwin.dynamics.modal import ComplexArray
from railtwin.dynamics.model import ContactAxis, FloatArray, Model
from railtwin.errors import PresetError

Shape = Literal['harmonic', 'cosine_dip', 'cosine_bump']
SHAPES: tuple[Shape, ...] = get_args(Shape)

_FEATURE_GRID = 2048
_FEATURE_HARMONICS = 512
_FEATURE_TOL = 1e-4


class Harmonics(NamedTuple):
    """Steady-state lines of an excitation.

    Attributes:
        wavenumber: k_h (rad/m), shape (H,).
        amplitude: U (m), complex, shape (H, n_contacts).
    """

    wavenumber: FloatArray
    amplitude: ComplexArray


class Evaluator(Protocol):
    """A component bound to a model, producing basis signals block after block."""

    @property
    def matrix(self) -> FloatArray:
        """The map (2 n_c, n_b) from the basis signals to the contacts' [u; u']."""
        ...

    def basis(self, distance: FloatArray, speed: FloatArray) -> FloatArray:
        """Basis signals (n_b, N) at the car-body distances (m) and speeds (m/s)."""
        ...

    def rebind(self, model: Model, distance: float) -> Evaluator:
        """The evaluator for a rebuilt model, carrying its state (distance: last sample, m)."""
        ...


class Component(Protocol):
    """An excitation component."""

    def evaluator(self, model: Model, sample_rate: float) -> Evaluator:
        """A fresh evaluator for the model and the sample rate (Hz)."""
        ...

    def harmonics(self, model: Model) -> Harmonics:
        """Steady-state lines for the model's contacts."""
        ...


@dataclass(frozen=True)
class WheelOutOfRoundness:
    """Out-of-roundness of wheels: ``dr = amplitude * sin(order * theta + phase)``.

    Attributes:
        order: Polygon order n (1 = eccentricity).
        amplitude: A (m).
        phase: phi (rad).
        wheels: Contact indices it applies to; empty = every wheel.
    """

    order: int
    amplitude: float
    phase: float = 0.0
    wheels: tuple[int, ...] = ()

    def _wheels(self, model: Model) -> tuple[int, ...]:
        n = model.n_wheels  # the running wheels, listed first; guide wheels are not eccentric here
        chosen = self.wheels or tuple(range(n))
        if any(not 0 <= i < n for i in chosen):
            msg = f'out-of-roundness: wheel index out of range 0..{n - 1}: {chosen}'
            raise PresetError(msg)
        return chosen

    def evaluator(self, model: Model, sample_rate: float) -> Evaluator:  # noqa: ARG002  # rate-free
        """A fresh evaluator for the model."""
        return _OorEvaluator.make((self,), model, theta0=0.0, s0=0.0)

    def harmonics(self, model: Model) -> Harmonics:
        """One line at k = n / r: ``Re(-i A exp(i phi) exp(i k s))`` on the chosen wheels."""
        amp = np.zeros((1, len(model.contacts)), dtype=np.complex128)
        amp[0, list(self._wheels(model))] = -1j * self.amplitude * np.exp(1j * self.phase)
        return Harmonics(np.array([self.order / model.rolling_radius]), amp)


@dataclass(frozen=True, eq=False)
class _OorEvaluator:
    """Out-of-roundness of one order on any number of wheels.

    The wheel angle's sine and cosine (and their rates) are the basis, each wheel's amplitude
    and phase are in the matrix, so a per-wheel or per-axle excitation costs what one does.
    """

    matrix: FloatArray
    components: tuple[WheelOutOfRoundness, ...]
    radius: float
    theta0: float
    s0: float

    @classmethod
    def make(
        cls, comps: tuple[WheelOutOfRoundness, ...], model: Model, *, theta0: float, s0: float
    ) -> _OorEvaluator:
        nc = len(model.contacts)
        matrix = np.zeros((2 * nc, 4))
        for comp in comps:
            a, phi = comp.amplitude, comp.phase
            for i in comp._wheels(model):  # noqa: SLF001  # the component's own helper
                matrix[i, :2] += (a * math.cos(phi), a * math.sin(phi))
                matrix[nc + i, 2:] += (a * math.cos(phi), -a * math.sin(phi))
        return cls(matrix, comps, model.rolling_radius, theta0, s0)

    def basis(self, distance: FloatArray, speed: FloatArray) -> FloatArray:
        n = self.components[0].order
        arg = n * (self.theta0 + (distance - self.s0) / self.radius)
        out = np.empty((4, arg.size))
        np.sin(arg, out=out[0])
        np.cos(arg, out=out[1])
        rate = speed * (n / self.radius)
        np.multiply(rate, out[1], out=out[2])
        np.multiply(rate, out[0], out=out[3])
        return out

    def rebind(self, model: Model, distance: float) -> Evaluator:
        # The wheel angle is continuous across a change of rolling radius.
        theta = self.theta0 + (distance - self.s0) / self.radius
        return _OorEvaluator.make(self.components, model, theta0=theta, s0=distance)


def _unique_positions(model: Model, axis: ContactAxis = 'z') -> tuple[FloatArray, FloatArray]:
    """Distinct positions of the contacts on ``axis``, and the map from their [z; z'] to every [u; u']."""
    chosen = model.contacts_on(axis)
    unique, inverse = np.unique(model.contact_x[list(chosen)], return_inverse=True)
    nc, nu = len(model.contacts), len(unique)
    matrix = np.zeros((2 * nc, 2 * nu))
    for i, j in zip(chosen, inverse, strict=True):
        matrix[i, j] = 1.0
        matrix[nc + i, nu + j] = 1.0
    return unique, matrix


@dataclass(frozen=True, eq=False)
class TrackIrregularity:
    """A random track profile: vertical under the running wheels, or the guiding track's alignment.

    ``axis`` z: the vertical profile, the same under the left and right wheels. ``axis`` y: the
    lateral position of the guiding track (alignment, positive left) under the guide wheels,
    the same for both walls (the track moves as a whole; gauge variation is not modelled).

    Attributes:
        profile: The realised periodic profile.
        description: What it is (spectrum, class, band).
        axis: The contacts it acts on.
    """

    profile: RandomProfile
    description: str = ''
    axis: ContactAxis = 'z'

    def evaluator(self, model: Model, sample_rate: float) -> Evaluator:  # noqa: ARG002  # rate-free
        """A fresh evaluator for the model."""
        return _ProfileEvaluator.of(model, self.profile, self.axis)

    def harmonics(self, model: Model) -> Harmonics:
        """Every realised harmonic, shifted to each position of a contact on the axis."""
        k = self.profile.wavenumbers
        amp = self.profile.coefficients[:, None] * np.exp(1j * np.outer(k, model.contact_x))
        return Harmonics(k, amp * model.contact_mask(self.axis)[None, :])


def _sides(model: Model) -> FloatArray:
    """+1/2 for the left running wheels (y > 0), -1/2 for the right ones, 0 for the rest."""
    return np.array([0.5 * float(np.sign(c.y)) if c.axis == 'z' else 0.0 for c in model.contacts])


@dataclass(frozen=True, eq=False)
class CrossLevel:
    """Cross-level: a random difference c of the left and right running surfaces' heights.

    The left running wheels (``y > 0``) meet ``+c/2`` and the right ones ``-c/2`` (the mean of
    the two surfaces is the vertical profile, :class:`TrackIrregularity`); a wheel on the centre
    line meets none. It rolls a model whose wheels sit apart and whose bodies roll; in a model
    without roll the halves cancel at the common point (exactly: the physics of that model).

    Attributes:
        profile: The realised periodic profile of c (m, left minus right).
        description: What it is (spectrum, class, band).
    """

    profile: RandomProfile
    description: str = ''

    def evaluator(self, model: Model, sample_rate: float) -> Evaluator:  # noqa: ARG002  # rate-free
        """A fresh evaluator for the model."""
        return _ProfileEvaluator.of(model, self.profile, 'z', cross=True)

    def harmonics(self, model: Model) -> Harmonics:
        """Every realised harmonic, shifted to each running wheel's position, halved by side."""
        k = self.profile.wavenumbers
        amp = self.profile.coefficients[:, None] * np.exp(1j * np.outer(k, model.contact_x))
        return Harmonics(k, amp * _sides(model)[None, :])


#: A track profile along x (m): height z (m) and slope dz/dx (1) at every point.
ProfileFn = Callable[[FloatArray], tuple[FloatArray, FloatArray]]


@dataclass(frozen=True, eq=False)
class _ProfileEvaluator:
    """Displacement and velocity inputs of a fixed track profile under every contact.

    Serves the random irregularity and the periodic features alike: both are a height along
    the track that each wheel meets at its own position; the velocity is slope times speed.
    """

    matrix: FloatArray
    positions: FloatArray
    profile: ProfileFn
    axis: ContactAxis = 'z'
    cross: bool = False

    @classmethod
    def of(
        cls, model: Model, profile: ProfileFn, axis: ContactAxis, *, cross: bool = False
    ) -> _ProfileEvaluator:
        """The profile under every contact on ``axis``; ``cross``: +-1/2 of it by side (cross-level)."""
        unique, matrix = _unique_positions(model, axis)
        if cross:
            matrix *= np.tile(_sides(model), 2)[:, None]
        return cls(matrix, unique, profile, axis, cross)

    def basis(self, distance: FloatArray, speed: FloatArray) -> FloatArray:
        x = distance[None, :] + self.positions[:, None]
        z, slope = self.profile(x)
        return np.concatenate([z, slope * speed[None, :]])

    def rebind(self, model: Model, distance: float) -> Evaluator:  # noqa: ARG002  # stateless
        return _ProfileEvaluator.of(model, self.profile, self.axis, cross=self.cross)


@dataclass(frozen=True)
class PeriodicFeature:
    """A shape repeated along the track every ``spacing``.

    Attributes:
        name: Feature name (``ribs``, ``rail_joints``, ``finger_plates``...).
        spacing: Repeat distance (m).
        amplitude: Amplitude of the shape (m): depth of a dip, height of a bump, or the
            amplitude of a harmonic.
        shape: ``harmonic`` (``A sin(2 pi xi / spacing)``), ``cosine_dip``
            (``-A/2 (1 - cos(2 pi xi / length))`` over ``0 <= xi < length``) or ``cosine_bump``.
        length: Length of a dip or bump (m).
        offset: Track position of the first feature (m).
    """

    name: str
    spacing: float
    amplitude: float
    shape: Shape = 'harmonic'
    length: float = 1.0
    offset: float = 0.0

    def __post_init__(self) -> None:
        """Check the geometry once."""
        if self.shape not in SHAPES:
            msg = f'feature {self.name}: unknown shape {self.shape!r} (expected {", ".join(SHAPES)})'
            raise PresetError(msg)
        if self.shape != 'harmonic' and not 0.0 < self.length <= self.spacing:
            msg = f'feature {self.name}: length {self.length:g} m must be in (0, spacing {self.spacing:g} m]'
            raise PresetError(msg)

    @classmethod
    def from_stiffness_variation(
        cls,
        name: str,
        spacing: float,
        *,
        static_load: float,
        stiffness: float,
        variation: float,
        offset: float = 0.0,
    ) -> PeriodicFeature:
        """Equivalent profile of a support stiffness varying as ``k (1 + variation sin(2 pi x / spacing))``.

        Under the static wheel load P the track deflects ``P / k(x)``, i.e. to first order in the
        variation ``P / k - (P variation / k) sin(2 pi x / spacing)``: a harmonic profile of
        amplitude ``P variation / k`` (a stiffer spot stands higher). The parametric (time-varying
        stiffness) effect is neglected, which is consistent to first order for small variations.

        Args:
            name: Feature name (e.g. ``ribs``).
            spacing: Repeat distance (m).
            static_load: Static wheel load P (N).
            stiffness: Mean support stiffness under one wheel k (N/m).
            variation: Relative stiffness variation (1), |variation| < 1.
            offset: Track position of the first stiffest point minus a quarter spacing (m).
        """
        if not (stiffness > 0 and abs(variation) < 1):
            msg = f'feature {name}: need stiffness > 0 and |variation| < 1 (got {stiffness:g}, {variation:g})'
            raise PresetError(msg)
        return cls(name, spacing, static_load * variation / stiffness, 'harmonic', offset=offset)

    def profile(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Profile (m) and slope (1) at track positions x (m)."""
        xi = np.mod(x - self.offset, self.spacing)
        if self.shape == 'harmonic':
            k = 2.0 * math.pi / self.spacing
            return self.amplitude * np.sin(k * xi), self.amplitude * k * np.cos(k * xi)
        k = 2.0 * math.pi / self.length
        inside = xi < self.length
        sign = -1.0 if self.shape == 'cosine_dip' else 1.0
        z = np.where(inside, sign * 0.5 * self.amplitude * (1.0 - np.cos(k * xi)), 0.0)
        slope = np.where(inside, sign * 0.5 * self.amplitude * k * np.sin(k * xi), 0.0)
        return z, slope

    def evaluator(self, model: Model, sample_rate: float) -> Evaluator:  # noqa: ARG002  # rate-free
        """A fresh evaluator for the model."""
        return _ProfileEvaluator.of(model, self.profile, 'z')

    def harmonics(self, model: Model) -> Harmonics:
        """Fourier lines of the shape (FFT over one spacing, up to 512 lines above 1e-4 of the largest)."""
        grid = np.arange(_FEATURE_GRID) * (self.spacing / _FEATURE_GRID) + self.offset
        z, _ = self.profile(grid)
        spec = np.fft.rfft(z)[1 : _FEATURE_HARMONICS + 1] * (2.0 / _FEATURE_GRID)
        h = np.arange(1, spec.size + 1)
        keep = np.abs(spec) >= _FEATURE_TOL * (np.max(np.abs(spec)) or 1.0)
        k = 2.0 * math.pi * h[keep] / self.spacing
        # z(x) = Re sum c_h exp(i k_h (x - offset)); contact i sees x = s + x_i.
        coef = spec[keep] * np.exp(-1j * k * self.offset)
        amp = coef[:, None] * np.exp(1j * np.outer(k, model.contact_x))
        return Harmonics(k, amp * model.contact_mask('z')[None, :])


@dataclass(frozen=True)
class Excitation:
    """The sum of excitation components.

    Attributes:
        components: The components.
        description: One line per component, for reports.
    """

    components: tuple[Component, ...] = ()
    description: tuple[str, ...] = field(default=())

    def evaluators(self, model: Model, sample_rate: float) -> tuple[Evaluator, ...]:
        """Fresh evaluators of every component; out-of-roundness of one order shares one (its basis)."""
        oor: dict[int, list[WheelOutOfRoundness]] = {}
        out: list[Evaluator] = []
        for c in self.components:
            if isinstance(c, WheelOutOfRoundness):
                oor.setdefault(c.order, []).append(c)
            else:
                out.append(c.evaluator(model, sample_rate))
        merged = [_OorEvaluator.make(tuple(cs), model, theta0=0.0, s0=0.0) for cs in oor.values()]
        return (*merged, *out)

    def harmonics(self, model: Model) -> Harmonics:
        """All steady-state lines of all components."""
        parts = [c.harmonics(model) for c in self.components]
        if not parts:
            return Harmonics(np.zeros(0), np.zeros((0, len(model.contacts)), dtype=np.complex128))
        return Harmonics(
            np.concatenate([p.wavenumber for p in parts]),
            np.concatenate([p.amplitude for p in parts]),
        )

    def plus(self, *components: Component, description: Sequence[str] = ()) -> Excitation:
        """A copy with more components."""
        return Excitation(self.components + components, self.description + tuple(description))
