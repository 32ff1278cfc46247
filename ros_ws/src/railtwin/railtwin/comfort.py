"""Ride indices: RMS per channel and the Sperling index Wz.

Shared by the dynamics (simulated ride) and the analysis (measured ride), so it imports neither.

Sperling (seed 003 eq. 5, the usual weighting), f in Hz, a in cm/s^2:
``B_h(f) = 0.737 sqrt((1.911 f^2 + (0.25 f^2)^2) / ((1 - 0.277 f^2)^2 + (1.563 f - 0.0368 f^3)^2))``
(lateral), ``B_v(f) = B_h(f) / 1.25`` (vertical). One line of amplitude ``a_i`` (peak) has
``W_i = (a_i^3 B(f_i)^3)^(1/10)`` (seed 003 eq. 5, the per-line index); a spectrum combines its
lines as the standard does (GB 5599): ``Wz = (sum_i W_i^10)^(1/10) = (sum_i a_i^3 B(f_i)^3)^(1/10)``.
For a single line this is the same as ``(a^2 B^2)^(1/6.67)``; for several lines it is not (an
energy sum ``(sum a_i^2 B_i^2)^(1/6.67)`` overstates a spread spectrum).

The lines of a record: its Hann-windowed power spectrum (scaled so that the bins add up to the
mean square) is cut at its local minima into lobes; a lobe is one frequency component, with
amplitude ``sqrt(2 E)`` (E its power) at its power-weighted frequency. A tone gives one lobe
whatever its offset from the FFT bins (the Hann main lobe holds > 99.9 % of its power), so the
index of a tone does not depend on the record length; broadband noise gives lobes of about
two bins each.
Scale: 1 just noticeable, 2.5 pronounced, 3 strong but tolerable, 3.5 unpleasant, 4 harmful.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from railtwin.errors import RailtwinError

Direction = Literal['vertical', 'lateral']
FloatArray = npt.NDArray[np.floating[Any]]
_CM = 100.0
_EXPONENT = 0.1


def rms(samples: FloatArray, axis: int = 0) -> FloatArray:
    """Root mean square along ``axis`` (same unit as the samples)."""
    out: FloatArray = np.sqrt(np.mean(np.square(samples, dtype=np.float64), axis=axis))
    return out


def sperling_weight(f: FloatArray, direction: Direction = 'vertical') -> FloatArray:
    """Sperling weighting B(f) (1) at frequencies f (Hz)."""
    f = np.asarray(f, dtype=np.float64)
    num = 1.911 * f**2 + (0.25 * f**2) ** 2
    den = (1.0 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2
    b: FloatArray = 0.737 * np.sqrt(num / den)
    return b / 1.25 if direction == 'vertical' else b


def sperling(
    accel: FloatArray,
    sample_rate: float,
    direction: Direction = 'vertical',
    band: tuple[float, float] = (0.5, 40.0),
) -> float:
    """Sperling index Wz of an acceleration record (m/s^2) sampled at ``sample_rate`` (Hz).

    Args:
        accel: Acceleration (m/s^2), 1-D.
        sample_rate: Sampling rate (Hz).
        direction: ``vertical`` or ``lateral`` weighting.
        band: Frequency band of the lines used (Hz); the weighting is meant for 0.5-40 Hz.
    """
    x = np.asarray(accel, dtype=np.float64).ravel()
    if x.size < 2 or not sample_rate > 0:  # noqa: PLR2004
        msg = f'sperling: need >= 2 samples and a rate > 0 (got {x.size} samples at {sample_rate} Hz)'
        raise RailtwinError(msg)
    amp, freq = spectral_lines(x, sample_rate)
    keep = (freq >= band[0]) & (freq <= band[1])
    return _combine(amp[keep], freq[keep], direction)


def spectral_lines(x: FloatArray, sample_rate: float) -> tuple[FloatArray, FloatArray]:
    """Frequency components of a record: amplitudes (peak, unit of x) and frequencies (Hz).

    Lobes of the Hann-windowed power spectrum between its local minima (module docstring).
    """
    n = x.size
    window = np.hanning(n + 1)[:n]  # periodic Hann
    spec = np.fft.rfft((x - x.mean()) * window)
    power = np.abs(spec) ** 2 / (n * float(np.sum(window**2)))
    power[1:] *= 2.0  # single-sided
    if n % 2 == 0:
        power[-1] /= 2.0
    freq = np.fft.rfftfreq(n, 1.0 / sample_rate)
    if power.size < 3:  # noqa: PLR2004
        return np.sqrt(2.0 * power), freq
    # Lobe edges: bins not higher than both neighbours start a new lobe after them.
    inner = (power[1:-1] <= power[:-2]) & (power[1:-1] <= power[2:])
    minima = np.flatnonzero(inner) + 1
    starts = np.concatenate(([0], minima))
    energy = np.add.reduceat(power, starts)
    moment = np.add.reduceat(power * freq, starts)
    ok = energy > 0
    centre = np.where(ok, moment / np.where(ok, energy, 1.0), freq[starts])
    return np.sqrt(2.0 * energy), centre


def _combine(amplitudes: FloatArray, frequencies: FloatArray, direction: Direction) -> float:
    """``(sum_i (a_i[cm/s^2] B(f_i))^3)^(1/10)`` of lines (m/s^2 peak, Hz)."""
    a = np.asarray(amplitudes, dtype=np.float64) * _CM
    return float(np.sum((a * sperling_weight(frequencies, direction)) ** 3) ** _EXPONENT)


def sperling_lines(
    amplitudes: FloatArray, frequencies: FloatArray, direction: Direction = 'vertical'
) -> float:
    """Sperling index of spectral lines: amplitudes (m/s^2, peak) at frequencies (Hz), 0.5-40 Hz."""
    a = np.asarray(amplitudes, dtype=np.float64)
    f = np.asarray(frequencies, dtype=np.float64)
    keep = (f >= 0.5) & (f <= 40.0)  # noqa: PLR2004  # the band the weighting is meant for
    return _combine(a[keep], f[keep], direction)


@dataclass
class SperlingWindows:
    """Sperling index over consecutive windows of a stream, with bounded memory.

    Args:
        sample_rate: Sampling rate (Hz).
        window_s: Window length (s); each full window gives one value.
        direction: Weighting.
    """

    sample_rate: float
    window_s: float = 10.0
    direction: Direction = 'vertical'
    values: list[float] = field(default_factory=list)
    _buffer: list[FloatArray] = field(default_factory=list)
    _count: int = 0

    def push(self, samples: FloatArray) -> None:
        """Add samples (m/s^2); every completed window appends its index to ``values``."""
        size = round(self.window_s * self.sample_rate)
        data = np.asarray(samples, dtype=np.float64).ravel()
        while data.size:
            take = min(size - self._count, data.size)
            self._buffer.append(data[:take])
            self._count += take
            data = data[take:]
            if self._count == size:
                self.values.append(sperling(np.concatenate(self._buffer), self.sample_rate, self.direction))
                self._buffer, self._count = [], 0
