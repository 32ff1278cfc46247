"""Windows analysed together give what each gives alone (SYNTHETIC tones in noise)."""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest
from railtwin.analysis.config import HIGH_BAND, LOW_BAND, BandConfig
from railtwin.analysis.speed import WindowSpeed
from railtwin.analysis.window import WindowInput, WindowResult, analyse_window, analyse_windows
from railtwin.layout import AXES

FS = 2000.0


def _window(
    freq: float, c: int, seconds: float, *, seed: int, peaks: bool, bad: int | None = None
) -> WindowInput:
    """A SYNTHETIC window: a tone of ``freq`` Hz (amplitude 0.3) on every column, in white noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(seconds * FS)) / FS
    x = 0.3 * np.sin(2 * math.pi * freq * t + 0.4)[:, None] + 0.02 * rng.standard_normal((t.size, c))
    valid = np.ones(c, dtype=bool)
    if bad is not None:
        valid[bad] = False
    speed = WindowSpeed(mean=5.0 + seed, spread=0.0)
    axes = AXES[:c]  # at most three columns here
    return WindowInput(
        x.astype(np.float32), valid, 1000 * seed, seed, seed + 1, speed,
        tuple(range(1, c + 1)), axes, peaks,
    )  # fmt: skip


def _assert_same(a: WindowResult, b: WindowResult) -> None:
    for f in fields(WindowResult):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if isinstance(va, np.ndarray):
            np.testing.assert_array_equal(va, vb, err_msg=f.name)
        elif f.name == 'peaks':
            assert len(va) == len(vb)
            for pa, pb in zip(va, vb, strict=True):
                assert (pa is None) == (pb is None)
                if pa is not None:
                    np.testing.assert_array_equal(pa.frequency, pb.frequency)
                    np.testing.assert_array_equal(pa.amplitude, pb.amplitude)
        else:
            assert va == vb, f.name


@pytest.mark.parametrize(('band', 'tones'), [(LOW_BAND, (3.37, 7.31, 13.7)), (HIGH_BAND, (38.4, 57.3, 83.9))])
def test_windows_together_equal_each_alone_and_find_their_tones(
    band: BandConfig, tones: tuple[float, ...]
) -> None:
    inputs = [
        _window(tones[0], 3, band.window_s, seed=1, peaks=True),
        _window(tones[1], 2, band.window_s, seed=2, peaks=False),  # a source without detectors
        _window(tones[2], 3, band.window_s, seed=3, peaks=True, bad=1),  # one column with bad samples
    ]
    together = analyse_windows(inputs, FS, band, window='hann', peak_snr=6.0, peak_count=3)
    for w, res, tone in zip(inputs, together, tones, strict=True):
        alone = analyse_window(
            w.x, FS, band, window='hann', valid=w.valid, end_index=w.end_index, start_ns=w.start_ns,
            end_ns=w.end_ns, speed=w.speed, channels=w.channels, axes=w.axes, peak_snr=6.0,
            peak_count=3 if w.peaks else 0,
        )  # fmt: skip
        _assert_same(res, alone)
        ok = w.valid
        np.testing.assert_allclose(res.dominant_frequency[ok], tone, rtol=0.01)
        np.testing.assert_allclose(res.dominant_amplitude[ok], 0.3, rtol=0.1)
        np.testing.assert_allclose(res.rms[ok], math.sqrt(0.3**2 / 2 + 0.02**2), rtol=0.05)
        assert np.isnan(res.dominant_frequency[~ok]).all()
        for p, valid in zip(res.peaks, ok, strict=True):
            assert (p is not None) == (w.peaks and bool(valid))
            if p is not None:
                assert p.frequency[0] == pytest.approx(tone, rel=0.01)  # the strongest peak
