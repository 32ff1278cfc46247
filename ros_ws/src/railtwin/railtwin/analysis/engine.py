"""The analysis engine: feed blocks and odometry, poll for spectra, findings and comparison.

The same object serves a ROS node (a thin adapter feeds what arrives and publishes what
``poll`` returns) and ``railtwin analyze`` (fed from a bag). Time convention: integer
nanoseconds in and out; ``poll(now_ns)`` takes the caller's clock only to tell STALE
streams, everything else runs on the data's own stamps.

Cost: one amplitude spectrum and one set of Welch segments per location, band and update.
Windows are cut as blocks arrive and queued; at the next poll the queued windows of one band
are transformed together, the channels of every location stacked in one FFT call (the cost of
a window was mostly call overhead). The detectors run once per poll and band on a bounded
record ring (see ``bench/analysis.py`` for the measured cost).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from railtwin.analysis.axlephase import AxlePhases
from railtwin.analysis.candidates import wavelength_candidates
from railtwin.analysis.compare import Comparison, ComparisonRow
from railtwin.analysis.config import DEFAULT_TRACK_SPACINGS, AnalysisConfig, BandConfig, place_of
from railtwin.analysis.curving import CurveCheck, CurvePass, SteadyLateral
from railtwin.analysis.detector_bank import DetectorBank
from railtwin.analysis.detectors import LineProfile, ModeLike, Profiles
from railtwin.analysis.findings import Finding
from railtwin.analysis.impulses import MIN_RATE_HZ, ImpulseEvent, ImpulseLog, ImpulseWatch
from railtwin.analysis.lines import FIELDS, EvidenceStore
from railtwin.analysis.ods import DeflectionShapes
from railtwin.analysis.ride import RideIndex
from railtwin.analysis.rootcause import RootCause
from railtwin.analysis.runviews import RunViewStore
from railtwin.analysis.speed import SpeedTrack, WindowSpeed
from railtwin.analysis.status import Status
from railtwin.analysis.stream import LocationStream, QualityCounters
from railtwin.analysis.window import (
    ChannelSpectrum,
    WindowInput,
    WindowResult,
    analyse_windows,
    channel_spectra,
)
from railtwin.blocks import NS_PER_S, AccelBlock, ns_to_samples, samples_to_ns
from railtwin.errors import RailtwinError
from railtwin.layout import Layout, load_layout
from railtwin.odometry import OdomSample
from railtwin.topics import SOURCES

if TYPE_CHECKING:  # read, not built here: the nonlinear dynamics load numba
    from railtwin.dynamics.nonlinear.route import Route

#: A gap or a skipped window keeps a location at WARN for this long (s of data).
WARN_HOLD_S = 10.0
#: Windows queued before they are analysed even without a poll, and the samples they may hold
#: (bounded memory: 64 windows of 4 s of three channels at 2 kHz are 6 MB; 2**21 float32
#: samples, 8 MB, caps streams sampled faster).
MAX_QUEUED = 64
MAX_QUEUED_SAMPLES = 2**21


@dataclass(frozen=True)
class AnalysisOutput:
    """What one poll returns.

    Attributes:
        stamp_ns: The poll's time (ns).
        spectra: For every channel and band, the spectrum of its newest window completed
            since the last poll (decimated unless asked for in full).
        findings: Findings that changed since the last poll.
        comparison: The whole comparison table when it changed since it was last returned and
            ``compare_every_s`` has passed (or ``force_comparison``), else ().
        location_status: Per ``/<source>/<location>``.
        detector_status: Per ``<source>/<detector>``.
        root_causes: Per source, the ranked root cause of its dominant speed line.
        impulses: Blows found at the bogies and axle boxes since the last poll, grouped
            across locations and located on the run (``impulses.py``).
        curve_passes: Passes through a curve of the route completed since the last poll
            (``curving.py``; none without a route).
        lateral_loads: Steady lateral floor forces on the route's straight track found since
            the last poll (a crosswind, a lean; ``curving.py``; none without a route).
    """

    stamp_ns: int
    spectra: tuple[ChannelSpectrum, ...]
    findings: tuple[Finding, ...]
    comparison: tuple[ComparisonRow, ...]
    location_status: dict[str, Status]
    detector_status: dict[str, Status]
    root_causes: dict[str, RootCause]
    impulses: tuple[ImpulseEvent, ...] = ()
    curve_passes: tuple[CurvePass, ...] = ()
    lateral_loads: tuple[SteadyLateral, ...] = ()


#: Kinds of location searched for impulses: a blow is felt at the wheels' own structure; the
#: floor, behind the suspension, sees it filtered.
IMPULSE_PLACES = frozenset({'axle box', 'bogie'})


@dataclass(frozen=True)
class _Queued:
    source: str
    location: str
    band: BandConfig
    sample_rate: float
    window: WindowInput


@dataclass
class _StreamState:
    stream: LocationStream
    next_end: dict[str, int] = field(default_factory=dict)
    last_valid: int = -1
    last_total: int = 0
    last_trouble_ns: int | None = None
    checked_rate: float = 0.0
    bands: tuple[BandConfig, ...] = ()


class Analyzer:
    """Streaming analysis of measured and twin accelerometer streams.

    Args:
        config: Options (validated here; the sampling rate is checked per stream).
        layout: The sensor layout (default: the bundled 39-channel layout).
        modes: Natural modes of the twin (objects with frequency_hz, kind, label).
        rolling_radius: Rolling radius of the wheels (m); None disables the wheel detectors.
        track_spacings: Periodic track spacings (m) by name; None: the seed spacings.
        axle_positions: Axle-box location -> longitudinal place of its axle (m, forward of the
            car centre), for the axle-box phases that tell a track feature from a wheel
            (``axlephase``); None or fewer than two: the wavelength decides alone.
        route: The route the run follows (curvature and cant along the odometry's distance),
            for the curve check (``curving``); None: no curve check.
    """

    def __init__(
        self,
        config: AnalysisConfig | None = None,
        layout: Layout | None = None,
        *,
        modes: Sequence[ModeLike] = (),
        rolling_radius: float | None = None,
        track_spacings: dict[str, float] | None = None,
        axle_positions: Mapping[str, float] | None = None,
        route: Route | None = None,
    ) -> None:
        self.config = config or AnalysisConfig()
        self.config.check(sample_rate=math.inf)
        if rolling_radius is not None and not rolling_radius > 0:
            msg = f'rolling radius {rolling_radius} m must be > 0'
            raise RailtwinError(msg)
        spacings = dict(DEFAULT_TRACK_SPACINGS if track_spacings is None else track_spacings)
        bad = [name for name, s in spacings.items() if not s > 0]
        if bad:
            msg = f'track spacing(s) {", ".join(bad)} must be > 0 m'
            raise RailtwinError(msg)
        self.layout = layout or load_layout()
        self.modes = tuple(modes)
        self.rolling_radius = rolling_radius
        self.track_spacings = spacings
        self.axle_positions = {
            loc: float(x) for loc, x in (axle_positions or {}).items() if loc in self.layout.locations
        }
        self._loc_index = {loc: i for i, loc in enumerate(self.layout.locations)}
        self._axle_channels = frozenset(
            ch.number for ch in self.layout.channels if ch.location.rsplit('/', 1)[-1].startswith('axle')
        )
        self._channel_places = {ch.number: place_of(ch.location) for ch in self.layout.channels}
        self._channel_places_by_loc = {loc: place_of(loc) for loc in self.layout.locations}
        self._candidates = wavelength_candidates(rolling_radius, spacings, self.config.detector)
        self.route = route
        self.resets = 0
        self.unknown_location_blocks = 0
        #: What the analysis left out, once per stream and cause (a band a stream's rate
        #: cannot carry), in the order seen; kept across resets.
        self.notes: list[str] = []
        self._init_state()

    def _init_state(self) -> None:
        self._streams: dict[tuple[str, str], _StreamState] = {}
        self._speed: dict[str, SpeedTrack] = {s: SpeedTrack() for s in SOURCES}
        cap = self.config.detector.history_records
        self._stores: dict[tuple[str, str], EvidenceStore] = {
            (s, b.name): EvidenceStore(b.history_records or cap) for s in SOURCES for b in self.config.bands
        }
        self._pending: dict[tuple[str, str, str], WindowResult] = {}
        self._views = RunViewStore(self.config)
        self._phases: dict[tuple[str, str], AxlePhases] = {
            (s, b.name): AxlePhases(self.axle_positions, b.update_s, b.segment_s)
            for s in SOURCES
            for b in self.config.bands
        }
        floor = [loc for loc in self.layout.locations if self._channel_places_by_loc[loc] == 'floor']
        self._shapes: dict[tuple[str, str], DeflectionShapes] = {
            (s, b.name): DeflectionShapes(floor) for s in SOURCES for b in self.config.bands
        }
        self._queue: list[_Queued] = []
        self._queued_samples = 0
        self._watches: dict[tuple[str, str], ImpulseWatch] = {}
        #: Passes through the route's curves (run-long, the latest kept); None without a route.
        self.curving = CurveCheck(self.route) if self.route is not None else None
        self._new_passes: list[CurvePass] = []
        #: Sperling indices of the floor by source, location, axis and speed band (run-long).
        self.ride = RideIndex(self.config.compare_speed_band)
        #: Per source: every blow found, counted, the largest kept (run-long, kept on a jump).
        self.impulses: dict[str, ImpulseLog] = {s: ImpulseLog(self.config.impulses) for s in SOURCES}
        self._latest_ns: dict[str, int] = {}
        self._sim_seen = False
        self._last_compare_ns: int | None = None
        self._comparison = Comparison(self.config.compare_speed_band)
        self.bank = DetectorBank(
            self.config.detector,
            self._candidates,
            modes=self.modes,
            rolling_radius=self.rolling_radius,
            axle_channels=self._axle_channels,
            channel_places=self._channel_places,
            trend_locations=frozenset(
                i
                for loc, i in self._loc_index.items()
                if self._channel_places_by_loc[loc] in {'axle box', 'bogie'}
            ),
            channel_views={
                ch.number: (self._loc_index[ch.location], ch.location, ch.axis) for ch in self.layout.channels
            },
        )

    # -- input ---------------------------------------------------------------------------

    def feed_block(self, source: str, block: AccelBlock) -> None:
        """Take one block of a stream (``source``: measured or sim)."""
        _check_source(source)
        if block.location not in self._loc_index:
            self.unknown_location_blocks += 1
            return
        key = (source, block.location)
        st = self._streams.get(key)
        if st is None:
            st = self._streams[key] = self._new_stream()
        result = st.stream.feed(block)
        if result == 'jump':
            self._reset_source(source)
            st = self._streams[key] = self._new_stream(jumps=1)
            st.stream.feed(block)
        elif result in {'restart', 'gap'}:
            st.last_trouble_ns = block.stamp_ns
            if result == 'restart':
                st.next_end.clear()
        if st.checked_rate != block.sample_rate:
            st.bands = self._fit_bands(source, block.location, block.sample_rate)
            st.checked_rate = block.sample_rate
        if source == 'sim':
            self._note_twin(block)
        self._latest_ns[source] = max(self._latest_ns.get(source, 0), block.stamp_ns)
        self._watch_events(source, block)
        for band in st.bands:
            self._run_windows(source, block.location, st, band)

    def _watch_events(self, source: str, block: AccelBlock) -> None:
        """The checks beside the windows: ride and curves at the floor, blows elsewhere."""
        place = self._channel_places_by_loc[block.location]
        if place == 'floor':
            self.ride.push(source, block, self._speed[source])
            if self.curving is not None:
                self._new_passes += self.curving.push(source, block, self._speed[source])
        if place not in IMPULSE_PLACES:
            return
        key = (source, block.location)
        if block.sample_rate < MIN_RATE_HZ:
            note = f'/{source}/{block.location}: not searched for impulses below {MIN_RATE_HZ:g} Hz'
            if note not in self.notes:
                self.notes.append(note)
            return
        watch = self._watches.get(key)
        if watch is None:
            watch = self._watches[key] = ImpulseWatch(source, block.location, self.config.impulses)
        self.impulses[source].add(watch.push(block))

    def _fit_bands(self, source: str, location: str, sample_rate: float) -> tuple[BandConfig, ...]:
        """The bands of a location's kind, as far as a stream at ``sample_rate`` carries them."""
        if not (math.isfinite(sample_rate) and sample_rate > 0):
            msg = f'/{source}/{location}: sample rate {sample_rate} Hz must be > 0'
            raise RailtwinError(msg)
        place = self._channel_places_by_loc[location]
        out = []
        for band in self.config.bands:
            if band.places is not None and place not in band.places:
                continue
            fitted, note = band.fit(sample_rate)
            if note is not None and (text := f'/{source}/{location}: {note}') not in self.notes:
                self.notes.append(text)
            if fitted is not None:
                fitted.check(sample_rate)
                out.append(fitted)
        return tuple(out)

    def _note_twin(self, block: AccelBlock) -> None:
        self._sim_seen = True
        if block.unavailable_channels:
            axes = {c.number: c.axis for c in self.layout.at(block.location)}
            self._comparison.mark_unavailable(block.location, block.unavailable_channels, axes)

    def feed_odom(self, source: str, odom: OdomSample) -> None:
        """Take one odometry sample; a jump back in time resets the source."""
        _check_source(source)
        if not self._speed[source].feed(odom):
            self._reset_source(source)
            self._speed[source].feed(odom)

    def _new_stream(self, jumps: int = 0) -> _StreamState:
        cfg = self.config
        longest = max(b.window_s for b in cfg.bands)
        # The longest window plus one second of slack, at the stream's own rate.
        stream = LocationStream(
            capacity_s=longest + 1.0,
            clip_level=cfg.clip_level,
            clip_run=cfg.clip_run,
            clip_min_level=cfg.clip_min_level,
        )
        stream.counters.time_jumps = jumps
        return _StreamState(stream)

    def _run_windows(self, source: str, location: str, st: _StreamState, band: BandConfig) -> None:
        s = st.stream
        end = st.next_end.get(band.name)
        if end is not None and end > s.next_index:  # most blocks end no window
            return
        fs = s.sample_rate
        n = band.samples(band.window_s, fs)
        hop = band.samples(band.update_s, fs)
        if n > s.capacity:
            msg = f'analysis band {band.name!r}: a {band.window_s} s window at {fs} Hz exceeds the buffer'
            raise RailtwinError(msg)
        if end is None:
            end = _aligned_end(s, s.first_index + n, hop)
        while end <= s.next_index:
            if end - n < s.run_start:  # the window would span a gap: skip to the first after it
                after = _aligned_end(s, s.run_start + n, hop)
                s.counters.gap_windows += min((after - end) // hop, n // hop)
                end = after
                continue
            got = s.window(end, n)
            if got is not None:
                self._analyse(source, location, st, band, got, end)
            end += hop
        st.next_end[band.name] = end

    def _analyse(  # noqa: PLR0917  # private step of _run_windows
        self,
        source: str,
        location: str,
        st: _StreamState,
        band: BandConfig,
        got: tuple[npt.NDArray[np.float32], npt.NDArray[np.bool_]],
        end: int,
    ) -> None:
        """Book a cut window and queue it; the spectra are computed in :meth:`_flush`."""
        s = st.stream
        x, bad = got
        n = x.shape[0]
        valid = ~bad
        s.counters.skipped_windows += int(bad.sum())
        st.last_valid, st.last_total = int(valid.sum()), valid.size
        start_ns, end_ns = s.stamp_of(end - n), s.stamp_of(end - 1)
        if bad.any():
            st.last_trouble_ns = end_ns
        if not valid.any():
            return
        # The speed is taken now, from the odometry fed so far, as when analysed at once.
        speed = self._window_speed(source, start_ns, end_ns)
        window = WindowInput(
            x,
            valid,
            end,
            start_ns,
            end_ns,
            speed,
            s.channels,
            s.axes,
            peaks=source in self.config.detect_sources,
        )
        self._queue.append(_Queued(source, location, band, s.sample_rate, window))
        self._queued_samples += x.size
        if len(self._queue) >= MAX_QUEUED or self._queued_samples >= MAX_QUEUED_SAMPLES:
            self._flush()

    def _flush(self) -> None:
        """Analyse the queued windows, those of one band, length and rate together, in order.

        Windows wait in the queue until the next poll (or until MAX_QUEUED of them, or
        MAX_QUEUED_SAMPLES samples, wait), so that the windows of every location that end at
        one instant are transformed in one call. Nothing reads what they add (evidence, run
        views, comparison, spectra) before a poll; ``views`` and ``comparison`` flush first.
        """
        if not self._queue:
            return
        queue, self._queue = self._queue, []
        self._queued_samples = 0
        groups: dict[tuple[BandConfig, float, int], list[int]] = {}
        for i, q in enumerate(queue):
            groups.setdefault((q.band, q.sample_rate, q.window.x.shape[0]), []).append(i)
        results: list[WindowResult | None] = [None] * len(queue)
        for (band, fs, _), members in groups.items():
            done = analyse_windows(
                [queue[i].window for i in members],
                fs,
                band,
                window=self.config.window,
                peak_snr=self.config.detector.peak_snr,
                peak_count=self.config.detector.peaks_per_window,
            )
            for i, res in zip(members, done, strict=True):
                results[i] = res
        for q, got in zip(queue, results, strict=True):
            assert got is not None
            self._add_result(q.source, q.location, got)

    def _add_result(self, source: str, location: str, res: WindowResult) -> None:
        self._pending[(source, location, res.band.name)] = res
        steady = not res.speed.spread > self.config.detector.max_speed_spread  # NaN (no odometry) passes
        if source in self.config.detect_sources and steady:
            self._stores[(source, res.band.name)].add(self._records(res, location))
            self._phases[(source, res.band.name)].add(location, res)
            self._shapes[(source, res.band.name)].add(location, res)
        self._views.add(source, location, res)
        self._comparison.add(source, location, res)

    @property
    def views(self) -> RunViewStore:
        """The run-long views for the report (speed maps, RMS by speed, mean spectra)."""
        self._flush()
        return self._views

    @property
    def comparison(self) -> Comparison:
        """The measured-vs-twin comparison of the run so far."""
        self._flush()
        return self._comparison

    def _window_speed(self, source: str, start_ns: int, end_ns: int) -> WindowSpeed:
        track = self._speed[source]
        if not len(track):  # the twin may run without its own odometry: use the other one
            track = self._speed['sim' if source == 'measured' else 'measured']
        return track.over(start_ns, end_ns)

    def _records(self, res: WindowResult, location: str) -> npt.NDArray[np.float64]:
        rows: list[tuple[float, ...]] = []
        t = res.end_ns / NS_PER_S
        loc = self._loc_index[location]
        for j, peaks in enumerate(res.peaks):
            if peaks is None:
                continue
            ch = res.channels[j]
            axle = 1.0 if ch in self._axle_channels else 0.0
            rows.extend(
                (t, res.speed.mean, f, a, fl, loc, ch, axle)
                for f, a, fl in zip(peaks.frequency, peaks.amplitude, peaks.floor, strict=True)
            )
        return np.asarray(rows, dtype=np.float64).reshape(-1, len(FIELDS))

    # -- output --------------------------------------------------------------------------

    def poll(
        self,
        now_ns: int | None = None,
        *,
        full_spectra: bool = False,
        force_comparison: bool = False,
        with_spectra: bool = True,
        final: bool = False,
    ) -> AnalysisOutput:
        """Spectra, changed findings, comparison and status since the last poll.

        Args:
            now_ns: The caller's clock (ns), for STALE; default: the newest data stamp.
            full_spectra: Spectra with every line instead of decimated for viewers.
            force_comparison: Return the comparison table even before ``compare_every_s``.
            with_spectra: False leaves the per-channel spectrum records out (``spectra`` is
                empty): an offline analysis that publishes none need not build them.
            final: The run has ended: the blows and curve passes still open are closed and
                returned as well.
        """
        self._flush()
        if final:
            self._close_events()
        now = now_ns if now_ns is not None else max(self._latest_ns.values(), default=0)
        viewer = None if full_spectra else self.config.viewer_lines
        spectra: list[ChannelSpectrum] = []
        for (source, location, _), res in self._pending.items() if with_spectra else ():
            spectra.extend(channel_spectra(res, source, location, self.rolling_radius, viewer_lines=viewer))
        self._pending.clear()
        findings: list[Finding] = []
        for source in self.config.detect_sources:
            for band in self.config.bands:
                store = self._stores[(source, band.name)]
                data_ns = self._latest_ns.get(source)
                if data_ns is not None:
                    findings.extend(
                        self.bank.evaluate(
                            source,
                            band,
                            store,
                            data_ns,
                            profiles=self._profiles(source, band.name),
                            phases=self._phases[(source, band.name)],
                            shapes=self._shapes[(source, band.name)],
                        )
                    )
        comparison = self._comparison_rows(now, force=force_comparison)
        impulses = [
            blow
            for source, log in self.impulses.items()
            for blow in log.take(None if final else self._latest_ns.get(source), self._speed[source])
        ]
        passes, self._new_passes = self._new_passes, []
        return AnalysisOutput(
            stamp_ns=now,
            spectra=tuple(spectra),
            findings=tuple(findings),
            comparison=comparison,
            location_status=self._location_status(now),
            detector_status=self.bank.status(
                self._has_odometry(), self._latest_ns, now, self.config.stale_timeout_s
            ),
            root_causes=self.bank.root_causes(),
            impulses=tuple(sorted(impulses, key=lambda e: e.stamp_ns)),
            curve_passes=tuple(passes),
            lateral_loads=tuple(self.curving.take_loads()) if self.curving is not None else (),
        )

    def _close_events(self) -> None:
        """The end of the run: close every open blow and curve pass."""
        for (source, _), watch in self._watches.items():
            self.impulses[source].add(watch.finish())
        if self.curving is not None:
            self._new_passes += self.curving.finish()

    def _comparison_rows(self, now: int, *, force: bool) -> tuple[ComparisonRow, ...]:
        """The table when it changed and ``compare_every_s`` has passed (or when forced)."""
        if not (self._sim_seen and self._comparison.changed):
            return ()
        due = (
            self._last_compare_ns is None
            or now - self._last_compare_ns >= self.config.compare_every_s * NS_PER_S
        )
        if not (due or force):
            return ()
        self._last_compare_ns = now
        return tuple(self._comparison.rows())

    def _has_odometry(self) -> dict[str, bool]:
        anyone = any(len(t) for t in self._speed.values())
        return dict.fromkeys(SOURCES, anyone)

    def _location_status(self, now: int) -> dict[str, Status]:
        out: dict[str, Status] = {}
        sources = sorted({s for s, _ in self._streams})
        for source in sources:
            for location in self.layout.locations:
                st = self._streams.get((source, location))
                out[f'/{source}/{location}'] = _stream_status(st, now, self.config.stale_timeout_s)
        return out

    def reset(self) -> None:
        """Forget all data and findings (configuration, modes and radius are kept)."""
        self._flush()  # what was fed before is forgotten as if analysed at once
        self.resets += 1
        self._init_state()

    def _reset_source(self, source: str) -> None:
        """A jump back in time: forget the source's streams, odometry, evidence and findings."""
        self._flush()
        self.resets += 1
        for key in [k for k in self._streams if k[0] == source]:
            del self._streams[key]
            if (watch := self._watches.pop(key, None)) is not None:
                self.impulses[source].add(watch.finish())
        # What is held is located with the odometry about to be forgotten, for the next poll.
        self.impulses[source].settle(self._speed[source])
        self.ride.drop_partial(source)
        if self.curving is not None:
            self._new_passes += self.curving.close(source)
        self._speed[source].clear()
        for key, store in self._stores.items():
            if key[0] == source:
                store.clear()
                self._phases[key].clear()
                self._shapes[key].clear()
        self._views.drop_source(source)
        self._latest_ns.pop(source, None)
        self.bank.reset_source(source)
        self._comparison.clear()

    # -- run-long state (quality, findings, summary) --------------------------------------------------

    def quality(self) -> dict[str, dict[str, int]]:
        """Data-quality counters per ``/<source>/<location>``."""
        return {f'/{s}/{loc}': st.stream.counters.as_dict() for (s, loc), st in sorted(self._streams.items())}

    def total_quality(self) -> QualityCounters:
        """Data-quality counters summed over every stream."""
        total = QualityCounters()
        for st in self._streams.values():
            for name, value in st.stream.counters.as_dict().items():
                setattr(total, name, getattr(total, name) + value)
        return total

    def _profiles(self, source: str, band: str) -> Profiles:
        """Amplitude along a line f = v / lambda from the maps of a source and band, per location."""
        locations = self.layout.locations

        def profile(loc: int, wavelength: float) -> LineProfile | None:
            smap = self._views.speed_map(source, locations[loc], band)
            return smap.profile(wavelength) if smap is not None else None

        return profile

    def all_findings(self) -> list[Finding]:
        """Every finding raised so far, with its latest evidence and current state."""
        return self.bank.all_findings()

    def root_causes(self) -> dict[str, RootCause]:
        """The current root cause per source."""
        return self.bank.root_causes()

    def streams(self) -> list[tuple[str, str]]:
        """(source, location) of every stream seen."""
        return sorted(self._streams)

    def state_summary(self) -> dict[str, object]:
        """The engine's state as plain data (for diagnostics and JSON)."""
        self._flush()
        return {
            'streams': {
                f'/{s}/{loc}': {
                    'channels': list(st.stream.channels),
                    'sample_rate_hz': st.stream.sample_rate,
                    'next_index': st.stream.next_index,
                    'quality': st.stream.counters.as_dict(),
                }
                for (s, loc), st in sorted(self._streams.items())
            },
            'odometry_samples': {s: len(t) for s, t in self._speed.items()},
            'evidence_records': {f'{s}/{b}': len(st) for (s, b), st in self._stores.items()},
            'findings_active': [f.as_dict() for f in self.bank.active_findings()],
            'root_causes': {s: rc.as_dict() for s, rc in self.bank.root_causes().items()},
            'impulses': {s: log.summary() for s, log in self.impulses.items()},
            'curve_passes': len(self.curving.passes) if self.curving is not None else None,
            'resets': self.resets,
            'unknown_location_blocks': self.unknown_location_blocks,
            'notes': list(self.notes),
            'rolling_radius_m': self.rolling_radius,
            'track_spacings_m': self.track_spacings,
            'modes': [{'frequency_hz': m.frequency_hz, 'kind': m.kind, 'label': m.label} for m in self.modes],
        }


def _aligned_end(s: LocationStream, earliest: int, hop: int) -> int:
    """The first window end at or after index ``earliest`` whose time is a multiple of the hop.

    Windows end on a grid of absolute time (multiples of ``update_s`` since the epoch), not of
    each stream's own index, so that two streams on one timeline (a recording and a twin that
    joined it later, on its sample grid) cut the same windows and can be compared sample by
    sample (coherence).
    """
    fs = s.sample_rate
    hop_ns = samples_to_ns(hop, fs)
    late_ns = -s.stamp_of(earliest) % hop_ns
    return earliest + ns_to_samples(late_ns, fs)


def _check_source(source: str) -> None:
    if source not in SOURCES:
        msg = f'unknown stream source {source!r} (expected one of {", ".join(SOURCES)})'
        raise RailtwinError(msg)


def _stream_status(st: _StreamState | None, now: int, timeout_s: float) -> Status:
    if st is None or st.stream.last_block_stamp_ns is None:
        return Status('STALE', 'no data yet')
    s, c, last_ns = st.stream, st.stream.counters, st.stream.last_block_stamp_ns
    # Where the data the analysis holds begins and ends (a restarted node, a late joiner: its
    # first window cannot begin before first_sample_stamp_ns), and the quality counters.
    values: dict[str, int | float | str] = {
        'blocks': c.blocks,
        'first_sample_stamp_ns': s.first_stamp_ns,
        'last_block_stamp_ns': last_ns,
        'sample_rate_hz': s.sample_rate,
        'gaps': c.gaps,
        'lost_samples': c.lost_samples,
        'restarts': c.restarts,
    }
    age = (now - last_ns) / NS_PER_S
    if age > timeout_s:
        return Status('STALE', f'no data for {age:.1f} s', values)
    if st.last_total and st.last_valid == 0:
        return Status('ERROR', 'every channel of the latest window holds NaN, Inf or clipped samples', values)
    if st.last_trouble_ns is not None and (now - st.last_trouble_ns) / NS_PER_S < WARN_HOLD_S:
        return Status(
            'WARN',
            f'recent data trouble: {c.gaps} gap(s), {c.skipped_windows} skipped channel window(s), '
            f'{c.restarts} restart(s)',
            values,
        )
    return Status('OK', f'{c.blocks} blocks', values)
