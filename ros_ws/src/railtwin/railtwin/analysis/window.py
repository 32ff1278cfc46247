"""Analysis of one window of one location in one band, and the published spectrum record.

One call computes, for all channels of the location at once: the segment FFTs (Welch
PSD and, later, coherence), the amplitude spectrum over the whole window, the RMS, and per
channel the dominant line and the strongest peaks. The PSD lines are sampled at the
amplitude lines by linear interpolation so that one frequency axis serves both (the
segment resolution is coarser than the window's) when a spectrum is published.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.fft

from railtwin.analysis.config import BandConfig, WindowType
from railtwin.analysis.spectra import (
    F32,
    F64,
    Peaks,
    amplitude_spectrum,
    band_lines,
    column_means,
    decimate_peaks,
    dominant_all,
    dominant_and_peaks,
    psd_from_segments,
    segment_fft,
)
from railtwin.analysis.speed import WindowSpeed, wavelength, wheel_order
from railtwin.layout import Axis

#: Windows of two streams (two sources, two locations) are the same instant's when their last
#: samples carry the same stamp to within this (ns): well below half a sample period at 2 kHz,
#: so only truly time-aligned windows go together.
SAME_END_NS = 100_000


@dataclass(frozen=True)
class WindowResult:
    """Spectra of one window of one location (all channels).

    Attributes:
        band: The band.
        end_index: Index of the sample after the window.
        start_ns: Stamp of the first sample (ns).
        end_ns: Stamp of the last sample (ns).
        speed: Speed over the window.
        channels: Channels (columns).
        axes: Axis of each column.
        valid: Columns without bad samples.
        freqs: Amplitude-spectrum line frequencies from DC to the band's top (Hz).
        amp: Amplitude spectrum (m/s^2), shape (len(freqs), c).
        psd_freqs: Welch line frequencies (Hz), from DC to the band's top.
        psd: Welch PSD at ``psd_freqs`` ((m/s^2)^2/Hz), shape (len(psd_freqs), c).
        peak_lines: Lines of the band (a slice of ``freqs``).
        seg_freqs: Segment-FFT line frequencies of the band (Hz).
        seg: Segment FFTs at ``seg_freqs``, shape (segments, len(seg_freqs), c).
        rms: RMS over the window, mean removed (m/s^2), shape (c,).
        dominant_frequency: Per column (Hz); NaN for invalid columns.
        dominant_amplitude: Per column (m/s^2).
        peaks: Strongest significant peaks per column (None for invalid columns, and for all
            columns when no peaks were asked for).
    """

    band: BandConfig
    end_index: int
    start_ns: int
    end_ns: int
    speed: WindowSpeed
    channels: tuple[int, ...]
    axes: tuple[Axis, ...]
    valid: npt.NDArray[np.bool_]
    freqs: F64
    amp: F32
    psd_freqs: F64
    psd: F32
    peak_lines: slice
    seg_freqs: F64
    seg: npt.NDArray[np.complex64]
    rms: F64
    dominant_frequency: F64
    dominant_amplitude: F64
    peaks: tuple[Peaks | None, ...]

    @property
    def end_key(self) -> int:
        """The window's end on the ``SAME_END_NS`` grid: equal for time-aligned windows."""
        return round(self.end_ns / SAME_END_NS)

    @property
    def df(self) -> float:
        """Line spacing of the amplitude spectrum (Hz)."""
        return float(self.freqs[1] - self.freqs[0])


@dataclass(frozen=True)
class WindowInput:
    """One window of one location to analyse (see :func:`analyse_windows`).

    Attributes:
        x: Samples (N, c) (m/s^2).
        valid: Columns without bad samples.
        end_index: Index of the sample after the window.
        start_ns: Stamp of the first sample (ns).
        end_ns: Stamp of the last sample (ns).
        speed: Speed over the window.
        channels: Channels (columns).
        axes: Axis of each column.
        peaks: True to find the strongest peaks of every valid column.
    """

    x: F32
    valid: npt.NDArray[np.bool_]
    end_index: int
    start_ns: int
    end_ns: int
    speed: WindowSpeed
    channels: tuple[int, ...]
    axes: tuple[Axis, ...]
    peaks: bool


