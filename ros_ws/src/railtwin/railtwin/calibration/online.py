"""Calibration while the run plays: identified values as they settle (ROS-free).

Fed with the measured stream as it arrives (odometry samples and accelerometer blocks, in any
interleaving), :class:`OnlineCalibrator` keeps the same 0.2 s demodulation windows as
:func:`railtwin.calibration.ordertrack.track_bag` (bounded: one complex number per window,
channel and order) and, every ``every_s`` seconds of new signal, repeats the radius search and
the fit on everything so far. A value is *settled* when two consecutive fits agree within
``settle`` (relative) and both identify it. A node publishes :meth:`OnlineCalibrator.update`'s
record (latched) and a twin adopts its ``changes`` at its next block. The fit itself is a pure
function of the round's inputs (:meth:`OnlineCalibrator.due`, :func:`fit_round`,
:meth:`OnlineCalibrator.conclude`), so that a node can run it in a worker process and keep
analysing meanwhile.

Blocks whose samples the odometry does not cover yet wait (at most ``MAX_WAITING`` blocks per
location; older ones are dropped and counted).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from railtwin.blocks import AccelBlock
from railtwin.calibration.calibrate import calibrated_preset
from railtwin.calibration.fit import FitResult, fit
from railtwin.calibration.ordertrack import (
    MAX_SPEED_CHANGE,
    MIN_SPEED,
    WINDOW_S,
    OrderTrack,
    RadiusEstimate,
    identify_radius,
    speed_bins,
)
from railtwin.dynamics.params import Preset, Value
from railtwin.dynamics.scenarios import axle_names
from railtwin.dynamics.vehicles import build_model
from railtwin.errors import RailtwinError

#: Blocks per location waiting for the odometry to cover them.
MAX_WAITING = 64


@dataclass(frozen=True)
class Identified:
    """One round of the online calibration.

    Attributes:
        stamp_ns: Time of the newest sample used.
        seconds: Signal used (s).
        changes: Preset keys and values of the settled, identified parameters (what a twin adopts).
        values: Every identified value with its standard error: key -> (value, sigma).
        settled: Keys whose value agrees with the previous round within the tolerance.
        radius: Effective rolling radius (m).
    """

    stamp_ns: int
    seconds: float
    changes: dict[str, Value]
    values: dict[str, tuple[float, float]]
    settled: tuple[str, ...]
    radius: float

    def as_dict(self) -> dict[str, object]:
        """Plain record for JSON (the latched topic's payload)."""
        return {
            'stamp_ns': self.stamp_ns,
            'seconds': self.seconds,
            'changes': dict(self.changes),
            'values': {k: {'value': v, 'sigma': s} for k, (v, s) in self.values.items()},
            'settled': list(self.settled),
            'radius_m': self.radius,
        }


@dataclass
class OnlineCalibrator:
    """Streaming calibration of ``preset`` (module docstring).

    Args:
        preset: The twin's preset before calibration.
        every_s: New signal between two fits (s).
        settle: Relative agreement of two rounds for a value to count as settled.
    """

    preset: Preset
    every_s: float = 10.0
    settle: float = 0.02
    dropped: int = 0
    _odo_t: list[float] = field(default_factory=list)
    _odo_s: list[float] = field(default_factory=list)
    _odo_v: list[float] = field(default_factory=list)
    _t0: int | None = None
    _waiting: dict[str, deque[AccelBlock]] = field(default_factory=dict)
    _sums: dict[tuple[str, int], dict[int, tuple[complex, int]]] = field(default_factory=dict)
    _last_fit_s: float = 0.0
    _newest_s: float = 0.0
    _previous: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        """The demodulation radius: the preset's (the search corrects it)."""
        self._radius0 = build_model(self.preset).rolling_radius

    def odometry(self, stamp_ns: int, distance: float, speed: float) -> None:
        """One odometry sample (ns, m, m/s), in time order."""
        if self._t0 is None:
            self._t0 = stamp_ns
        t = (stamp_ns - self._t0) / 1e9
        if self._odo_t and t <= self._odo_t[-1]:
            return
        self._odo_t.append(t)
        self._odo_s.append(distance)
        self._odo_v.append(speed)
        for loc in list(self._waiting):
            self._drain(loc)

    def block(self, block: AccelBlock) -> None:
        """One measured block (vertical channels are used)."""
        queue = self._waiting.setdefault(block.location, deque())
        queue.append(block)
        while len(queue) > MAX_WAITING:
            queue.popleft()
            self.dropped += 1
        self._drain(block.location)

    def _drain(self, location: str) -> None:
        queue = self._waiting.get(location)
        while queue and self._t0 is not None and self._odo_t:
            block = queue[0]
            t = (block.sample_times_ns().astype(np.float64) - self._t0) / 1e9
            if t[-1] > self._odo_t[-1]:
                return
            queue.popleft()
            self._add(block, t)

    def _add(self, block: AccelBlock, t: np.ndarray) -> None:
        s = np.interp(t, self._odo_t, self._odo_s)
        win = np.floor(t / WINDOW_S).astype(np.int64)
        phase = np.exp(-1j * s / self._radius0)
        for j, (ch, axis) in enumerate(zip(block.channels, block.axes, strict=True)):
            if axis != 'z':
                continue
            y = block.samples[:, j].astype(np.float64)
            cells = self._sums.setdefault((block.location, ch), {})
            for w in np.unique(win[t >= 0]).tolist():
                rows = (win == w) & np.isfinite(y)
                old = cells.get(w, (0j, 0))
                cells[w] = (old[0] + complex(np.sum(y[rows] * phase[rows])), old[1] + int(rows.sum()))
        self._newest_s = max(self._newest_s, float(t[-1]))

    def _track(self) -> OrderTrack:
        channels = tuple(sorted(self._sums, key=lambda c: c[1]))
        n_win = int(self._newest_s / WINDOW_S)
        per = round(WINDOW_S * 2000.0)
        sums = np.zeros((n_win, len(channels), 1), complex)
        counts = np.zeros((n_win, len(channels)), np.int64)
        for c, key in enumerate(channels):
            for w, (z, n) in self._sums[key].items():
                if 0 <= w < n_win:
                    sums[w, c, 0], counts[w, c] = z / max(n, 1), n
        centre = (np.arange(n_win) + 0.5) * WINDOW_S
        speed = np.interp(centre, self._odo_t, self._odo_v)
        edges = np.interp(np.arange(n_win + 1) * WINDOW_S, self._odo_t, self._odo_v)
        steady = np.abs(np.diff(edges)) <= MAX_SPEED_CHANGE * np.maximum(np.abs(speed), MIN_SPEED)
        track = OrderTrack(
            source='online',
            radius=self._radius0,
            orders=(1,),
            channels=tuple((loc, ch) for loc, ch in channels),
            time=centre,
            distance=np.interp(centre, self._odo_t, self._odo_s),
            speed=speed,
            sums=sums,
            counts=counts,
        )
        full = counts.min(axis=1) >= 0.9 * per if channels else np.zeros(n_win, bool)
        return track.select(full & steady & (np.abs(speed) >= MIN_SPEED))

    def due(self) -> Round | None:
        """The inputs of a new round when ``every_s`` of new signal arrived, else None.

        The round is counted as started: the next is due ``every_s`` later, whether or not its
        fit (:func:`fit_round`, which may run in another process) succeeds.
        """
        if self._newest_s - self._last_fit_s < self.every_s or not self._sums:
            return None
        self._last_fit_s = self._newest_s
        track = self._track()
        if track.time.size < 2 * round(self.every_s / WINDOW_S) // 2:
            return None
        stamp = (self._t0 or 0) + round(self._newest_s * 1e9)
        return Round(self.preset, track, stamp)

    def conclude(self, job: Round, fitted: RoundFit | None) -> Identified | None:
        """The round's record from its fit: what settled against the previous round."""
        if fitted is None:
            return None
        radius, result = fitted
        values = {e.key: (float(e.value), float(e.sigma)) for e in result.estimates if e.identified}
        values['effective_rolling_radius'] = (radius.radius, radius.sigma)
        settled = tuple(
            k
            for k, (v, _) in values.items()
            if k in self._previous and abs(v / self._previous[k] - 1.0) <= self.settle
        )
        self._previous = {k: v for k, (v, _) in values.items()}
        full = calibrated_preset(result, radius.radius)
        changes: dict[str, Value] = {}
        for key in settled:
            if key == 'effective_rolling_radius':
                changes['wheel.radius'] = full.value('wheel.radius')
            elif key.startswith(OOR) and key.endswith('.amplitude'):  # one group's out-of-roundness
                changes.update(_per_axle(full, key.removeprefix(OOR).removesuffix('.amplitude')))
            elif full.has(key) and not key.startswith('excitation.'):
                changes[key] = full.value(key)
        seconds = float(job.track.time.size * WINDOW_S)
        return Identified(job.stamp_ns, seconds, changes, values, settled, radius.radius)

    def update(self) -> Identified | None:
        """A new round when due and the fit is possible, else None (the fit in this process)."""
        job = self.due()
        return None if job is None else self.conclude(job, fit_round(job))


#: Prefix of the out-of-roundness keys.
OOR = 'excitation.oor.'


def _per_axle(full: Preset, group: str) -> dict[str, Value]:
    """The calibrated preset's per-axle out-of-roundness of the axles in a fit group.

    A group is ``all``, a bogie (``bogie1``) or one axle (``bogie1_axle2``); its settled amplitude
    goes to each of its axles with the phase fitted with it (a twin holding its out-of-roundness
    per axle, ``Twin(per_axle=True)``, adopts these as changes).
    """
    out: dict[str, Value] = {}
    for axle in axle_names(8):
        if group in {'all', axle, axle.split('_')[0]}:
            for part in ('amplitude', 'phase'):
                key = f'{OOR}{axle}.{part}'
                if full.has(key):
                    out[key] = full.value(key)
    return out


@dataclass(frozen=True)
class Round:
    """What one round's fit needs (picklable: a node fits it in a worker process).

    Attributes:
        preset: The twin's preset before calibration.
        track: The order track so far (steady, full windows).
        stamp_ns: Time of the newest sample used.
    """

    preset: Preset
    track: OrderTrack
    stamp_ns: int


#: The radius search and the fit of one round.
RoundFit = tuple[RadiusEstimate, FitResult]


def fit_round(job: Round) -> RoundFit | None:
    """The radius search and the fit of one round; None when the data cannot support them yet."""
    try:
        radius = identify_radius(job.track)
        bins = speed_bins(job.track.with_radius(radius.radius))
        return radius, fit(job.preset, bins, radius.radius)
    except RailtwinError:
        return None  # too little yet (one speed, no mode crossed): wait for more
