"""Curves: the quasi-static lateral acceleration at the floor against the track plane's.

In a curve of curvature kappa (1/m, + to the left) and cant phi (rad, right-handed about x: a
left curve raises its right side with phi < 0), a floor that stayed in the track plane would
feel the lateral specific force (REP 103: y to the left)

    a_plane = V^2 kappa cos(phi) + g sin(phi)

(the centripetal acceleration less the share of gravity the cant takes; it is 0 at the
balance speed ``V^2 kappa = -g tan(phi)``, and it is the cant deficiency expressed as an
acceleration). What the floor's lateral accelerometer shows instead, averaged over the curve,
tells how the car body takes the curve: about ``a_plane`` for a body that follows the track
plane, more when the body rolls outwards on its suspension (a train), less, down to 0, when it
swings out like a pendulum (a suspended monorail, whose body leans into the resultant).

Per pass of the vehicle through the full-curvature part of a route's curve (where ``|kappa|``
is within ``BODY_FRACTION`` of the curve's largest), the mean of the floor's lateral channel
(block means: the vibration averages out over the pass) is compared with the mean of
``a_plane`` at the same instants; the ratio is the pass's quasi-static balance. The vehicle's
distance comes from the odometry (``SpeedTrack.at``) at the car centre, so only ``floor/mid``
(at the centre) is used. Curves come from a route (``railtwin.dynamics.nonlinear.route``):
a route file or a preset's route.

``LATERAL_LIMIT`` (m/s^2): the uncompensated lateral acceleration a passenger tolerates in a
steady curve, a stated assumption after EN 13803's usual 1.0 m/s^2 (about 150 mm of cant
deficiency on standard gauge); a pass whose measured mean exceeds it is marked.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from railtwin.analysis.speed import SpeedTrack
from railtwin.blocks import NS_PER_S, AccelBlock
from railtwin.layout import STANDARD_GRAVITY as G0

if TYPE_CHECKING:  # the route is read, not built here: the nonlinear dynamics load numba
    from railtwin.dynamics.nonlinear.route import Route

#: A route point with less curvature than this is straight (1/m; R 10 km).
MIN_CURVATURE = 1e-4
#: The full-curvature part of a curve: |kappa| at least this share of the curve's largest.
BODY_FRACTION = 0.95
#: Blocks a pass needs before it is reported (0.1 s each at the usual block size).
MIN_BLOCKS = 5
#: The comfort limit of the measured quasi-static lateral acceleration (m/s^2), see above.
LATERAL_LIMIT = 1.0
#: Below this ``|a_plane|`` (m/s^2), near the balance speed, a ratio means nothing (NaN).
MIN_PLANE = 0.05
#: Passes kept for the report.
MAX_PASSES = 1000
#: The location whose lateral channel is used (at the car centre, where the odometry is).
LOCATION = 'floor/mid'


@dataclass(frozen=True)
class Curve:
    """The full-curvature part of one curve of the route.

    Attributes:
        index: Curves in route order, from 1.
        start_m: Distance where the full curvature begins (m).
        end_m: Where it ends (m).
        curvature: The curve's largest curvature (1/m, + left; the arc's for a circular arc).
        cant: The cant there (rad).
    """

    index: int
    start_m: float
    end_m: float
    curvature: float
    cant: float

    @property
    def radius(self) -> float:
        """Radius (m)."""
        return 1.0 / abs(self.curvature)

    @property
    def direction(self) -> str:
        """``left`` or ``right``."""
        return 'left' if self.curvature > 0 else 'right'


@dataclass(frozen=True)
class CurvePass:
    """One pass of a source through a curve's full-curvature part.

    Attributes:
        source: ``measured`` or ``sim``.
        curve: The curve.
        start_ns: First block in it (ns).
        end_ns: Last block in it (ns).
        speed: Mean speed (m/s).
        plane: Mean ``a_plane`` (m/s^2, + left).
        measured: Mean lateral specific force at the floor (m/s^2, + left).
        blocks: Block means behind it.
    """

    source: str
    curve: Curve
    start_ns: int
    end_ns: int
    speed: float
    plane: float
    measured: float
    blocks: int

    @property
    def ratio(self) -> float:
        """``measured / plane``: 1 follows the track plane, 0 leans into the resultant."""
        return self.measured / self.plane if abs(self.plane) >= MIN_PLANE else math.nan

    @property
    def over_limit(self) -> bool:
        """The measured mean exceeds ``LATERAL_LIMIT``."""
        return abs(self.measured) > LATERAL_LIMIT

    def as_dict(self) -> dict[str, object]:
        """JSON-ready fields (a ratio near the balance speed as None)."""
        return {
            'source': self.source,
            'curve': self.curve.index,
            'radius_m': self.curve.radius,
            'direction': self.curve.direction,
            'start_m': self.curve.start_m,
            'end_m': self.curve.end_m,
            'start_s': self.start_ns / NS_PER_S,
            'end_s': self.end_ns / NS_PER_S,
            'speed_mps': self.speed,
            'plane_mps2': self.plane,
            'measured_mps2': self.measured,
            'ratio': self.ratio if math.isfinite(self.ratio) else None,
            'over_limit': self.over_limit,
        }

    def sentence(self) -> str:
        """One line for people."""
        c = self.curve
        return (
            f'curve {c.index} (R {c.radius:.0f} m {c.direction}, {c.start_m:.0f}-{c.end_m:.0f} m) at '
            f'{self.speed * 3.6:.1f} km/h, t={self.start_ns / NS_PER_S:.1f}-{self.end_ns / NS_PER_S:.1f} s: '
            f'floor {self.measured:+.2f} m/s^2 against {self.plane:+.2f} in the track plane '
            f'(ratio {self.ratio:.2f})' + (f'; over {LATERAL_LIMIT:g} m/s^2' if self.over_limit else '')
        )


def curves_of(route: Route) -> list[Curve]:
    """The full-curvature parts of a route's curves, in route order."""
    d = route.distance
    if d.size < 2:  # noqa: PLR2004  # one point: constant, no curve with an extent
        return []
    # Sample finely enough to find each segment's share (routes are linear between points).
    s = np.unique(np.concatenate([d, np.linspace(d[0], d[-1], 20 * d.size)]))
    ks, _, phis, _ = route.at(s)
    curved = np.abs(ks) >= MIN_CURVATURE
    out: list[Curve] = []
    edges = np.flatnonzero(np.diff(np.r_[0, curved.astype(np.int8), 0]))
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        seg = slice(a, b)
        top = a + int(np.argmax(np.abs(ks[seg])))
        body = np.flatnonzero(np.abs(ks[seg]) >= BODY_FRACTION * abs(ks[top])) + a
        i0, i1 = int(body[0]), int(body[-1])
        out.append(Curve(len(out) + 1, float(s[i0]), float(s[i1]), float(ks[top]), float(phis[top])))
    return out


