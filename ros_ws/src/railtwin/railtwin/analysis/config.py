"""Options of the analysis engine, validated where they are made.

Symbols used throughout the analysis: fs the sampling rate (Hz), N the window length
(samples), hop the update interval (samples), delta_f = fs / N the line spacing of the
amplitude spectrum (Hz), v the speed (m/s), lambda = v / f the excitation wavelength (m).

Every default below is a stated assumption of this module, not a fit to any seed result:
the bands follow the physics of the excitations (car-body and wheel-order lines below
20 Hz, the P2 band 20-100 Hz of Jenkins et al. 1974), the window lengths follow the
frequency resolution needed for a 1 % frequency error, the thresholds follow the noise
statistics of an amplitude spectrum (see ``spectra.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal, get_args

from railtwin.errors import RailtwinError
from railtwin.units import kmh_to_mps

WindowType = Literal['hann', 'hamming', 'blackman', 'blackmanharris', 'flattop', 'boxcar']
WINDOW_TYPES: tuple[WindowType, ...] = get_args(WindowType)

Place = Literal['axle box', 'bogie', 'floor']
PLACES: tuple[Place, ...] = get_args(Place)


def place_of(location: str) -> Place:
    """The kind of a sensor location: ``bogie1/axle2`` is an axle box, ``floor/mid`` the floor."""
    last = location.rsplit('/', 1)[-1]
    if last.startswith('axle'):
        return 'axle box'
    if location.startswith('floor'):
        return 'floor'
    return 'bogie'


#: The seed track spacings (m): box-beam ribs (seed 000), PC beams joined by finger plates
#: (seed 002), sleepers (a usual ballasted-track spacing, assumption), welded rail joints
#: (seed 001).
DEFAULT_TRACK_SPACINGS: dict[str, float] = {
    'ribs': 1.6,
    'beams': 22.0,
    'sleepers': 0.65,
    'rail_joints': 100.0,
}


#: Highest frequency a stream carries usefully, as a fraction of its sampling rate: the pass
#: band of a DAQ's anti-alias filter (sigma-delta converters pass up to about 0.45 fs; the
#: stated assumption for a stream whose filter is not known). A band edge above it is
#: lowered to it for that stream, a band entirely above it is dropped for that stream.
PASSBAND_FRACTION = 0.45
#: A band lowered to less than this ratio of upper to lower edge is dropped instead.
MIN_EDGE_RATIO = 1.25


class AnalysisConfigError(RailtwinError):
    """An analysis option is out of range."""


@dataclass(frozen=True)
class BandConfig:
    """One analysis band: its own window, Welch segments and update rate.

    Attributes:
        name: Name of the band, e.g. ``low``.
        f_low: Lower edge of the band searched for peaks (Hz); DC is always excluded.
        f_high: Upper edge of the band (Hz).
        window_s: Length of the analysed window (s).
        segment_s: Welch segment length (s), at most ``window_s``.
        overlap: Welch segment overlap (fraction, 0 <= overlap < 1).
        update_s: A new spectrum every ``update_s`` seconds of data (s).
        min_evidence_windows: Windows of this band a finding needs before it can be raised.
        places: Kinds of location analysed in this band (``axle box``, ``bogie``, ``floor``);
            None: every location.
        history_records: Evidence records kept for this band; None: the detector default.
            The detectors run over the whole history at every update, so a band updated
            often keeps a shorter one.
    """

    name: str
    f_low: float
    f_high: float
    window_s: float
    segment_s: float
    overlap: float = 0.5
    update_s: float = 1.0
    min_evidence_windows: int = 3
    places: tuple[Place, ...] | None = None
    history_records: int | None = None

    def covers(self, location: str) -> bool:
        """True when the band analyses this sensor location (its kind is one of :attr:`places`)."""
        return self.places is None or place_of(location) in self.places

    def check(self, sample_rate: float) -> None:
        """Raise AnalysisConfigError when the band does not fit the sampling rate (Hz)."""
        where = f'analysis band {self.name!r}'
        if not 0 < self.f_low < self.f_high:
            msg = f'{where}: need 0 < f_low < f_high, got f_low={self.f_low} f_high={self.f_high}'
            raise AnalysisConfigError(msg)
        if self.f_high >= sample_rate / 2:
            msg = f'{where}: f_high {self.f_high} Hz is not below the Nyquist frequency {sample_rate / 2} Hz'
            raise AnalysisConfigError(msg)
        if not 0 < self.segment_s <= self.window_s:
            msg = (
                f'{where}: need 0 < segment_s <= window_s, got segment_s={self.segment_s} '
                f'window_s={self.window_s}'
            )
            raise AnalysisConfigError(msg)
        if self.f_low < 2.0 / self.window_s:
            msg = f'{where}: f_low {self.f_low} Hz is below two lines of a {self.window_s} s window'
            raise AnalysisConfigError(msg)
        if not 0 <= self.overlap < 1:
            msg = f'{where}: overlap {self.overlap} must be in [0, 1)'
            raise AnalysisConfigError(msg)
        if not 0 < self.update_s <= self.window_s:
            msg = f'{where}: need 0 < update_s <= window_s, got update_s={self.update_s}'
            raise AnalysisConfigError(msg)
        if self.places is not None and not set(self.places) <= set(PLACES):
            msg = f'{where}: unknown place(s) in {self.places} (expected {", ".join(PLACES)})'
            raise AnalysisConfigError(msg)
        if self.history_records is not None and self.history_records < 64:  # noqa: PLR2004
            msg = f'{where}: history_records {self.history_records} must be >= 64'
            raise AnalysisConfigError(msg)
        if self.min_evidence_windows < 1:
            msg = f'{where}: min_evidence_windows {self.min_evidence_windows} must be >= 1'
            raise AnalysisConfigError(msg)

    def fit(self, sample_rate: float) -> tuple[BandConfig | None, str | None]:
        """The band as a stream sampled at ``sample_rate`` (Hz) can carry it, and a note.

        Returns ``(self, None)`` when the stream carries the whole band; the band with its
        upper edge lowered to ``PASSBAND_FRACTION * sample_rate`` and a note when only part;
        ``(None, note)`` when the stream carries too little of it to analyse.
        """
        top = PASSBAND_FRACTION * sample_rate
        if self.f_high <= top:
            return self, None
        where = f'band {self.name!r} ({self.f_low:g}-{self.f_high:g} Hz)'
        usable = f'{top:.4g} Hz, {PASSBAND_FRACTION:g} x the {sample_rate:.6g} Hz sampling rate'
        if top < MIN_EDGE_RATIO * self.f_low:
            return None, f'{where} dropped: the stream carries up to {usable}'
        return replace(self, f_high=top), f'{where}: upper edge lowered to {usable}'

    def samples(self, seconds: float, sample_rate: float) -> int:
        """A duration (s) in whole samples at ``sample_rate`` (Hz)."""
        return max(1, round(seconds * sample_rate))


#: Car-body, bogie and wheel-order lines: 4 s windows give delta_f = 0.25 Hz; the
#: log-parabola interpolation of a Hann peak is then good to about 0.01 delta_f, i.e.
#: 0.15 % at 1.7 Hz (the 10 km/h line of seed 000).
LOW_BAND = BandConfig('low', 0.5, 20.0, window_s=4.0, segment_s=2.0, overlap=0.5, update_s=1.0)
#: The P2 band (20-100 Hz): short windows so that a 40 Hz line is seen within 1 s; at the
#: axle boxes only, where the P2 resonance of the unsprung mass shows; a shorter evidence
#: history (4096 records: about 30-90 s at four axle boxes) keeps four updates a second cheap.
HIGH_BAND = BandConfig(
    'high',
    20.0,
    100.0,
    window_s=1.0,
    segment_s=0.5,
    overlap=0.5,
    update_s=0.25,
    min_evidence_windows=3,
    places=('axle box',),
    history_records=4096,
)


@dataclass(frozen=True)
class DetectorConfig:
    """Thresholds of the signature detectors.

    Attributes:
        peak_snr: A spectral peak counts as evidence when its amplitude exceeds this many
            times the median amplitude of the band (1), and stands out from its neighbours
            (``spectra.find_peaks_all``). For Gaussian noise the amplitude of a line is
            Rayleigh distributed; 6 times the median is exceeded with probability
            exp(-(6 * 1.177)^2 / 2) = 1.6e-11 per line.
        peaks_per_window: Strongest peaks per channel and window kept as evidence.
        min_speed: Slower windows are not used for speed-related evidence (m/s).
        max_speed_spread: Windows whose speed varies by more than this fraction of its mean
            are not used as evidence (1): while the vehicle accelerates, a line sweeps through
            the window and, where its amplitude changes fast (a resonance), the spectral peak
            no longer sits at the frequency of the mean speed.
        line_tolerance: Relative half-width of a line in wavelength or frequency (1).
        min_speed_ratio: v_max / v_min a line needs before it counts as seen at several
            speeds (1).
        wavelength_systematic: Relative systematic uncertainty of a measured wavelength (1):
            odometry speed calibration and the rolling radius (assumption: 1 %).
        max_z: Largest normalised distance |lambda - lambda_c| / sigma of a consistent
            candidate (1).
        undecided_ratio: The root cause is undecided when the second candidate's likelihood
            is at least this fraction of the first's (1).
        max_wheel_order: Highest wheel polygon order considered (1).
        max_track_harmonic: Highest harmonic k of a track spacing (lambda = spacing / k) (1).
        fixed_band: Band of the speed-independent P2 detector (Hz).
        fixed_merge: Fixed lines closer than this (relative) to a neighbour are one band (1).
        resonance_near: Relative distance |f / f_mode - 1| counted as at the mode (1).
        resonance_far: Relative distance counted as away from the mode (1).
        resonance_gain: Amplitude gain near the mode over away from it that counts as
            amplification (1).
        activate: Confidence at which a finding becomes active (0..1).
        clear: Confidence below which an active finding is cleared (0..1).
        clear_after: Consecutive evaluations below ``clear`` before clearing (1).
        stale_s: A line without new evidence for this long no longer supports a finding (s).
        history_records: Evidence records kept per source and band (bounded memory).
        single_speed_factor: Confidence factor of a line not yet seen at several speeds (1).
    """

    peak_snr: float = 6.0
    peaks_per_window: int = 3
    min_speed: float = 1.0
    max_speed_spread: float = 0.1
    line_tolerance: float = 0.02
    min_speed_ratio: float = 1.15
    wavelength_systematic: float = 0.01
    max_z: float = 3.0
    undecided_ratio: float = 0.1
    max_wheel_order: int = 24
    max_track_harmonic: int = 3
    fixed_band: tuple[float, float] = (20.0, 100.0)
    fixed_merge: float = 0.2
    resonance_near: float = 0.1
    resonance_far: float = 0.25
    resonance_gain: float = 2.0
    activate: float = 0.5
    clear: float = 0.25
    clear_after: int = 3
    stale_s: float = 10.0
    history_records: int = 16384
    single_speed_factor: float = 0.7

    def check(self) -> None:
        """Raise AnalysisConfigError on an impossible threshold."""
        checks = {
            'peak_snr': self.peak_snr > 1,
            'peaks_per_window': self.peaks_per_window >= 1,
            'line_tolerance': 0 < self.line_tolerance < 0.2,  # noqa: PLR2004
            'min_speed_ratio': self.min_speed_ratio > 1,
            'max_speed_spread': self.max_speed_spread > 0,
            'wavelength_systematic': 0 <= self.wavelength_systematic < 0.5,  # noqa: PLR2004
            'max_z': self.max_z > 0,
            'undecided_ratio': 0 < self.undecided_ratio < 1,
            'max_wheel_order': self.max_wheel_order >= 1,
            'max_track_harmonic': self.max_track_harmonic >= 1,
            'fixed_band': 0 < self.fixed_band[0] < self.fixed_band[1],
            'fixed_merge': 0 < self.fixed_merge < 1,
            'resonance_near/far': 0 < self.resonance_near < self.resonance_far < 1,
            'resonance_gain': self.resonance_gain > 1,
            'activate/clear': 0 < self.clear < self.activate <= 1,
            'clear_after': self.clear_after >= 1,
            'stale_s': self.stale_s > 0,
            'history_records': self.history_records >= 64,  # noqa: PLR2004
            'single_speed_factor': 0 < self.single_speed_factor <= 1,
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            msg = f'detector option(s) out of range: {", ".join(bad)}'
            raise AnalysisConfigError(msg)


@dataclass(frozen=True)
class ImpulseConfig:
    """Thresholds of the impulse detector (``impulses.py``; each a stated assumption given there).

    Attributes:
        crest: An impulse exceeds this many background RMS (1).
        min_peak: ... and this acceleration (m/s^2), so that a quiet sensor's noise spike is
            not an impact.
        highpass_hz: Corner of the high-pass filter (Hz): below the car-body and bogie modes
            that carry vibration (> 0.5 Hz), above a curve's quasi-static acceleration.
        background_s: Time constant of the background mean square, and the warm-up (s).
            A 2 s warm-up: a stream's first 2 s (and after a restart) are not searched.
        merge_s: Flags closer than this are one event (s): one blow rings for a few ms.
        max_events: Events kept per run for the report (the counts cover all).
    """

    crest: float = 6.0
    min_peak: float = 2.0
    highpass_hz: float = 2.0
    background_s: float = 2.0
    merge_s: float = 0.05
    max_events: int = 1000

    def check(self) -> None:
        """Raise RailtwinError on a value out of range."""
        bad = [
            name
            for name in ('crest', 'min_peak', 'highpass_hz', 'background_s', 'merge_s')
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0)
        ]
        if bad:
            msg = f'impulse detector: {", ".join(bad)} must be finite and > 0'
            raise AnalysisConfigError(msg)
        if self.max_events < 1:
            msg = f'impulse detector: max_events {self.max_events} must be >= 1'
            raise AnalysisConfigError(msg)


@dataclass(frozen=True)
class AnalysisConfig:
    """All options of the analysis engine.

    Attributes:
        bands: Analysis bands (each its own window and rate).
        window: Window function of the spectra (scipy.signal.get_window name).
        detector: Detector thresholds.
        clip_level: Samples with |a| >= clip_level are clipped (m/s^2); None: only the
            flat-top test below.
        clip_run: A run of this many identical samples at the block's extreme value counts
            as clipped (1): an ADC at full scale repeats its limit, a real signal does not.
        clip_min_level: The flat-top test ignores values below this magnitude (m/s^2), so
            that quiet, quantised data is not mistaken for clipping.
        stale_timeout_s: A location without data for this long is STALE (s).
        speed_map_max: Upper speed of the speed-frequency maps (m/s); 432 km/h covers seed 001.
        speed_map_step: Speed bin of the speed-frequency map (m/s).
        freq_map_step: Smallest frequency bin of the maps (Hz); each band's map uses its
            own line spacing when that is coarser.
        compare_speed_band: Width of a comparison speed band (m/s); 5 km/h by default.
        compare_every_s: The comparison table is rebuilt at most this often (s of data).
        viewer_lines: Lines of a decimated spectrum for viewers (1).
        detect_sources: Sources the detectors run on.
        impulses: The impulse detector (bogies and axle boxes).
    """

    bands: tuple[BandConfig, ...] = (LOW_BAND, HIGH_BAND)
    window: WindowType = 'hann'
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    clip_level: float | None = None
    clip_run: int = 8
    clip_min_level: float = 1.0
    stale_timeout_s: float = 2.0
    speed_map_max: float = 120.0
    speed_map_step: float = 0.5
    freq_map_step: float = 0.25
    compare_speed_band: float = kmh_to_mps(5.0)
    compare_every_s: float = 5.0
    viewer_lines: int = 256
    detect_sources: tuple[str, ...] = ('measured', 'sim')
    impulses: ImpulseConfig = field(default_factory=ImpulseConfig)

    def check(self, sample_rate: float) -> None:
        """Validate every option for a stream sampled at ``sample_rate`` (Hz)."""
        if not self.bands:
            msg = 'analysis config has no band'
            raise AnalysisConfigError(msg)
        names = [b.name for b in self.bands]
        if len(set(names)) != len(names):
            msg = f'analysis band names repeat: {names}'
            raise AnalysisConfigError(msg)
        for band in self.bands:
            band.check(sample_rate)
        if self.window not in WINDOW_TYPES:
            msg = f'unknown window {self.window!r} (expected one of {", ".join(WINDOW_TYPES)})'
            raise AnalysisConfigError(msg)
        self.detector.check()
        self.impulses.check()
        if self.clip_level is not None and not self.clip_level > 0:
            msg = f'clip_level {self.clip_level} m/s^2 must be > 0'
            raise AnalysisConfigError(msg)
        if self.clip_run < 2:  # noqa: PLR2004
            msg = f'clip_run {self.clip_run} must be >= 2'
            raise AnalysisConfigError(msg)
        positive = {
            'stale_timeout_s': self.stale_timeout_s,
            'speed_map_max': self.speed_map_max,
            'speed_map_step': self.speed_map_step,
            'freq_map_step': self.freq_map_step,
            'compare_speed_band': self.compare_speed_band,
            'compare_every_s': self.compare_every_s,
        }
        bad = [name for name, value in positive.items() if not value > 0]
        if bad:
            msg = f'analysis option(s) must be > 0: {", ".join(bad)}'
            raise AnalysisConfigError(msg)
        if self.viewer_lines < 8:  # noqa: PLR2004
            msg = f'viewer_lines {self.viewer_lines} must be >= 8'
            raise AnalysisConfigError(msg)