def analyse_window(
    x: F32,
    fs: float,
    band: BandConfig,
    *,
    window: WindowType,
    valid: npt.NDArray[np.bool_],
    end_index: int,
    start_ns: int,
    end_ns: int,
    speed: WindowSpeed,
    channels: tuple[int, ...],
    axes: tuple[Axis, ...],
    peak_snr: float,
    peak_count: int,
) -> WindowResult:
    """Spectra, RMS, dominant lines and peaks of one window ``x`` (N, c) (m/s^2)."""
    one = WindowInput(x, valid, end_index, start_ns, end_ns, speed, channels, axes, peak_count > 0)
    return analyse_windows([one], fs, band, window=window, peak_snr=peak_snr, peak_count=peak_count)[0]


def _centred_rows(inputs: Sequence[WindowInput]) -> tuple[F32, npt.NDArray[np.float64]]:
    """The windows' channels as rows (c, N) with their means removed, and every channel's RMS.

    Stacked channel by row because the FFTs run along rows: the windows (N, c) are copied in
    transposed, which costs a tenth of stacking them side by side (inner loops of c = 3
    elements). The mean is taken one window at a time (BLAS sums a wider matrix in another
    order, which would make a window's numbers depend, in the last bits, on the windows beside
    it); the mean square is summed along each row in float64 (numpy's pairwise sum).
    """
    n = inputs[0].x.shape[0]
    out = np.empty((sum(w.x.shape[1] for w in inputs), n), dtype=np.float32)
    rms = np.empty(out.shape[0], dtype=np.float64)
    c0 = 0
    for w in inputs:
        rows = out[c0 : c0 + w.x.shape[1]]
        rows[...] = w.x.T
        rows -= column_means(w.x)[:, None]
        rms[c0 : c0 + rows.shape[0]] = np.sqrt(np.square(rows).sum(axis=1, dtype=np.float64) / n)
        c0 += rows.shape[0]
    return out, rms


def analyse_windows(
    inputs: Sequence[WindowInput],
    fs: float,
    band: BandConfig,
    *,
    window: WindowType,
    peak_snr: float,
    peak_count: int,
) -> list[WindowResult]:
    """:func:`analyse_window` of several windows of one length, band and rate, in one pass.

    Every step works channel by channel, so the channels of all the windows are stacked (as
    rows, :func:`_centred_rows`) and transformed together (one FFT call instead of one a window:
    the cost of a window is mostly call overhead), then cut apart again; the results are those
    of one window at a time.
    """
    xm, rms = _centred_rows(inputs)
    nperseg = band.samples(band.segment_s, fs)
    noverlap = min(nperseg - 1, round(band.overlap * nperseg))
    f_all = scipy.fft.rfftfreq(xm.shape[1], 1.0 / fs)  # the amplitude spectrum's lines
    top = int(np.searchsorted(f_all, band.f_high, side='right')) + 2
    freqs, amp = amplitude_spectrum(xm, fs, window=window, centred=True, lines=top, rows=True)
    spec = segment_fft(xm, nperseg=nperseg, noverlap=noverlap, window=window, detrend=False, rows=True)
    seg_f_all = np.fft.rfftfreq(nperseg, 1.0 / fs).astype(np.float64)
    seg_top = int(np.searchsorted(seg_f_all, band.f_high, side='right')) + 2
    seg_lines = band_lines(seg_f_all, band.f_low, band.f_high)
    psd = psd_from_segments(spec[:, :seg_top], fs, nperseg, window)
    seg = spec[:, seg_lines, :]
    lines = band_lines(freqs, band.f_low, band.f_high)
    df = float(freqs[1] - freqs[0])
    all_peaks: list[Peaks | None]
    if peak_count > 0 and any(w.peaks for w in inputs):
        dom_f, dom_a, found = dominant_and_peaks(amp, df, lines, snr=peak_snr, count=peak_count)
        all_peaks = list(found)
    else:  # no window of a source the detectors look at
        dom_f, dom_a = dominant_all(amp, df, lines)
        all_peaks = [None] * xm.shape[0]
    out = []
    c0 = 0
    for w in inputs:
        cols = slice(c0, c0 + w.x.shape[1])
        c0 = cols.stop
        f_w, a_w = dom_f[cols].copy(), dom_a[cols].copy()
        f_w[~w.valid] = math.nan
        a_w[~w.valid] = math.nan
        peaks = [p if ok and w.peaks else None for p, ok in zip(all_peaks[cols], w.valid, strict=True)]
        out.append(
            WindowResult(
                band=band,
                end_index=w.end_index,
                start_ns=w.start_ns,
                end_ns=w.end_ns,
                speed=w.speed,
                channels=w.channels,
                axes=w.axes,
                valid=w.valid,
                freqs=freqs,
                amp=np.ascontiguousarray(amp[:, cols]),
                psd_freqs=seg_f_all[:seg_top],
                psd=np.ascontiguousarray(psd[:, cols]),
                peak_lines=lines,
                seg_freqs=seg_f_all[seg_lines],
                seg=np.ascontiguousarray(seg[:, :, cols]),
                rms=rms[cols],
                dominant_frequency=f_w,
                dominant_amplitude=a_w,
                peaks=tuple(peaks),
            )
        )
    return out


