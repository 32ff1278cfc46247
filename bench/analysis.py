"""Benchmark of the analysis engine (not a test): cost, detection latency, frequency error.

All inputs are SYNTHETIC streams made here (sinusoids in white noise), with known answers:

- cost: 78 channels (39 measured + 39 twin) at 2 kHz in 200-sample blocks, odometry at
  50 Hz, an order-1 line on every vertical channel, four twin modes, polled every 0.25 s of
  data; CPU seconds (process time) per second of data, counted after the first WARM_S s (before
  the first windows exist nothing is analysed). In process only: no deserialisation and no
  publishing; the nodes section measures analysis_node over DDS in the demo's configuration;
- latency: the time from the onset of a signature to its first active finding, at a
  constant 20 km/h: an order-1 wheel line at 3.4 Hz (rolling radius 0.263 m) and a fixed
  40 Hz line at the axle boxes;
- frequency error: the dominant frequency of the published spectra for tones between two
  lines of the analysis grid (the seed 000 measured frequencies among them).

``run_analysis_benchmark()`` returns a JSON-able dict; ``bench/run.py`` calls it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from typing import Any, NamedTuple

import numpy as np
from railtwin.analysis.engine import Analyzer
from railtwin.blocks import AccelBlock, columns_of, sample_stamp_ns, samples_to_ns
from railtwin.layout import Axis, Layout, load_layout
from railtwin.odometry import OdomSample
from railtwin.units import kmh_to_mps

FS = 2000.0
BLOCK = 200
T0 = 1_767_225_600_000_000_000
R = 0.263
POLL_S = 0.25


class _Mode(NamedTuple):
    frequency_hz: float
    kind: str
    label: str


#: Modes like the suspended-monorail preset's (so the resonance detector runs, as in a node).
MODES = (
    _Mode(3.48, 'carbody_bounce', 'car-body bounce'),
    _Mode(3.98, 'carbody_pitch', 'car-body pitch'),
    _Mode(18.3, 'bogie_bounce', 'bogie bounce'),
    _Mode(21.6, 'bogie_pitch', 'bogie pitch'),
)
TARGETS = {
    'cpu_per_realtime_s': 0.05,
    'latency_3_4_hz_s': 5.0,
    'latency_40_hz_s': 1.0,
    'frequency_error': 0.01,
}


def _stream(
    layout: Layout,
    seconds: float,
    *,
    speed_kmh: float,
    wheel_amp: float = 0.0,
    fixed: tuple[float, float] | None = None,
    onset_s: float = 0.0,
    sources: tuple[str, ...] = ('measured',),
    locations: tuple[str, ...] | None = None,
    seed: int = 0,
) -> Iterator[tuple[str, AccelBlock | OdomSample]]:
    """Synthetic events in time order: odometry, then one block per location and source."""
    rng = np.random.default_rng(seed)
    v = kmh_to_mps(speed_kmh)
    locs = locations or layout.locations
    cols = {loc: columns_of(layout, loc) for loc in locs}
    for first in range(0, round(seconds * FS) - BLOCK + 1, BLOCK):
        t = (first + np.arange(BLOCK)) / FS
        for src in sources:
            for i in range(first, first + BLOCK, round(FS / 50)):
                yield src, OdomSample(sample_stamp_ns(T0, i, FS), v * i / FS, v)
        on = t >= onset_s
        wheel = wheel_amp * np.sin(2 * math.pi * v * t / (2 * math.pi * R)) * on
        band = fixed[1] * np.sin(2 * math.pi * fixed[0] * t) * on if fixed else np.zeros_like(t)
        for loc in locs:
            chans, axes = cols[loc]
            x = 0.05 * rng.standard_normal((BLOCK, len(chans)))
            z = [j for j, a in enumerate(axes) if a == 'z']
            x[:, z] += wheel[:, None]
            if loc.rsplit('/', 1)[-1].startswith('axle'):
                x[:, z] += band[:, None]
            for k, src in enumerate(sources):
                yield src, _block(loc, first, (chans, axes), x if k == 0 else 0.8 * x.astype(np.float32))


def _block(
    location: str, first: int, columns: tuple[tuple[int, ...], tuple[Axis, ...]], x: Any
) -> AccelBlock:
    """A SYNTHETIC block of the benchmark's stream (sample ``first`` at T0 + first / FS)."""
    return AccelBlock.in_stream(T0, FS, first, location, columns, samples=x)


def _feed(
    an: Analyzer, events: list[tuple[str, AccelBlock | OdomSample]], since_ns: int = T0
) -> list[tuple[int, Any]]:
    """Feed events, polling every POLL_S of data after ``since_ns``; (poll time, output) of each."""
    outputs = []
    next_poll = since_ns + round(POLL_S * 1e9)
    for src, ev in events:
        if isinstance(ev, OdomSample):
            an.feed_odom(src, ev)
            continue
        an.feed_block(src, ev)
        end = ev.stamp_ns + samples_to_ns(ev.n_samples, FS)
        if end >= next_poll:
            outputs.append((end, an.poll(end)))
            next_poll += round(POLL_S * 1e9)
    return outputs


