"""Waveforms for viewers: min/max columns keep every peak; the decimated trace is anti-aliased.

Signals here are SYNTHETIC sinusoids with known answers.
"""

from __future__ import annotations

import numpy as np
import pytest
from railtwin.live.traces import Envelope, TraceDecimator

RATE = 2000.0


def test_envelope_keeps_a_one_sample_spike_and_the_span() -> None:
    env = Envelope(span_s=2.0, columns=40)  # 50 ms columns
    x = 0.1 * np.sin(2 * np.pi * 3.0 * np.arange(8000) / RATE)  # 4 s at 2 kHz
    x[5001] = 9.0  # one sample at 2.5005 s
    for start in range(0, 8000, 333):  # blocks that do not line up with the columns
        env.add(start / RATE, RATE, x[start : start + 333])
    t, lo, hi = env.columns()
    assert len(t) == 40
    assert t[0] == pytest.approx(2.025)
    assert t[-1] == pytest.approx(3.975)  # the last 2 s only
    assert np.all(np.diff(t) > 0)
    assert hi.max() == 9.0
    assert t[np.argmax(hi)] == pytest.approx(2.525)  # the spike's column
    assert lo.min() == pytest.approx(-0.1, abs=1e-3)


def test_envelope_starts_again_when_the_record_goes_back() -> None:
    env = Envelope(span_s=1.0, columns=10)
    env.add(100.0, RATE, np.ones(2000))
    env.add(0.0, RATE, np.full(200, 2.0))
    t, _lo, hi = env.columns()
    assert t.max() < 1.0
    assert set(hi.tolist()) == {2.0}


def _amplitude(y: np.ndarray, rate: float, hz: float) -> float:
    n = np.arange(y.size)
    return float(2 * abs(np.mean(y * np.exp(-2j * np.pi * hz * n / rate))))


def test_decimated_trace_passes_the_band_and_rejects_what_would_alias() -> None:
    dec = TraceDecimator(RATE, 50.0)
    assert (dec.factor, dec.output_rate) == (40, 50.0)
    n = np.arange(int(40 * RATE))  # 40 s
    # 3 Hz in the pass band; 53 Hz would fold onto 3 Hz at 50 Hz without the filter.
    x = np.sin(2 * np.pi * 3.0 * n / RATE) + np.sin(2 * np.pi * 53.0 * n / RATE)
    times, ys = [], []
    for start in range(0, n.size, 200):  # 0.1 s blocks, as the streams carry them
        t, y = dec.add(start, start / RATE, x[start : start + 200, None])
        times.append(t)
        ys.append(y[:, 0])
    t, y = np.concatenate(times), np.concatenate(ys)
    assert np.allclose(np.diff(t), 1 / 50.0)  # every 40th sample, whatever the blocks
    steady = y[200:]  # after the filter's start
    assert _amplitude(steady, 50.0, 3.0) == pytest.approx(1.0, abs=0.01)  # 0.05 dB ripple
    whole = TraceDecimator(RATE, 50.0).add(0, 0.0, x[:, None])[1][200:, 0]
    assert np.allclose(whole, steady, atol=1e-9)  # blocks give the trace of the whole record
    naive = x[::40][200:]  # plain picking: 53 Hz lands on 3 Hz and doubles it
    assert _amplitude(naive, 50.0, 3.0) > 1.5


def test_a_gap_restarts_the_filter_instead_of_ringing() -> None:
    dec = TraceDecimator(RATE, 50.0)
    dec.add(0, 0.0, np.zeros((4000, 1)))
    _t, y = dec.add(10_000, 5.0, np.full((4000, 1), 2.0))  # lost samples, then a level of 2
    # Started from the new level: flat, no step response (the level within the 0.05 dB ripple).
    assert np.ptp(y[:, 0]) < 1e-9
    assert y[0, 0] == pytest.approx(2.0, rel=0.006)