@dataclass(frozen=True)
class ChannelSpectrum:
    """The spectrum of one channel over one window (Spectrum.msg).

    Attributes:
        source: ``measured`` or ``sim``.
        location: Sensor location.
        channel: Test-layout channel.
        axis: Vehicle axis.
        band: Analysis band name.
        stamp_ns: Time of the last sample of the window (ns).
        window_length: Window length (s).
        frequency_resolution: Line spacing (Hz).
        speed: Mean speed over the window (m/s); NaN without odometry.
        decimated: True when the lines were decimated for viewers (peak-preserving).
        frequencies: Line frequencies (Hz).
        psd: Welch PSD ((m/s^2)^2/Hz).
        amplitude: Single-sided amplitude (m/s^2).
        dominant_frequency: Interpolated dominant frequency (Hz).
        dominant_amplitude: Its amplitude (m/s^2).
        wavelength: speed / dominant frequency (m); NaN without speed.
        order: Wheel order of the dominant line (1); NaN without speed or radius.
        rms: RMS over the window (m/s^2).
    """

    source: str
    location: str
    channel: int
    axis: str
    band: str
    stamp_ns: int
    window_length: float
    frequency_resolution: float
    speed: float
    decimated: bool
    frequencies: npt.NDArray[np.float32]
    psd: npt.NDArray[np.float32]
    amplitude: npt.NDArray[np.float32]
    dominant_frequency: float
    dominant_amplitude: float
    wavelength: float
    order: float
    rms: float


def channel_spectra(
    res: WindowResult, source: str, location: str, rolling_radius: float | None, *, viewer_lines: int | None
) -> list[ChannelSpectrum]:
    """Spectrum records of the valid channels of a window; decimated when ``viewer_lines``."""
    out = []
    for j, ch in enumerate(res.channels):
        if not res.valid[j]:
            continue
        amp = res.amp[:, j]
        psd_j = np.interp(res.freqs, res.psd_freqs, res.psd[:, j]).astype(np.float32)
        if viewer_lines is not None and amp.shape[0] > viewer_lines:
            idx, amp_d = decimate_peaks(amp, viewer_lines)
            freqs, psd, amp, decimated = res.freqs[idx], psd_j[idx], amp_d, True
        else:
            freqs, psd, decimated = res.freqs, psd_j, False
        f_dom = float(res.dominant_frequency[j])
        out.append(
            ChannelSpectrum(
                source=source,
                location=location,
                channel=ch,
                axis=res.axes[j],
                band=res.band.name,
                stamp_ns=res.end_ns,
                window_length=res.band.window_s,
                frequency_resolution=res.df,
                speed=res.speed.mean,
                decimated=decimated,
                frequencies=np.asarray(freqs, dtype=np.float32),
                psd=np.asarray(psd, dtype=np.float32),
                amplitude=np.asarray(amp, dtype=np.float32),
                dominant_frequency=f_dom,
                dominant_amplitude=float(res.dominant_amplitude[j]),
                wavelength=wavelength(res.speed.mean, f_dom),
                order=wheel_order(f_dom, res.speed.mean, rolling_radius),
                rms=float(res.rms[j]),
            )
        )
    return out
