"""Ride indices: RMS and the Sperling index from synthetic signals with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from railtwin.comfort import SperlingWindows, rms, sperling, sperling_lines, sperling_weight

FS = 2000.0


def _sine(amplitude: float, freq: float, seconds: float = 10.0) -> np.ndarray:
    t = np.arange(int(seconds * FS)) / FS
    return amplitude * np.sin(2 * np.pi * freq * t)


def test_rms_of_a_sine() -> None:
    assert rms(_sine(2.0, 5.0)) == pytest.approx(2.0 / np.sqrt(2), rel=1e-6)


def test_sperling_of_a_pure_tone_is_the_textbook_value() -> None:
    # Synthetic: one vertical line of 0.5 m/s^2 = 50 cm/s^2 (peak) at 4 Hz. By hand, from the
    # weighting of GB 5599 (REFERENCE.md section 3), f^2 = 16:
    #   B_h(4) = 0.737 sqrt((1.911*16 + 4^2) / ((1 - 0.277*16)^2 + (1.563*4 - 0.0368*64)^2))
    #          = 0.737 sqrt(46.576 / 26.964) = 0.9686,  B_v = B_h / 1.25 = 0.7749
    #   Wz = (50 * 0.7749)^0.3 = 38.745^0.3 = 2.9955
    # (the older single-line form (A B)^(2/6.67), exponent 0.29985, would give 2.9938).
    assert sperling(_sine(0.5, 4.0), FS) == pytest.approx(2.9955, rel=1e-4)
    assert sperling(_sine(0.5, 4.0), FS, 'lateral') == pytest.approx((50 * 0.96863) ** 0.3, rel=1e-4)


def test_sperling_scales_with_amplitude_to_the_power_0_3() -> None:
    one, two = sperling(_sine(0.2, 6.0), FS), sperling(_sine(0.4, 6.0), FS)
    assert two / one == pytest.approx(2**0.3, rel=1e-6)


def test_leakage_does_not_change_the_index() -> None:
    # Half a bin off (the worst case): the Hann lobe keeps the tone's power together.
    on_bin = sperling(_sine(0.3, 5.0), FS)
    off_bin = sperling(_sine(0.3, 5.05), FS)
    assert off_bin == pytest.approx(on_bin, rel=1e-3)


def test_broadband_lines_combine_as_the_tenth_power_sum_by_hand() -> None:
    # Synthetic comb of 8 tones, 1-15 Hz, 0.05 m/s^2 each. By hand, per line (f, B_v(f) from
    # the formula, a B in cm/s^2, (a B)^3):
    #   W = (sum_i (5 B_i)^3)^(1/10), the standard's combination over frequency components.
    freqs = np.array([1.0, 2.0, 3.0, 5.0, 7.0, 9.0, 12.0, 15.0])
    a = 0.05
    signal = np.sum([_sine(a, f) for f in freqs], axis=0)
    f2 = freqs**2
    num = 1.911 * f2 + (0.25 * f2) ** 2
    b = 0.737 * np.sqrt(num / ((1 - 0.277 * f2) ** 2 + (1.563 * freqs - 0.0368 * freqs**3) ** 2))
    b /= 1.25
    by_hand = float(np.sum((a * 100 * b) ** 3) ** 0.1)
    energy_sum = float(np.sum((a * 100 * b) ** 2) ** (1 / 6.67))
    assert sperling(signal, FS) == pytest.approx(by_hand, rel=1e-3)
    assert sperling_lines(np.full(freqs.size, a), freqs) == pytest.approx(by_hand, rel=1e-9)
    # The old energy sum is wrong for a spread spectrum: clearly larger here.
    assert energy_sum > 1.05 * by_hand
    assert by_hand == pytest.approx(1.7259, abs=1e-4)  # the number worked out once by hand


def test_weighting_favours_a_few_hertz_and_vertical_is_lateral_over_1_25() -> None:
    f = np.array([1.0, 5.0, 30.0])
    vertical, lateral = sperling_weight(f, 'vertical'), sperling_weight(f, 'lateral')
    np.testing.assert_allclose(lateral / vertical, 1.25)
    assert vertical[1] > vertical[0]
    assert vertical[1] > vertical[2]


def test_sperling_of_lines_equals_that_of_the_sampled_signal() -> None:
    signal = _sine(0.3, 4.0) + _sine(0.1, 12.0)
    from_lines = sperling_lines(np.array([0.3, 0.1]), np.array([4.0, 12.0]))
    assert from_lines == pytest.approx(sperling(signal, FS), rel=1e-6)


def test_windowed_sperling_does_not_depend_on_the_chunking() -> None:
    rng = np.random.default_rng(4)
    signal = rng.standard_normal(int(25 * FS)) * 0.1  # synthetic noise, 25 s
    whole = SperlingWindows(FS, window_s=10.0)
    whole.push(signal)
    chunked = SperlingWindows(FS, window_s=10.0)
    for part in np.array_split(signal, 37):
        chunked.push(part)
    assert len(whole.values) == 2
    assert chunked.values == whole.values
    assert whole.values[0] == pytest.approx(sperling(signal[: int(10 * FS)], FS))