#: Data (s) fed before the cost is counted: the first 4 s low-band windows exist after 4 s.
WARM_S = 5.0


def cost(seconds: float = 35.0) -> dict[str, Any]:
    """CPU seconds per second of data for 78 channels (39 measured + 39 twin), in process.

    The first WARM_S of data (no window exists yet, so nothing is analysed) are fed untimed.
    """
    layout = load_layout()
    events = list(_stream(layout, seconds, speed_kmh=20.0, wheel_amp=0.3, sources=('measured', 'sim')))
    warm_ns = T0 + round(WARM_S * 1e9)
    split = next(i for i, (_, ev) in enumerate(events) if ev.stamp_ns >= warm_ns)
    an = Analyzer(rolling_radius=R, modes=MODES)
    _feed(an, events[:split])
    started = time.process_time()
    _feed(an, events[split:], warm_ns)
    cpu = time.process_time() - started
    timed = seconds - WARM_S
    return {
        'channels': 78,
        'data_seconds_timed': timed,
        'warm_up_excluded_s': WARM_S,
        'cpu_seconds': round(cpu, 3),
        'cpu_per_realtime_s': round(cpu / timed, 4),
        'target': TARGETS['cpu_per_realtime_s'],
        'meets_target': cpu / timed <= TARGETS['cpu_per_realtime_s'],
    }


def latency(kind: str, *, onset_s: float = 20.0, seconds: float = 35.0) -> float:
    """Seconds from the onset of a synthetic signature to the first active finding of ``kind``."""
    layout = load_layout()
    locs = ('bogie1/axle1', 'bogie1/axle2', 'floor/mid')
    if kind == 'wheel_eccentricity':
        events = _stream(layout, seconds, speed_kmh=20.0, wheel_amp=0.3, onset_s=onset_s, locations=locs)
    else:
        events = _stream(layout, seconds, speed_kmh=20.0, fixed=(40.0, 0.5), onset_s=onset_s, locations=locs)
    an = Analyzer(rolling_radius=R)
    for end, out in _feed(an, list(events)):
        if any(f.kind == kind and f.state == 'active' for f in out.findings):
            return (end - T0) / 1e9 - onset_s
    return math.inf


def frequency_error() -> dict[str, Any]:
    """Largest relative error of the published dominant frequency over a set of tones."""
    layout = load_layout()
    low = (1.73, 2.58, 3.48, 4.27, 5.08, 7.31, 13.7, 19.1)  # seed 000 Table 1 (measured) and others
    high = (21.3, 38.4, 40.0, 57.3, 83.9)
    errors: dict[str, float] = {}
    rng = np.random.default_rng(1)
    for tones, loc, band in ((low, 'floor/mid', 'low'), (high, 'bogie1/axle1', 'high')):
        chans, axes = columns_of(layout, loc)
        for f in tones:
            an = Analyzer()
            n = round(6 * FS)
            t = np.arange(n) / FS
            x = 0.02 * rng.standard_normal((n, len(chans)))
            x[:, 2] += 0.3 * np.sin(2 * math.pi * f * t + 0.7)
            for first in range(0, n, BLOCK):
                an.feed_block('measured', _block(loc, first, (chans, axes), x[first : first + BLOCK]))
            spectra = [s for s in an.poll().spectra if s.channel == chans[2] and s.band == band]
            errors[f'{f:g} Hz'] = abs(spectra[-1].dominant_frequency / f - 1)
    return {
        'max_relative_error': round(max(errors.values()), 5),
        'per_tone': {k: round(v, 5) for k, v in errors.items()},
        'target': TARGETS['frequency_error'],
    }


#: Onsets of the latency runs (s): the onset phase against the update grid matters.
ONSETS = (20.0, 20.1, 20.2, 20.33)


def run_analysis_benchmark() -> dict[str, Any]:
    """All figures of the analysis engine (JSON-able); latencies are the worst over ONSETS."""
    lows = [round(latency('wheel_eccentricity', onset_s=o), 2) for o in ONSETS]
    highs = [round(latency('fixed_band', onset_s=o), 2) for o in ONSETS]
    lat_low, lat_high = max(lows), max(highs)
    return {
        'input': 'synthetic sinusoids in white noise (bench/analysis.py)',
        'cost': cost(),
        'latency_3_4_hz_s': {
            'value': round(lat_low, 2),
            'per_onset': lows,
            'target': TARGETS['latency_3_4_hz_s'],
            'signal': 'order-1 line 3.37 Hz at 20 km/h',
        },
        'latency_40_hz_s': {
            'value': round(lat_high, 2),
            'per_onset': highs,
            'target': TARGETS['latency_40_hz_s'],
            'signal': '40 Hz at the axle boxes',
        },
        'frequency_error': frequency_error(),
    }


if __name__ == '__main__':
    import json

    print(json.dumps(run_analysis_benchmark(), indent=2))
