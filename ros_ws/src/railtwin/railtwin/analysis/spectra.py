"""Spectra of one window of samples, vectorised over the channels of a location.

Symbols: x the samples of a window, shape (N, c) (m/s^2); fs the sampling rate (Hz);
w the window function (the periodic windows of scipy.signal.get_window); delta_f = fs / N (Hz).

- Welch PSD ((m/s^2)^2/Hz): segments of ``nperseg`` samples, ``noverlap`` overlap, the
  mean of each segment removed, density scaling, mean over segments; the same numbers as
  ``scipy.signal.welch(x, fs, window, nperseg, noverlap, axis=0)`` (tested), computed in
  float32 with one FFT call because scipy's version costs six times as much here.
- Single-sided amplitude spectrum (m/s^2): A_k = 2 |X_k| / sum(w) over the whole window, so
  that a sinusoid of amplitude a reads a at its line.
- Dominant frequency: the largest line in a band, refined by fitting a parabola to the
  log-amplitude of the line and its two neighbours (exact for a Gaussian peak; for a Hann
  window the error is below 0.01 delta_f).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt
import scipy.fft

from railtwin.analysis.config import WindowType

F32 = npt.NDArray[np.float32]
F64 = npt.NDArray[np.float64]

#: Floor of the log in the peak interpolation (m/s^2): keeps log() finite on exact zeros.
_TINY = 1e-30
#: A peak must be the largest within PROMINENCE_LINES lines and exceed PROMINENCE times
#: the lines PROMINENCE_LINES away on both sides (see find_peaks_all).
PROMINENCE = 1.3
PROMINENCE_LINES = 3


@lru_cache(maxsize=32)
def _ones(n: int) -> F32:
    return np.ones(n, dtype=np.float32)


def column_means(x: F32) -> F32:
    """Mean of every column of ``x`` (N, c), as a matrix-vector product.

    numpy's axis-0 reduction of a tall, narrow array is about 25 times slower than BLAS here.
    """
    return np.asarray(_ones(x.shape[0]) @ x, dtype=np.float32) / np.float32(x.shape[0])


#: Every window is a sum of cosines, w = sum_k a_k cos(k phi), phi from -pi to pi: the
#: coefficients of scipy.signal.windows (hann and hamming as general_hamming(alpha), that is
#: [alpha, 1 - alpha]). Computed here as scipy does, because importing scipy.signal costs
#: 0.7 CPU-s at every start for these six formulas (``get_window`` gives the same values, tested).
_COSINE_TERMS: dict[WindowType, tuple[float, ...]] = {
    'hann': (0.5, 1.0 - 0.5),
    'hamming': (0.54, 1.0 - 0.54),
    'blackman': (0.42, 0.50, 0.08),
    'blackmanharris': (0.35875, 0.48829, 0.14128, 0.01168),
    'flattop': (0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368),
    'boxcar': (1.0,),
}


@lru_cache(maxsize=32)
def window_values(kind: WindowType, n: int) -> F32:
    """The periodic window ``kind`` of ``n`` samples (``scipy.signal.get_window(kind, n)``), float32.

    Periodic: the symmetric window of n + 1 samples without its last, as for FFT bins.
    """
    terms = _COSINE_TERMS[kind]
    if n <= 1:  # scipy's guard: a window of one sample is that sample
        return np.ones(max(n, 0), dtype=np.float32)
    phi = np.linspace(-np.pi, np.pi, n + 1)
    w = np.zeros(n + 1)
    for k, a in enumerate(terms):
        w += a * np.cos(k * phi)
    return np.asarray(w[:n], dtype=np.float32)


def segment_fft(
    x: F32,
    *,
    nperseg: int,
    noverlap: int,
    window: WindowType = 'hann',
    detrend: bool = True,
    rows: bool = False,
) -> npt.NDArray[np.complex64]:
    """Windowed FFT of every Welch segment of every column, shape (segments, nperseg // 2 + 1, c).

    With ``detrend`` the mean of each segment is removed first (scipy's
    ``detrend='constant'``); the engine removes the window's mean once instead, which differs
    only in the lowest lines of each segment. ``rows``: ``x`` is given channel by row, (c, N)
    (the same numbers come out).
    """
    w = window_values(window, nperseg)
    step = nperseg - noverlap
    if rows:
        segs = np.lib.stride_tricks.sliding_window_view(x, nperseg, axis=1)[:, ::step].transpose(1, 0, 2)
    else:
        segs = np.lib.stride_tricks.sliding_window_view(x, nperseg, axis=0)[::step]  # (s, c, nperseg)
    if detrend:
        segs = segs - segs.mean(axis=-1, keepdims=True)
    spec = scipy.fft.rfft(segs * w, axis=-1)
    return np.transpose(spec, (0, 2, 1)).astype(np.complex64, copy=False)


def psd_from_segments(
    spec: npt.NDArray[np.complex64], fs: float, nperseg: int, window: WindowType = 'hann'
) -> F32:
    """Welch PSD ((m/s^2)^2/Hz), shape (nf, c), from the output of :func:`segment_fft`."""
    w = window_values(window, nperseg).astype(np.float64)
    power = (spec.real**2 + spec.imag**2).mean(axis=0).astype(np.float32)
    power *= np.float32(1.0 / (fs * float(np.sum(w**2))))
    # One-sided: double every line but DC (and Nyquist for an even segment).
    last = power.shape[0] - 1 if nperseg % 2 == 0 else power.shape[0]
    power[1:last] *= 2.0
    return np.asarray(power, dtype=np.float32)


def welch_psd(
    x: F32, fs: float, *, nperseg: int, noverlap: int, window: WindowType = 'hann'
) -> tuple[F64, F32]:
    """Welch power spectral density of every column of ``x``.

    Args:
        x: Samples, shape (N, c) (m/s^2), N >= nperseg.
        fs: Sampling rate (Hz).
        nperseg: Segment length (samples).
        noverlap: Overlap of consecutive segments (samples), < nperseg.
        window: Window function name.

    Returns:
        Frequencies (Hz), shape (nperseg // 2 + 1,), and the PSD ((m/s^2)^2/Hz), shape (nf, c).
    """
    spec = segment_fft(x, nperseg=nperseg, noverlap=noverlap, window=window)
    return scipy.fft.rfftfreq(nperseg, 1.0 / fs), psd_from_segments(spec, fs, nperseg, window)


def coherence_from_segments(sx: npt.NDArray[np.complex64], sy: npt.NDArray[np.complex64]) -> F64:
    """Magnitude-squared coherence |Pxy|^2 / (Pxx Pyy) of two segment-FFT sets of equal shape.

    Equals ``scipy.signal.coherence`` for the same segments (the scale factors cancel).
    """
    pxy = (sx * np.conj(sy)).sum(axis=0)
    pxx = (np.abs(sx) ** 2).sum(axis=0).astype(np.float64)
    pyy = (np.abs(sy) ** 2).sum(axis=0).astype(np.float64)
    with np.errstate(invalid='ignore', divide='ignore'):
        return np.asarray(np.abs(pxy) ** 2 / (pxx * pyy), dtype=np.float64)


def amplitude_spectrum(
    x: F32,
    fs: float,
    *,
    window: WindowType = 'hann',
    centred: bool = False,
    lines: int | None = None,
    rows: bool = False,
) -> tuple[F64, F32]:
    """Single-sided amplitude spectrum of every column over the whole window.

    Args:
        x: Samples (N, c) (m/s^2).
        fs: Sampling rate (Hz).
        window: Window function name.
        centred: True when the mean of every column was already removed.
        lines: Only the first ``lines`` lines (from DC); None: every line. The analysis
            bands use a few per cent of the lines of a 2 kHz stream.
        rows: ``x`` is given channel by row, (c, N), C-contiguous: the layout the FFT runs
            along, so no transposed copy is made (the same numbers come out).

    Returns:
        Frequencies (Hz), shape (N // 2 + 1,) or (lines,), and amplitudes (m/s^2), shape
        (nf, c).
    """
    if rows:  # a view (N, c) of the rows; a copy when the means are taken here, as from (N, c)
        x = x.T if centred else np.ascontiguousarray(x.T)
    n = x.shape[0]
    w = window_values(window, n)
    if not centred:
        x = x - column_means(x)[None, :]
    # FFT along contiguous rows of the transposed window (faster than along axis 0).
    spec = scipy.fft.rfft(np.multiply(x.T, w, order='C'), axis=-1)
    if lines is not None:
        spec = spec[:, :lines]
    amp = np.abs(spec).astype(np.float32).T * np.float32(2.0 / float(np.sum(w, dtype=np.float64)))
    amp[0] *= 0.5
    return scipy.fft.rfftfreq(n, 1.0 / fs)[: spec.shape[1]], amp


def interpolate_peak(amp: F32, k: int, df: float) -> tuple[float, float]:
    """Sub-line frequency (Hz) and amplitude of the peak at line ``k`` of ``amp`` (1-D).

    Fits a parabola to the log-amplitudes of lines k - 1, k, k + 1; at an edge the line
    itself is returned.
    """
    if k <= 0 or k >= amp.shape[0] - 1:
        return k * df, float(amp[k])
    a, b, c = np.log(np.maximum(amp[k - 1 : k + 2].astype(np.float64), _TINY))
    denom = a - 2.0 * b + c
    # Only a local maximum is interpolated: at the edge of a search band the line can sit on
    # a slope (a neighbour outside the band is larger), where the parabola's vertex lies far
    # outside the three lines and would give a meaningless frequency.
    if denom >= 0 or a > b or c > b:
        return k * df, float(amp[k])
    p = 0.5 * (a - c) / denom
    return (k + p) * df, float(np.exp(b - 0.25 * (a - c) * p))


@dataclass(frozen=True)
class Peaks:
    """The strongest peaks of one channel's spectrum in a band.

    Attributes:
        frequency: Interpolated frequencies (Hz), strongest first.
        amplitude: Interpolated amplitudes (m/s^2).
        snr: Amplitude over the floor (1).
        floor: Floor at each peak: the median amplitude of the band (m/s^2).
    """

    frequency: F64
    amplitude: F64
    snr: F64
    floor: F64


def band_lines(freqs: F64, f_low: float, f_high: float) -> slice:
    """The lines of ``freqs`` within [f_low, f_high], as a slice (DC never included)."""
    lo = max(1, int(np.searchsorted(freqs, f_low, side='left')))
    hi = int(np.searchsorted(freqs, f_high, side='right'))
    return slice(lo, max(lo + 1, hi))


def find_peaks(amp: F32, df: float, lines: slice, *, snr: float, count: int) -> Peaks:
    """The ``count`` strongest local maxima of ``amp`` (1-D) in ``lines``; see :func:`find_peaks_all`."""
    return find_peaks_all(amp[:, None], df, lines, snr=snr, count=count)[0]


def dominant(amp: F32, df: float, lines: slice) -> tuple[float, float]:
    """Dominant frequency (Hz, interpolated) and amplitude (m/s^2) of ``amp`` (1-D) in ``lines``."""
    seg = amp[lines]
    k = (lines.start or 0) + int(np.argmax(seg))
    return interpolate_peak(amp, k, df)


def decimate_peaks(values: F32, lines: int) -> tuple[npt.NDArray[np.intp], F32]:
    """Peak-preserving decimation: the index and value of the maximum of each group of lines."""
    n = values.shape[0]
    if n <= lines:
        return np.arange(n), values
    group = int(np.ceil(n / lines))
    pad = (-n) % group
    padded = np.concatenate([values, np.full(pad, -np.inf, dtype=values.dtype)]) if pad else values
    blocks = padded.reshape(-1, group)
    idx = np.argmax(blocks, axis=1) + np.arange(blocks.shape[0]) * group
    return idx, values[idx]


def interpolate_peaks(
    amp: F32, rows: npt.NDArray[np.intp], cols: npt.NDArray[np.intp], df: float
) -> tuple[F64, F64]:
    """Vectorised :func:`interpolate_peak`: peaks at (rows, cols) of ``amp`` (nf, c)."""
    inner = (rows > 0) & (rows < amp.shape[0] - 1)
    r = np.clip(rows, 1, amp.shape[0] - 2)
    a = np.log(np.maximum(amp[r - 1, cols].astype(np.float64), _TINY))
    b = np.log(np.maximum(amp[r, cols].astype(np.float64), _TINY))
    c = np.log(np.maximum(amp[r + 1, cols].astype(np.float64), _TINY))
    denom = a - 2.0 * b + c
    ok = inner & (denom < 0) & (b >= a) & (b >= c)  # local maxima only (see interpolate_peak)
    p = np.where(ok, 0.5 * (a - c) / np.where(ok, denom, -1.0), 0.0)
    freq = np.asarray((rows + p) * df, dtype=np.float64)
    level = np.where(ok, np.exp(b - 0.25 * (a - c) * p), amp[rows, cols].astype(np.float64))
    return freq, np.asarray(level, dtype=np.float64)


def dominant_all(amp: F32, df: float, lines: slice) -> tuple[F64, F64]:
    """Dominant frequency (Hz) and amplitude (m/s^2) of every column of ``amp`` (nf, c) in ``lines``."""
    rows = (lines.start or 0) + np.argmax(amp[lines], axis=0)
    return interpolate_peaks(amp, rows, np.arange(amp.shape[1]), df)


def find_peaks_all(amp: F32, df: float, lines: slice, *, snr: float, count: int) -> list[Peaks]:
    """The ``count`` strongest peaks of every column of ``amp`` (nf, c) in ``lines``."""
    return dominant_and_peaks(amp, df, lines, snr=snr, count=count)[2]


def dominant_and_peaks(
    amp: F32, df: float, lines: slice, *, snr: float, count: int
) -> tuple[F64, F64, list[Peaks]]:
    """Dominant frequency and amplitude of every column, and its ``count`` strongest peaks.

    One interpolation serves both (the cost of a window is mostly call overhead).

    A peak is the largest line within ``PROMINENCE_LINES`` lines on either side, exceeds
    ``snr`` times the band's median amplitude, and exceeds ``PROMINENCE`` times both lines
    ``PROMINENCE_LINES`` away. The last two tests reject the small wiggles on a sloping
    spectrum (the skirt of a strong low line, a resonance flank), which rise above a
    band-wide floor without being lines. A steady line's main lobe is narrower than three
    lines; a line that has just begun (a short burst at the end of the window) is wider,
    which is why the factor stays small (1.3) rather than 2: it keeps the onset latency.
    """
    seg = amp[lines]
    n_cols = amp.shape[1]
    n = seg.shape[0]
    start = lines.start or 0
    d = PROMINENCE_LINES
    if n < 2 * d + 1:
        dom_f, dom_a = dominant_all(amp, df, lines)
        empty = np.zeros(0)
        return dom_f, dom_a, [Peaks(empty, empty, empty, empty) for _ in range(n_cols)]
    floors = np.partition(seg, n // 2, axis=0)[n // 2]  # the (upper) median of the band
    inner = seg[d : n - d]
    is_max = np.ones(inner.shape, dtype=bool)
    for k in range(1, d + 1):  # the largest line within +-d lines
        is_max &= (inner > seg[d - k : n - d - k]) & (inner >= seg[d + k : n - d + k])
    prominent = (inner > PROMINENCE * seg[: n - 2 * d]) & (inner > PROMINENCE * seg[2 * d :])
    rows, cols = np.nonzero(is_max & prominent & (inner > snr * floors[None, :]) & (floors[None, :] > 0))
    vals = inner[rows, cols]
    order = np.lexsort((-vals, cols))  # by column, strongest first
    rows, cols = rows[order], cols[order]
    starts = np.searchsorted(cols, np.arange(n_cols))
    rank = np.arange(cols.size) - starts[cols]
    keep = rank < count
    rows, cols = rows[keep] + d + start, cols[keep]
    dom_rows = start + np.argmax(seg, axis=0)
    freq, level = interpolate_peaks(
        amp, np.concatenate([dom_rows, rows]), np.concatenate([np.arange(n_cols), cols]), df
    )
    dom_f, dom_a = freq[:n_cols], level[:n_cols]
    freq, level = freq[n_cols:], level[n_cols:]
    # The peaks are sorted by column: each column's are one slice.
    bounds = np.searchsorted(cols, np.arange(n_cols + 1)).tolist()
    out = []
    for j, floor in enumerate(floors.tolist()):
        a, b = bounds[j], bounds[j + 1]
        f_j, l_j = freq[a:b], level[a:b]
        out.append(Peaks(f_j, l_j, l_j / floor, np.full(b - a, floor)))
    return dom_f, dom_a, out