@dataclass
class _Open:
    curve: Curve
    start_ns: int
    end_ns: int = 0
    speed: float = 0.0
    plane: float = 0.0
    measured: float = 0.0
    blocks: int = 0


class CurveCheck:
    """Passes of every source through the curves of a route (``push`` floor/mid blocks).

    Args:
        route: The route the run follows (distance as the odometry counts it).
    """

    def __init__(self, route: Route) -> None:
        self.route = route
        self.curves = curves_of(route)
        #: The latest passes (bounded: a looping replay passes the same curves again and again).
        self.passes: deque[CurvePass] = deque(maxlen=MAX_PASSES)
        self._open: dict[str, _Open] = {}

    def push(self, source: str, block: AccelBlock, speed: SpeedTrack) -> list[CurvePass]:
        """Take one block of ``floor/mid``; returns the passes that ended with it."""
        if block.location != LOCATION or not self.curves or block.samples.shape[0] == 0:
            return []
        y = [i for i, axis in enumerate(block.axes) if axis == 'y']
        if not y:
            return []
        mid_ns = block.stamp_ns + round(0.5 * (block.samples.shape[0] - 1) * NS_PER_S / block.sample_rate)
        distance, v = speed.at(mid_ns)
        mean = float(np.mean(block.samples[:, y[0]], dtype=np.float64))
        if not (math.isfinite(distance) and math.isfinite(mean)):
            return []
        curve = next((c for c in self.curves if c.start_m <= distance <= c.end_m), None)
        ended: list[CurvePass] = []
        held = self._open.get(source)
        if held is not None and (curve is None or curve.index != held.curve.index):
            ended += self.close(source)
            held = None
        if curve is None:
            return ended
        if held is None:
            held = self._open[source] = _Open(curve, mid_ns)
        k, _, phi, _ = self.route.at(np.array([distance]))
        held.end_ns = mid_ns
        held.speed += v
        held.plane += float(v * v * k[0] * math.cos(phi[0]) + G0 * math.sin(phi[0]))
        held.measured += mean
        held.blocks += 1
        return ended

    def finish(self) -> list[CurvePass]:
        """Close the passes still open (the end of a run)."""
        out: list[CurvePass] = []
        for source in list(self._open):
            out += self.close(source)
        return out

    def close(self, source: str) -> list[CurvePass]:
        """End the pass of ``source`` in progress (its stream broke off or jumped).

        It is reported if it has ``MIN_BLOCKS``.
        """
        held = self._open.pop(source, None)
        if held is None or held.blocks < MIN_BLOCKS:
            return []
        n = held.blocks
        done = CurvePass(
            source,
            held.curve,
            held.start_ns,
            held.end_ns,
            held.speed / n,
            held.plane / n,
            held.measured / n,
            n,
        )
        self.passes.append(done)
        return [done]
