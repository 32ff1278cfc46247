"""The route: curvature and cant along distance, and the crosswind, as the engine's inputs.

Frames: every body's lateral, roll and yaw DOFs are measured in the track frame at its own
position along the route (the centreline's tangent and the cant there), so a vehicle that
follows the curve exactly has no deflection. What that frame does to the equations:

- inertial loads on a body of mass m at route position s (curvature kappa, 1/m, + to the left;
  cant phi, rad, right-handed about x, so a left curve raises the right side with phi < 0):
  lateral ``F_y = -m (V^2 kappa + g0 sin(phi))`` (centrifugal outwards, the canted gravity
  inwards: balanced at ``V^2 kappa = -g0 phi``); yaw ``M_z = -I_z d(V kappa)/dt`` (the frame turns
  at ``V kappa``, faster or slower along a transition);
- geometric inputs of elements joining bodies at different positions: over a distance x ahead
  of a body the centreline leaves its tangent by ``y_c = x^2 (kappa_0 / 3 + kappa_x / 6)`` and
  turns by ``x (kappa_0 + kappa_x) / 2`` (exact for a curvature linear in distance), and the cant
  changes by ``phi_x - phi_0``; a guide wheel at x from its bogie centre meets a wall displaced
  by ``y_c``; a tyre at x rolls sideways at ``V x kappa`` relative to its bogie's tangent.

A route is a table of (distance, curvature, cant) points, linear in between (a linear
curvature is a clothoid transition), held constant beyond its ends; :meth:`Route.curve` builds
the one-curve route of seed 003's cases, :meth:`Route.from_csv` reads a route file.

Crosswind (seed 003: the wind load after CJJ 96-2003, i.e. the Chinese load code's
``w = mu_s mu_z w0`` with the reference pressure ``w0 = v^2 / 1600`` kN/m^2, v in m/s, which is
``rho v^2 / 2`` with rho = 1.25 kg/m^3): a lateral force ``mu_s mu_z v(t)^2 / 1.6 * A`` (N) on the
car body's side area A, at the body's centre, from the left (+y) when the wind blows towards
-y. Gusts: a ``1 - cos`` rise and fall of the wind speed by ``gust`` m/s over ``gust_duration`` s
starting at ``gust_start``; the force follows the squared speed (quasi-steady).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from railtwin.dynamics.model import FloatArray
from railtwin.errors import PresetError

if TYPE_CHECKING:
    from railtwin.dynamics.params import Preset


@dataclass(frozen=True, eq=False)
class Route:
    """Curvature (1/m, + left) and cant (rad, + left side up) at route points (m), linear between.

    Attributes:
        distance: Increasing route distances (m), shape (P,).
        curvature: Curvature at those points (1/m).
        cant: Cant angle at those points (rad).
        origin: Where the route came from (for messages).
    """

    distance: FloatArray
    curvature: FloatArray
    cant: FloatArray
    origin: str = 'route'

    def __post_init__(self) -> None:  # noqa: D105  # validation
        d = self.distance
        if d.ndim != 1 or d.size < 1 or d.shape != self.curvature.shape or d.shape != self.cant.shape:
            msg = f'{self.origin}: distance, curvature and cant need one value each per route point'
            raise PresetError(msg)
        if not (
            np.all(np.isfinite(d)) and np.all(np.isfinite(self.curvature)) and np.all(np.isfinite(self.cant))
        ):
            msg = f'{self.origin}: route values must be finite'
            raise PresetError(msg)
        if np.any(np.diff(d) <= 0.0):
            msg = f'{self.origin}: route distances must increase strictly'
            raise PresetError(msg)
        if np.any(np.abs(self.cant) >= math.pi / 4):
            msg = f'{self.origin}: cant must be below 45 degrees (small-angle model)'
            raise PresetError(msg)

    @classmethod
    def straight(cls) -> Route:
        """Straight, level track."""
        return cls(np.zeros(1), np.zeros(1), np.zeros(1), 'straight route')

    @classmethod
    def curve(
        cls,
        *,
        radius: float,
        direction: str,
        start: float,
        transition: float,
        length: float,
        cant: float = 0.0,
    ) -> Route:
        """Straight, a linear transition into a circular arc, the arc, a transition out, straight.

        Args:
            radius: Arc radius (m).
            direction: ``left`` or ``right``.
            start: Distance where the entry transition begins (m).
            transition: Length of each transition (m), >= 0.
            length: Length of the circular arc (m).
            cant: Cant on the arc (rad, raising the outer side), ramped along the transitions.
        """
        if radius <= 0.0 or transition < 0.0 or length < 0.0:
            msg = 'route: radius must be > 0 m, transition and arc length >= 0 m'
            raise PresetError(msg)
        sign = 1.0 if direction == 'left' else -1.0
        k, phi = sign / radius, -sign * cant
        eps = 1e-9  # a zero-length transition is a step
        t = max(transition, eps)
        pts = [start, start + t, start + t + max(length, eps), start + 2 * t + max(length, eps)]
        return cls(
            np.array(pts),
            np.array([0.0, k, k, 0.0]),
            np.array([0.0, phi, phi, 0.0]),
            f'curve R {radius:g} m {direction}',
        )

    @classmethod
    def of_preset(cls, preset: Preset) -> Route | None:
        """The one-curve route of a preset's ``route.*`` parameters; None if it has none.

        A radius of 0 is straight track.
        """
        if not preset.has('route.radius'):
            return None
        radius = preset.value('route.radius')
        if radius <= 0.0:
            return cls.straight()
        return cls.curve(
            radius=radius,
            direction=preset.text('route.direction'),
            start=preset.value('route.start'),
            transition=preset.value('route.transition'),
            length=preset.value('route.arc_length'),
            cant=preset.value('route.cant'),
        )

    @classmethod
    def from_csv(cls, path: Path) -> Route:
        """A route file: a header ``distance_m,curvature_per_m,cant_rad`` and one point a line."""
        try:
            with path.open(newline='', encoding='utf-8') as fh:
                rows = list(csv.reader(fh))
        except OSError as exc:
            msg = f'{path}: cannot read the route file ({exc.strerror})'
            raise PresetError(msg) from None
        want = ['distance_m', 'curvature_per_m', 'cant_rad']
        if not rows or [c.strip() for c in rows[0]] != want:
            msg = f'{path}: a route file starts with the header {",".join(want)}'
            raise PresetError(msg)
        values = []
        for line, row in enumerate(rows[1:], start=2):
            if not row:
                continue
            try:
                values.append([float(c) for c in row])
            except ValueError:
                msg = f'{path}:{line}: not a number in {",".join(row)}'
                raise PresetError(msg) from None
            if len(values[-1]) != len(want):
                msg = f'{path}:{line}: need {len(want)} values, got {len(row)}'
                raise PresetError(msg)
        if not values:
            msg = f'{path}: the route file has no points'
            raise PresetError(msg)
        arr = np.array(values)
        return cls(arr[:, 0], arr[:, 1], arr[:, 2], str(path))

    def at(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Curvature (1/m), its slope along s (1/m^2), cant (rad) and its slope (rad/m) at s."""
        d = self.distance
        k = np.interp(s, d, self.curvature)
        phi = np.interp(s, d, self.cant)
        if d.size < 2:  # noqa: PLR2004  # one point: constant
            zero = np.zeros_like(np.asarray(s, dtype=np.float64))
            return k, zero, phi, zero
        seg = np.clip(np.searchsorted(d, s, side='right') - 1, 0, d.size - 2)
        inside = (s >= d[0]) & (s < d[-1])
        dk = np.where(inside, np.diff(self.curvature)[seg] / np.diff(d)[seg], 0.0)
        dphi = np.where(inside, np.diff(self.cant)[seg] / np.diff(d)[seg], 0.0)
        return k, dk, phi, dphi


