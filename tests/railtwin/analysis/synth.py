"""Synthetic runs with known answers for the analysis tests (SYNTHETIC: not measurements).

A run is a speed profile v(t) (m/s) and a set of lines:

- a speed line of wavelength lambda (m): a(t) = A sin(2 pi x(t) / lambda), x the distance;
  its frequency is v / lambda (a wheel order when lambda = 2 pi r / n, a track spacing
  when lambda = S);
- a fixed line of frequency f (Hz): a(t) = A sin(2 pi f t);

plus white Gaussian noise. An optional single-degree-of-freedom magnification
H(f) = 1 / sqrt((1 - (f / fm)^2)^2 + (2 zeta f / fm)^2) multiplies a line's amplitude
(a resonance at fm). Events come in time order, as a bag or a node would deliver them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from railtwin.analysis.engine import AnalysisOutput, Analyzer
from railtwin.analysis.findings import Finding
from railtwin.blocks import AccelBlock, columns_of, sample_stamp_ns, samples_to_ns
from railtwin.layout import load_layout
from railtwin.odometry import OdomSample
from railtwin.units import kmh_to_mps

FS = 2000.0
T0 = 1_700_000_000_000_000_000
BLOCK = 200
ODOM_RATE = 50.0
LAYOUT = load_layout()


class Mode(NamedTuple):
    """A twin mode, as the modal analysis would give it (synthetic).

    ``at_sensors``: its shape at the vertical sensors (location -> amplitude), or None;
    ``at_lateral``: the same at the lateral sensors.
    """

    frequency_hz: float
    kind: str
    label: str
    damping_ratio: float = 0.1
    at_sensors: dict[str, float] | None = None
    at_lateral: dict[str, float] | None = None


@dataclass(frozen=True)
class LineSpec:
    """One synthetic line.

    Attributes:
        amplitude: Amplitude (m/s^2) before any magnification.
        wavelength: For a speed line (m); None for a fixed line.
        frequency: For a fixed line (Hz); None for a speed line.
        locations: Where the line is present, with a gain (1) per location.
        resonance: (fm Hz, zeta) of a magnification, or None.
        start_s: The line is absent before this time (s).
        end_s: The line is absent from this time on (s).
        growth: The amplitude grows as (f / 1 Hz)^growth (2: the acceleration of a
            displacement excitation).
        axes: Axes carrying the line.
        phases: Phase (rad) the line leads by at a location (0 where absent): a track
            feature of wavelength lambda reaches a wheel at x_a (m, forward of the car centre)
            with k x_a, k = 2 pi / lambda (``track_phases``); a wheel's eccentricity with a
            phase of its own.
    """

    amplitude: float
    wavelength: float | None = None
    frequency: float | None = None
    locations: dict[str, float] = field(default_factory=dict)
    resonance: tuple[float, float] | None = None
    start_s: float = 0.0
    end_s: float = math.inf
    growth: float = 0.0
    axes: tuple[str, ...] = ('z',)
    phases: dict[str, float] = field(default_factory=dict)


#: Axle places of the suspended monorail (m, forward of the car centre): bogie distance 5.9 m,
#: wheel base 1.5 m (seed 000 Table 2), the first bogie leading.
AXLES_X = {'bogie1/axle1': 3.7, 'bogie1/axle2': 2.2, 'bogie2/axle1': -2.2, 'bogie2/axle2': -3.7}


def track_phases(wavelength: float, positions: dict[str, float] = AXLES_X) -> dict[str, float]:
    """The phase (rad) a track feature of ``wavelength`` (m) leads by at each axle."""
    return {loc: 2 * math.pi * x / wavelength for loc, x in positions.items()}


def ramp(v0_kmh: float, v1_kmh: float, duration_s: float) -> Callable[[np.ndarray], np.ndarray]:
    """Linear speed ramp (m/s) from v0 to v1 (km/h) over the duration."""
    return lambda t: kmh_to_mps(v0_kmh + (v1_kmh - v0_kmh) * np.clip(t / duration_s, 0, 1))


def steps(speeds_kmh: list[float], step_s: float) -> Callable[[np.ndarray], np.ndarray]:
    """Constant speed steps (m/s) of ``step_s`` seconds each."""
    arr = kmh_to_mps(np.asarray(speeds_kmh))
    return lambda t: arr[np.clip((t // step_s).astype(int), 0, arr.size - 1)]


class Event(NamedTuple):
    """One input: a block or an odometry sample of a source."""

    source: str
    block: AccelBlock | None
    odom: OdomSample | None


def run(
    duration_s: float,
    speed: Callable[[np.ndarray], np.ndarray],
    lines: list[LineSpec],
    *,
    locations: tuple[str, ...] = ('bogie1/axle1', 'bogie1/axle2', 'floor/mid'),
    noise: float = 0.05,
    seed: int = 0,
    source: str = 'measured',
    odometry: bool = True,
) -> Iterator[Event]:
    """Events of a synthetic run, in time order."""
    rng = np.random.default_rng(seed)
    n_total = round(duration_s * FS)
    t_all = np.arange(n_total) / FS
    v_all = speed(t_all)
    x_all = np.concatenate([[0.0], np.cumsum(v_all[:-1]) / FS])
    odom_step = round(FS / ODOM_RATE)
    for first in range(0, n_total - BLOCK + 1, BLOCK):
        sl = slice(first, first + BLOCK)
        if odometry:
            for i in range(first, first + BLOCK, odom_step):
                yield Event(
                    source, None, OdomSample(sample_stamp_ns(T0, i, FS), float(x_all[i]), float(v_all[i]))
                )
        for loc in locations:
            chans, axes = columns_of(LAYOUT, loc)
            samples = noise * rng.standard_normal((BLOCK, len(chans)))
            for line in lines:
                gain = line.locations.get(loc, 0.0)
                if gain == 0:
                    continue
                wave = _line(line, t_all[sl], x_all[sl], v_all[sl], line.phases.get(loc, 0.0))
                samples += gain * wave[:, None] * _axis_mask(axes, line.axes)
            yield Event(
                source,
                AccelBlock.in_stream(T0, FS, first, loc, (chans, axes), samples=samples),
                None,
            )


def _axis_mask(axes: tuple[str, ...], wanted: tuple[str, ...]) -> np.ndarray:
    return np.asarray([1.0 if a in wanted else 0.0 for a in axes])[None, :]


def _line(line: LineSpec, t: np.ndarray, x: np.ndarray, v: np.ndarray, lead: float = 0.0) -> np.ndarray:
    if line.wavelength is not None:
        phase = 2 * math.pi * x / line.wavelength + lead
        freq = v / line.wavelength
    else:
        assert line.frequency is not None
        phase = 2 * math.pi * line.frequency * t + lead
        freq = np.full_like(t, line.frequency)
    amp = line.amplitude * freq**line.growth
    if line.resonance is not None:
        fm, zeta = line.resonance
        r = freq / fm
        amp = amp / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)
    return np.where((t >= line.start_s) & (t < line.end_s), amp * np.sin(phase), 0.0)


@dataclass
class Outcome:
    """Everything an analyzer emitted over a run."""

    findings: list[Finding] = field(default_factory=list)
    last: AnalysisOutput | None = None
    first_active_s: dict[str, float] = field(default_factory=dict)

    def kinds(self, state: str = 'active') -> set[str]:
        """Kinds of the findings that reached ``state``."""
        return {f.kind for f in self.findings if f.state == state}

    def of(self, kind: str) -> list[Finding]:
        """Findings of one kind."""
        return [f for f in self.findings if f.kind == kind]


def drive(analyzer: Analyzer, events: Iterator[Event], *, poll_every_s: float = 1.0) -> Outcome:
    """Feed a run into an analyzer, polling every ``poll_every_s`` of data."""
    out = Outcome()
    next_poll = T0 + round(poll_every_s * 1e9)
    for ev in events:
        if ev.odom is not None:
            analyzer.feed_odom(ev.source, ev.odom)
            continue
        assert ev.block is not None
        analyzer.feed_block(ev.source, ev.block)
        end_ns = ev.block.stamp_ns + samples_to_ns(ev.block.n_samples, FS)
        if end_ns >= next_poll:
            _poll(analyzer, out, end_ns)
            next_poll += round(poll_every_s * 1e9)
    return out


def _poll(analyzer: Analyzer, out: Outcome, now_ns: int) -> None:
    res = analyzer.poll(now_ns)
    out.last = res
    for f in res.findings:
        out.findings.append(f)
        if f.state == 'active':
            out.first_active_s.setdefault(f.kind, (now_ns - T0) / 1e9)
