"""The status line of ``run_status``: no ``nan`` before data arrives, numbers rounded; the twin's
amplitude against the measurement's and the online calibration's state (SYNTHETIC spectra)."""

from __future__ import annotations

import math
import re

import pytest
from railtwin_msgs.msg import Spectrum
from railtwin_ros.run_status import amplitude_ratio, calibration_state, status_line


def test_status_line_before_and_after_data() -> None:
    before = status_line(math.nan, 33, math.nan, math.nan, [])
    assert not re.search(r'\bnan\b', before)
    assert before.startswith('v=   -- km/h')  # the demo shows lines starting with v=
    assert 'calibration' not in before  # no online calibration: not mentioned
    after = status_line(
        20.0 / 3.6, 33, 3.4567, math.nan, ['resonance (measured)'], 0.3449, '2 value(s) settled'
    )
    assert after == (
        'v= 20.0 km/h  ch33 dominant: measured  3.46 Hz, twin    -- Hz  twin/measured 0.34  '
        'calibration: 2 value(s) settled  active: resonance (measured)'
    )


def _spectrum(source: str, amplitude: list[float], dominant: float) -> Spectrum:
    msg = Spectrum()
    msg.source = source
    msg.frequencies = [0.0, 0.5, 1.0, 1.5, 2.0]
    msg.amplitude = amplitude
    msg.dominant_frequency = dominant
    return msg


def test_amplitude_ratio_at_the_measured_dominant_line() -> None:
    measured = _spectrum('measured', [0.1, 0.2, 2.0, 0.2, 0.1], 1.0)
    twin = _spectrum('sim', [0.1, 0.3, 0.5, 4.0, 0.1], 1.5)  # its own peak elsewhere
    assert amplitude_ratio(measured, twin) == pytest.approx(0.25)  # 0.5 / 2.0 at 1.0 Hz
    assert math.isnan(amplitude_ratio(measured, None))
    assert math.isnan(amplitude_ratio(_spectrum('measured', [0.0] * 5, 1.0), twin))


def test_calibration_state_in_words() -> None:
    assert calibration_state(None) == ''
    assert calibration_state({'settled': [], 'seconds': 12.0}) == 'nothing settled after 12 s'
    record = {'settled': ['secondary.stiffness', 'effective_rolling_radius'], 'seconds': 40.2}
    assert calibration_state(record) == '2 value(s) settled after 40 s'
