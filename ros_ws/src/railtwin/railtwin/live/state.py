"""What the live page shows, updated from the analysis topics; read by the HTTP server thread.

- speed per source (m/s, with its stamp);
- the latest spectrum per (source, location, channel) of the first analysis band (Hz, m/s^2);
- a time-scrolling spectrogram of one watched channel per source (frequency against record
  time, newest at the right: :class:`~railtwin.live.spectrogram.Spectrogram`);
- beside it, the live speed-frequency map of that channel (the same
  :class:`~railtwin.analysis.speed.SpeedFrequencyMap` the offline report draws), filling as
  the run moves through its speeds;
- the waveform of the watched channel per source over the last seconds, as the minimum and
  maximum of each pixel column (:class:`~railtwin.live.traces.Envelope`);
- the active findings and the latest diagnostics status per name.

Everything is bounded: one spectrum per channel, fixed-size maps, rings and envelopes, one status
per name. A lock guards it: the ROS callbacks write, the HTTP thread takes :meth:`LiveState.snapshot`.
The watched channel can change while running (:meth:`LiveState.watch`): its views start again.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from railtwin.analysis.speed import SpeedFrequencyMap
from railtwin.live.image import db, rgb
from railtwin.live.spectrogram import Spectrogram
from railtwin.live.traces import Envelope
from railtwin.units import mps_to_kmh

F32 = npt.NDArray[np.float32]

#: Levels of diagnostic_msgs/DiagnosticStatus by code.
LEVELS = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}


@dataclass(frozen=True)
class SpectrumUpdate:
    """One published spectrum (railtwin_msgs/Spectrum) of one channel."""

    source: str
    location: str
    channel: int
    axis: str
    speed: float
    frequencies: F32
    amplitude: F32
    dominant_frequency: float
    stamp_s: float = math.nan


@dataclass(frozen=True)
class FindingUpdate:
    """One published finding (railtwin_msgs/Detection)."""

    source: str
    kind: str
    label: str
    active: bool
    frequency: float
    speed_min: float
    speed_max: float
    confidence: float
    summary: str


class LiveState:
    """The live view's data, thread-safe.

    Args:
        watch_channel: Channel whose spectra fill the live speed-frequency map (33: floor/mid z).
        speed_max: Upper speed of the map (m/s).
        speed_step: Speed bin (m/s).
        freq_max: Upper frequency of the map (Hz).
        freq_step: Frequency bin (Hz).
        columns: Spectrogram columns kept (one per spectrum: 120 s of the record at the low
            band's 1 s update).
        trace_span_s: Span of the waveform envelope (s of the record).
        trace_columns: Pixel columns of the envelope over that span.
    """

    def __init__(
        self,
        watch_channel: int = 33,
        *,
        speed_max: float = 40.0,
        speed_step: float = 0.5,
        freq_max: float = 20.0,
        freq_step: float = 0.25,
        columns: int = 120,
        trace_span_s: float = 20.0,
        trace_columns: int = 400,
    ) -> None:
        self.watch_channel = watch_channel
        self._lock = threading.Lock()
        self._gram_shape = (columns, freq_max, freq_step)
        self._trace_shape = (trace_span_s, trace_columns)
        self._grams: dict[str, Spectrogram] = {}
        self._envelopes: dict[str, Envelope] = {}
        self._watch_place: tuple[str, str] | None = None  # (location, axis) of the watched channel
        self._speed: dict[str, tuple[float, float]] = {}
        self._spectra: dict[tuple[str, str, int], SpectrumUpdate] = {}
        self._maps: dict[str, SpeedFrequencyMap] = {}
        self._map_args = {
            'speed_max': speed_max,
            'speed_step': speed_step,
            'freq_max': freq_max,
            'freq_step': freq_step,
        }
        self._findings: dict[tuple[str, str, str], FindingUpdate] = {}
        self._diagnostics: dict[str, tuple[str, str]] = {}
        self._updates = 0
        self._started = time.monotonic()

    def on_speed(self, source: str, stamp_s: float, speed: float) -> None:
        """Odometry of a source."""
        with self._lock:
            self._speed[source] = (stamp_s, speed)
            self._updates += 1

    def _new_gram(self) -> Spectrogram:
        columns, freq_max, freq_step = self._gram_shape
        return Spectrogram(columns, freq_max=freq_max, freq_step=freq_step)

    def _new_envelope(self) -> Envelope:
        return Envelope(*self._trace_shape)

    def watch(self, channel: int) -> None:
        """Watch another channel: its spectrogram, map and waveform start empty."""
        with self._lock:
            if channel != self.watch_channel:
                self.watch_channel = channel
                self._maps.clear()
                self._grams.clear()
                self._envelopes.clear()
                self._watch_place = None
                self._updates += 1

    def on_spectrum(self, s: SpectrumUpdate) -> None:
        """A spectrum of one channel."""
        with self._lock:
            self._spectra[(s.source, s.location, s.channel)] = s
            if s.channel == self.watch_channel:
                self._watch_place = (s.location, s.axis)
                if math.isfinite(s.stamp_s):
                    gram = self._grams.get(s.source)
                    if gram is None:
                        gram = self._grams[s.source] = self._new_gram()
                    gram.add(s.stamp_s, s.speed, s.frequencies, s.amplitude)
                if math.isfinite(s.speed):
                    smap = self._maps.get(s.source)
                    if smap is None:
                        smap = self._maps[s.source] = SpeedFrequencyMap(**self._map_args)
                    smap.add(s.speed, s.frequencies.astype(np.float64), s.amplitude)
            self._updates += 1

    def on_samples(  # noqa: PLR0917  # one block's fields, as the message carries them
        self, source: str, location: str, axes: Sequence[str], t0_s: float, rate: float, samples: F32
    ) -> None:
        """A block of samples (samples x columns, one column per axis) of one location.

        Only the watched channel's column is kept (as its min/max envelope); the watched
        channel's place is learned from its spectra (or set by :meth:`place_watch`).
        """
        with self._lock:
            if self._watch_place is None or self._watch_place[0] != location:
                return
            axis = self._watch_place[1]
            if axis not in axes:
                return
            env = self._envelopes.get(source)
            if env is None:
                env = self._envelopes[source] = self._new_envelope()
            env.add(t0_s, rate, samples[:, list(axes).index(axis)])

    def place_watch(self, location: str, axis: str) -> None:
        """Where the watched channel sits (so its waveform starts before its first spectrum)."""
        with self._lock:
            self._watch_place = (location, axis)

    def on_finding(self, f: FindingUpdate) -> None:
        """A finding raised, updated or cleared."""
        with self._lock:
            key = (f.source, f.kind, f.label)
            if f.active:
                self._findings[key] = f
            else:
                self._findings.pop(key, None)
            self._updates += 1

    def on_diagnostic(self, name: str, level: int, message: str) -> None:
        """One status of a DiagnosticArray."""
        with self._lock:
            self._diagnostics[name] = (LEVELS.get(level, str(level)), message)
            self._updates += 1

    def map_image(self, source: str = 'measured') -> npt.NDArray[np.uint8] | None:
        """The live map of a source as an RGB image (rows: frequency, top = highest), or None."""
        with self._lock:
            smap = self._maps.get(source)
            if smap is None:
                return None
            level = db(smap.mean())
        return rgb(level[:, ::-1].T)

    def spectrogram_image(self, source: str = 'measured') -> npt.NDArray[np.uint8] | None:
        """The spectrogram of a source as an RGB image, or None before its first spectrum.

        Rows: frequency, top = highest; columns: time, newest at the right.
        """
        with self._lock:
            gram = self._grams.get(source)
            return None if gram is None else gram.image()

    def snapshot(self) -> dict[str, object]:
        """Everything the page shows, as JSON-able data (NaN as None)."""
        with self._lock:
            speed = {
                src: {'stamp_s': t, 'speed_kmh': _finite(mps_to_kmh(v))}
                for src, (t, v) in sorted(self._speed.items())
            }
            spectra = [
                {
                    'source': s.source,
                    'location': s.location,
                    'channel': s.channel,
                    'axis': s.axis,
                    'speed_kmh': _finite(mps_to_kmh(s.speed)),
                    'dominant_hz': _finite(s.dominant_frequency),
                    'frequencies': _round(s.frequencies, 3),
                    'amplitude': _round(s.amplitude, 6),
                }
                for s in sorted(self._spectra.values(), key=lambda s: (s.location, s.channel, s.source))
            ]
            maps = {src: _map_json(m) for src, m in sorted(self._maps.items())}
            newest: dict[str, float] = {}
            for sp in self._spectra.values():
                if math.isfinite(sp.stamp_s):
                    newest[sp.source] = max(newest.get(sp.source, -math.inf), sp.stamp_s)
            # Time axes run up to 0 s at the newest data of any source (scrolling to the left).
            ends = [env.latest_s for env in self._envelopes.values()] + list(newest.values())
            ref = max((t for t in ends if math.isfinite(t)), default=0.0)
            grams = {src: _gram_json(g, ref) for src, g in sorted(self._grams.items())}
            traces = {src: _envelope_json(env, ref) for src, env in sorted(self._envelopes.items())}
            findings = [
                {
                    'source': f.source,
                    'kind': f.kind,
                    'label': f.label,
                    'frequency_hz': _finite(f.frequency),
                    'speed_kmh': [_finite(mps_to_kmh(f.speed_min)), _finite(mps_to_kmh(f.speed_max))],
                    'confidence': _finite(f.confidence),
                    'summary': f.summary,
                }
                for f in sorted(self._findings.values(), key=lambda f: -f.confidence)
            ]
            diagnostics = [
                {'name': n, 'level': lv, 'message': m} for n, (lv, m) in sorted(self._diagnostics.items())
            ]
            return {
                'updates': self._updates,
                'uptime_s': round(time.monotonic() - self._started, 1),
                'watch_channel': self.watch_channel,
                'newest_spectrum_s': {src: round(t, 3) for src, t in sorted(newest.items())},
                'time_ref_s': round(ref, 3),
                'speed': speed,
                'spectra': spectra,
                'maps': maps,
                'spectrograms': grams,
                'traces': traces,
                'findings': findings,
                'diagnostics': diagnostics,
            }


def _finite(value: float) -> float | None:
    return round(float(value), 4) if math.isfinite(value) else None


def _round(values: Sequence[float] | npt.NDArray[np.floating[Any]], digits: int) -> list[float | None]:
    return [round(float(v), digits) if math.isfinite(v) else None for v in values]


def _map_json(smap: SpeedFrequencyMap) -> dict[str, object]:
    level = db(smap.mean())
    rows = np.isfinite(level).any(axis=1)
    if not rows.any():
        return {'speed_kmh': [], 'frequency_hz': [], 'db': []}
    last = int(np.nonzero(rows)[0].max()) + 1
    centres = mps_to_kmh((smap.speed_edges[:-1] + smap.speed_edges[1:]) / 2)
    freqs = (smap.freq_edges[:-1] + smap.freq_edges[1:]) / 2
    return {
        'speed_kmh': _round(centres[:last], 2),
        'frequency_hz': _round(freqs, 3),
        'db': [_round(level[:last, j], 1) for j in range(level.shape[1])],  # rows: frequency
    }


def _gram_json(gram: Spectrogram, ref_s: float) -> dict[str, object]:
    level = gram.levels()
    return {
        'time_s': _round(gram.times() - ref_s, 3),
        'speed_kmh': _round(mps_to_kmh(gram.speeds()), 2),
        'frequency_hz': _round(gram.frequencies, 3),
        'db': [_round(row, 1) for row in level],  # rows: frequency; columns: time, oldest first
        'restarts': gram.restarts,
    }


def _envelope_json(env: Envelope, ref_s: float) -> dict[str, object]:
    t, lo, hi = env.columns()
    # A missing column (a block the viewer's QoS dropped) is a gap in the line, not a bridge.
    gaps = np.flatnonzero(np.diff(t) > 1.5 * env.dt) + 1
    t, lo, hi = (np.insert(a, gaps, np.nan) for a in (t - ref_s, lo, hi))
    return {'time_s': _round(t, 3), 'min': _round(lo, 5), 'max': _round(hi, 5)}
