"""The live spectrogram: one column per spectrum, newest at the right, a fresh start when time goes back.

Spectra here are SYNTHETIC (a line at a known frequency).
"""

from __future__ import annotations

import numpy as np
import pytest
from railtwin.live.spectrogram import Spectrogram


def _line(hz: float, amp: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    f = np.arange(0.5, 20.0, 0.125)  # finer than the 0.25 Hz bins: the largest line of a bin wins
    a = np.full(f.size, 1e-3)
    a[np.argmin(np.abs(f - hz))] = amp
    return f, a


def test_columns_scroll_with_time_and_keep_the_line_in_its_bin() -> None:
    gram = Spectrogram(columns=4, freq_max=20.0, freq_step=0.25)
    for t, hz in enumerate((2.0, 3.0, 4.0, 5.0, 6.0, 7.0)):  # 6 spectra into 4 columns
        gram.add(float(t), 5.0, *_line(hz))
    assert gram.times().tolist() == [2.0, 3.0, 4.0, 5.0]  # the oldest two scrolled out
    level = gram.levels()
    assert level.shape == (80, 4)
    peaks = gram.frequencies[np.nanargmax(level, axis=0)]
    assert peaks.tolist() == [4.125, 5.125, 6.125, 7.125]  # bin centres of 4, 5, 6, 7 Hz
    assert np.nanmax(level) == pytest.approx(120.0)  # 1 m/s^2 = 120 dB re 1 um/s^2
    assert np.isnan(level[0]).all()  # below the first line (0-0.25 Hz): nothing, not zero


def test_image_is_frequency_up_time_right_and_black_until_filled() -> None:
    gram = Spectrogram(columns=10, freq_max=20.0, freq_step=0.25)
    gram.add(0.0, 5.0, *_line(2.0))
    gram.add(1.0, 5.0, *_line(15.0))
    img = gram.image()
    assert img.shape == (80, 10, 3)
    assert not img[:, :8].any()  # eight empty columns on the left
    newest, older = img[:, 9].sum(axis=1), img[:, 8].sum(axis=1)
    assert np.argmax(newest) == 80 - 1 - 60  # 15 Hz: bin 60, counted from the top row
    assert np.argmax(older) == 80 - 1 - 8  # 2 Hz: bin 8


def test_time_going_back_starts_again() -> None:
    gram = Spectrogram(columns=5)
    for t in (10.0, 11.0, 12.0):
        gram.add(t, 5.0, *_line(3.0))
    gram.add(1.0, 5.0, *_line(3.0))  # a looping replay
    assert gram.times().tolist() == [1.0]
    assert gram.restarts == 1