@dataclass(frozen=True)
class Crosswind:
    """Steady crosswind with one ``1 - cos`` gust (seed 003's load model, see the module text).

    Attributes:
        speed: Mean wind speed (m/s), blowing towards -y (from the left) when positive.
        gust: Gust amplitude (m/s) added at its peak.
        gust_start: Time the gust starts (s).
        gust_duration: Gust duration (s).
        shape_coefficient: mu_s (1).
        height_coefficient: mu_z (1).
        area: Side area exposed (m^2).
    """

    speed: float
    gust: float = 0.0
    gust_start: float = 0.0
    gust_duration: float = 1.0
    shape_coefficient: float = 1.3
    height_coefficient: float = 1.0
    area: float = 1.0

    def wind_speed(self, t: FloatArray) -> FloatArray:
        """Wind speed (m/s) at times t (s)."""
        v = np.full(np.shape(t), self.speed, dtype=np.float64)
        if self.gust != 0.0 and self.gust_duration > 0.0:
            tau = (np.asarray(t) - self.gust_start) / self.gust_duration
            inside = (tau >= 0.0) & (tau <= 1.0)
            v = v + np.where(inside, 0.5 * self.gust * (1.0 - np.cos(2.0 * math.pi * tau)), 0.0)
        return v

    def force(self, t: FloatArray) -> FloatArray:
        """Lateral force on the body (N, +y is towards the left): ``-mu_s mu_z v|v| / 1.6 * A``."""
        v = self.wind_speed(t)
        return -self.shape_coefficient * self.height_coefficient * v * np.abs(v) / 1.6 * self.area
