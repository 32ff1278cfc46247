"""Spectra of synthetic windows with known answers (synthetic signals, not measurements)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal
from railtwin.analysis.config import WINDOW_TYPES
from railtwin.analysis.spectra import (
    amplitude_spectrum,
    band_lines,
    decimate_peaks,
    dominant,
    find_peaks,
    segment_fft,
    welch_psd,
    window_values,
)

FS = 2000.0


def _tone(freq: float, amp: float, seconds: float, *, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds * FS)) / FS
    x = amp * np.sin(2 * np.pi * freq * t + 0.3) + noise * rng.standard_normal(t.size)
    return x.astype(np.float32)[:, None]


@pytest.mark.parametrize('window', WINDOW_TYPES)
def test_windows_are_scipys_periodic_windows_to_the_bit(window: str) -> None:
    for n in (1, 2, 3, 8, 999, 2000, 4000, 8192):
        ref = np.asarray(scipy.signal.get_window(window, n, fftbins=True), dtype=np.float32)
        got = window_values(window, n)
        assert got.dtype == np.float32
        np.testing.assert_array_equal(got, ref, err_msg=f'{window} of {n} samples')


def test_channels_given_as_rows_give_the_same_numbers() -> None:
    """The engine stacks channels as rows (c, N): the spectra are those of (N, c), to the bit."""
    rng = np.random.default_rng(4)
    x = rng.standard_normal((8000, 5)).astype(np.float32)  # synthetic noise
    rows = np.ascontiguousarray(x.T)
    f, a = amplitude_spectrum(x, FS, lines=90)
    f_r, a_r = amplitude_spectrum(rows, FS, lines=90, rows=True)
    np.testing.assert_array_equal(f, f_r)
    np.testing.assert_array_equal(a, a_r)
    centred = x - x.mean(axis=0, dtype=np.float32)[None, :]  # as the engine hands them over
    _, a_c = amplitude_spectrum(centred, FS, lines=90, centred=True)
    _, a_cr = amplitude_spectrum(np.ascontiguousarray(centred.T), FS, lines=90, centred=True, rows=True)
    np.testing.assert_array_equal(a_c, a_cr)
    s = segment_fft(x, nperseg=4000, noverlap=2000, detrend=False)
    s_r = segment_fft(rows, nperseg=4000, noverlap=2000, detrend=False, rows=True)
    assert s.shape == s_r.shape == (3, 2001, 5)
    np.testing.assert_array_equal(s, s_r)


@pytest.mark.parametrize('window', ['hann', 'hamming', 'blackman'])
def test_welch_equals_scipy_welch(window: str) -> None:
    rng = np.random.default_rng(1)
    x = rng.standard_normal((8000, 3)).astype(np.float32)  # synthetic noise
    f, p = welch_psd(x, FS, nperseg=4000, noverlap=2000, window=window)  # type: ignore[arg-type]
    f_ref, p_ref = scipy.signal.welch(
        x.astype(np.float64), FS, window=window, nperseg=4000, noverlap=2000, axis=0
    )
    np.testing.assert_allclose(f, f_ref)
    np.testing.assert_allclose(p, p_ref, rtol=2e-4, atol=1e-12)


def test_psd_integrates_to_the_variance_of_white_noise() -> None:
    rng = np.random.default_rng(2)
    x = (0.5 * rng.standard_normal((40000, 1))).astype(np.float32)  # synthetic white noise, sigma 0.5
    f, p = welch_psd(x, FS, nperseg=2000, noverlap=1000)
    variance = float(np.sum(p[:, 0]) * (f[1] - f[0]))
    assert variance == pytest.approx(0.25, rel=0.03)


def test_amplitude_spectrum_reads_the_sine_amplitude() -> None:
    x = _tone(40.0, 0.7, 4.0)  # 40 Hz lies on a line of a 4 s window
    f, a = amplitude_spectrum(x, FS)
    k = int(np.argmax(a[:, 0]))
    assert f[k] == pytest.approx(40.0)
    assert a[k, 0] == pytest.approx(0.7, rel=1e-3)


@pytest.mark.parametrize('freq', [1.73, 2.58, 3.48, 4.27, 5.08, 1.61, 3.333, 19.1])
def test_dominant_frequency_is_within_one_percent_between_lines(freq: float) -> None:
    # The five frequencies of seed 000 Table 1 (measured) and a few off-line values; 4 s window.
    x = _tone(freq, 0.2, 4.0, noise=0.02, seed=3)
    f, a = amplitude_spectrum(x, FS)
    lines = band_lines(f, 0.5, 20.0)
    f_dom, a_dom = dominant(a[:, 0], f[1] - f[0], lines)
    assert abs(f_dom / freq - 1) < 0.01
    assert abs(f_dom / freq - 1) < 0.003  # in fact better than 0.3 % at this noise level
    assert a_dom == pytest.approx(0.2, rel=0.2)


def test_band_lines_exclude_dc() -> None:
    f = np.arange(0, 10.0, 0.25)
    lines = band_lines(f, 0.0, 5.0)
    assert lines.start == 1
    assert f[lines.stop - 1] == 5.0


def test_find_peaks_reports_two_tones_and_nothing_on_noise() -> None:
    x = _tone(3.0, 0.3, 4.0, noise=0.05, seed=4) + _tone(7.5, 0.15, 4.0)
    f, a = amplitude_spectrum(x, FS)
    lines = band_lines(f, 0.5, 20.0)
    peaks = find_peaks(a[:, 0], f[1] - f[0], lines, snr=6.0, count=3)
    assert peaks.frequency.size == 2
    assert peaks.frequency[0] == pytest.approx(3.0, rel=0.005)
    assert peaks.frequency[1] == pytest.approx(7.5, rel=0.005)
    noise = _tone(1.0, 0.0, 4.0, noise=0.05, seed=5)
    f, a = amplitude_spectrum(noise, FS)
    assert find_peaks(a[:, 0], f[1] - f[0], lines, snr=6.0, count=3).frequency.size == 0


def test_decimation_keeps_the_peak() -> None:
    values = np.zeros(1001, dtype=np.float32)
    values[517] = 5.0
    idx, dec = decimate_peaks(values, 100)
    assert dec.size <= 101
    assert 517 in idx
    assert dec.max() == 5.0


def test_wiggles_on_a_sloping_skirt_are_not_peaks_but_a_line_on_it_is() -> None:
    # Synthetic amplitude spectrum: a 1/f^3 skirt (as below a strong low line) with 10 %
    # wiggles every 2 lines, which rise far above the band median; and one true line.
    k = np.arange(200, dtype=np.float64)
    skirt = 1e-2 * ((k + 10) / 10) ** -3 * (1 + 0.1 * np.sin(np.pi * k))
    amp = skirt.astype(np.float32)[:, None].copy()
    lines = slice(20, 200)
    assert find_peaks(amp[:, 0], 0.25, lines, snr=6.0, count=3).frequency.size == 0
    amp[120, 0] += 20 * skirt[120]  # a line 20 x the local skirt, with its Hann neighbours
    amp[119, 0] += 10 * skirt[119]
    amp[121, 0] += 10 * skirt[121]
    peaks = find_peaks(amp[:, 0], 0.25, lines, snr=6.0, count=3)
    assert peaks.frequency.size == 1
    assert peaks.frequency[0] == pytest.approx(120 * 0.25, abs=0.25)


def test_a_peak_on_a_slope_at_the_band_edge_is_not_extrapolated() -> None:
    # A spectrum falling from DC: inside a band starting at line 5 the largest line is the first
    # one, on the slope. Its frequency is that line, not a parabola vertex far outside the band.
    amp = np.linspace(10.0, 1.0, 64).astype(np.float32) ** 3
    f, _ = dominant(amp, 0.25, slice(5, 40))
    assert f == pytest.approx(5 * 0.25)


def test_amplitude_spectrum_of_the_first_lines_is_the_head_of_the_full_one() -> None:
    x = np.concatenate([_tone(3.5, 0.4, 4.0, noise=0.05, seed=s) for s in range(3)], axis=1)  # synthetic
    f_full, a_full = amplitude_spectrum(x, FS)
    f, a = amplitude_spectrum(x, FS, lines=83)
    np.testing.assert_array_equal(f, f_full[:83])
    np.testing.assert_array_equal(a, a_full[:83])
    assert f[int(np.argmax(a[:, 0]))] == pytest.approx(3.5)
