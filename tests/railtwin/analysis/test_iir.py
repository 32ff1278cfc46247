"""The impulse search's high-pass against scipy.signal (synthetic signals, not measurements)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal
from railtwin.analysis.iir import Biquad, butter2_highpass


@pytest.mark.parametrize(('cutoff', 'fs'), [(2.0, 2000.0), (2.0, 200.0), (40.0, 500.0), (0.5, 12800.0)])
def test_coefficients_are_scipys_butterworth(cutoff: float, fs: float) -> None:
    b, a = butter2_highpass(cutoff, fs)
    b_ref, a_ref = scipy.signal.butter(2, cutoff, 'highpass', fs=fs)
    np.testing.assert_allclose(b, b_ref, rtol=1e-12)
    np.testing.assert_allclose(a, a_ref, rtol=1e-12)


def test_a_cutoff_at_or_above_nyquist_is_refused() -> None:
    with pytest.raises(ValueError, match='must be in'):
        butter2_highpass(100.0, 200.0)
    with pytest.raises(ValueError, match='must be in'):
        butter2_highpass(0.0, 200.0)


def test_blocks_of_any_size_give_lfilter_started_at_rest() -> None:
    """Block by block, state carried, equals one lfilter call from the steady state of x[0]."""
    rng = np.random.default_rng(3)
    t = np.arange(12_001) / 2000.0
    # an offset (which the high-pass removes), a 0.3 Hz drift and noise: synthetic
    x = 9.81 + 0.5 * np.sin(2 * np.pi * 0.3 * t)[:, None] + rng.standard_normal((t.size, 3))
    b, a = butter2_highpass(2.0, 2000.0)
    zi = scipy.signal.lfilter_zi(b, a)[:, None] * x[0][None, :]
    ref, _ = scipy.signal.lfilter(b, a, x, axis=0, zi=zi)
    section = Biquad(b, a, first=x[0])
    sizes = [1, 1, 2, 3, 200, 0, 1000, 5, 1]
    parts, i = [], 0
    for n in sizes:
        parts.append(section.run(x[i : i + n]))
        i += n
    parts.append(section.run(x[i:]))
    got = np.concatenate(parts)
    assert got.shape == x.shape
    # direct form I against lfilter's transposed form II: equal to rounding (poles near z = 1)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)
    assert abs(got[:2000].mean()) < 0.1  # the 9.81 offset is gone from the first second on


def test_an_unnormalised_section_is_refused() -> None:
    with pytest.raises(ValueError, match='normalised'):
        Biquad(np.ones(3), np.array([2.0, 0.1, 0.1]), first=np.zeros(1))
