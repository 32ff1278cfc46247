"""Measured vs twin, per channel and speed band (ComparisonRow.msg).

Per (channel, speed band, analysis band) and source, the accumulator keeps the sum of the
amplitude spectra and of the mean squares of the windows (fixed size). Windows of the two
sources that end at the same time (``WindowResult.end_key``: same stamp to 0.1 ms) are paired; their Welch
segment FFTs add to the pooled auto- and cross-spectra, from which the magnitude-squared
coherence C = |sum Sxy|^2 / (sum Sxx sum Syy) is read at the measured dominant line.
Unpaired windows (the twin run on another clock) still give frequencies, amplitudes and
RMS; their coherence is NaN.

- dominant frequency: peak of the mean amplitude spectrum of the band (interpolated);
  the analysis band with the larger peak wins;
- amplitude ratio: the twin's (interpolated) peak of the mean amplitude spectrum within one
  line of the measured dominant line over the measured amplitude there;
- RMS ratio: twin RMS / measured RMS (root of the mean of the window mean squares).

Every row has a ``status``: ``ok``; ``unpaired`` (no time-aligned windows: frequencies,
amplitudes and RMS compared, coherence NaN); ``not_modelled``; ``too_few_windows`` (fewer than
``MIN_ROW_WINDOWS`` measured or twin windows in the band: a speed band crossed during a ramp,
or a standstill, says nothing about the twin); ``low_coherence`` (paired windows whose
coherence at the measured line is below ``MIN_COHERENCE``: the two dominant lines are not the
same vibration). The last two carry no comparison numbers (NaN ratios and differences), so
that they cannot be read as results.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import numpy.typing as npt

from railtwin.analysis.spectra import F64, dominant
from railtwin.analysis.window import WindowResult
from railtwin.records import PlainRecord

#: Band index of the windows without a speed (no odometry).
NO_SPEED_BAND = -1
#: Unpaired windows waiting for their partner, per location (bounded).
MAX_PENDING = 16
#: Fewest measured and twin windows for a row to compare anything.
MIN_ROW_WINDOWS = 3
#: Lowest coherence at the measured line for paired windows to count as the same vibration.
MIN_COHERENCE = 0.5

RowStatus = Literal['ok', 'unpaired', 'not_modelled', 'too_few_windows', 'low_coherence']


@dataclass(frozen=True)
class ComparisonRow(PlainRecord):
    """One channel in one speed band (ComparisonRow.msg, plus ``modelled``).

    Attributes:
        channel: Test-layout channel.
        location: Sensor location.
        axis: Vehicle axis.
        speed_low: Lower edge of the speed band (m/s); NaN for windows without odometry.
        speed_high: Upper edge (m/s); NaN without odometry.
        modelled: False when the twin does not model the channel (declared unavailable, or in
            no twin stream): nothing is compared.
        measured_dominant_frequency: Hz.
        twin_dominant_frequency: Hz.
        frequency_difference: Twin - measured (Hz).
        amplitude_ratio: Twin / measured at the measured dominant line (1).
        measured_rms: m/s^2.
        twin_rms: m/s^2.
        rms_ratio: Twin / measured (1).
        coherence: Magnitude-squared coherence at the measured dominant line (0..1); NaN
            without time-aligned windows.
        windows: Measured windows in the band.
        twin_windows: Twin windows in the band.
        status: What the row is worth (module docstring).
    """

    channel: int
    location: str
    axis: str
    speed_low: float
    speed_high: float
    modelled: bool
    measured_dominant_frequency: float
    twin_dominant_frequency: float
    frequency_difference: float
    amplitude_ratio: float
    measured_rms: float
    twin_rms: float
    rms_ratio: float
    coherence: float
    windows: int
    twin_windows: int
    status: RowStatus = 'ok'


@dataclass
class _Sums:
    """Accumulated spectra of one (source, channel, speed band, analysis band)."""

    freqs: F64
    amp: F64
    first: int
    mean_square: float = 0.0
    windows: int = 0


@dataclass
class _Cross:
    """Pooled segment spectra of paired windows of one (channel, speed band, analysis band)."""

    freqs: F64
    sxy: npt.NDArray[np.complex128]
    sxx: F64
    syy: F64
    pairs: int = 0


@dataclass
class _Channel:
    location: str
    axis: str
    unavailable_in_twin: bool = False
    sums: dict[tuple[str, int, str], _Sums] = field(default_factory=dict)
    cross: dict[tuple[int, str], _Cross] = field(default_factory=dict)


class Comparison:
    """Accumulates measured and twin windows; gives the comparison rows.

    Args:
        speed_band: Width of a speed band (m/s).
    """

    def __init__(self, speed_band: float) -> None:
        self.speed_band = speed_band
        self._channels: dict[int, _Channel] = {}
        self._pending: dict[tuple[str, str], OrderedDict[int, WindowResult]] = {}
        self.changed = False

    def clear(self) -> None:
        """Forget everything."""
        self._channels.clear()
        self._pending.clear()
        self.changed = True

    def mark_unavailable(self, location: str, channels: tuple[int, ...], axes: Mapping[int, str]) -> None:
        """Channels the twin stream declares it does not model."""
        for ch in channels:
            entry = self._channels.setdefault(ch, _Channel(location, axes.get(ch, '?')))
            if not entry.unavailable_in_twin:
                entry.unavailable_in_twin = True
                self.changed = True

    def add(self, source: str, location: str, res: WindowResult) -> None:
        """Add one analysed window of ``source`` (``measured`` or ``sim``)."""
        speed = res.speed.mean
        # Bands centred on multiples of the width (5, 10, 15 km/h ...), so that test speeds
        # at round values sit in the middle of a band, not on an edge; without odometry all
        # windows go to one band of unknown speed.
        band_index = math.floor(abs(speed) / self.speed_band + 0.5) if math.isfinite(speed) else NO_SPEED_BAND
        lines = slice(0, res.peak_lines.stop)
        for j, ch in enumerate(res.channels):
            if not res.valid[j]:
                continue
            entry = self._channels.setdefault(ch, _Channel(location, res.axes[j]))
            key = (source, band_index, res.band.name)
            sums = entry.sums.get(key)
            if sums is None:
                sums = entry.sums[key] = _Sums(
                    res.freqs[lines].copy(), np.zeros(lines.stop), res.peak_lines.start
                )
            sums.amp += res.amp[lines, j]
            sums.mean_square += float(res.rms[j]) ** 2
            sums.windows += 1
        self.changed = True
        self._pair(source, location, res, band_index)

    def _pair(self, source: str, location: str, res: WindowResult, band_index: int) -> None:
        other = 'sim' if source == 'measured' else 'measured'
        mine = self._pending.setdefault((source, location + '|' + res.band.name), OrderedDict())
        theirs = self._pending.setdefault((other, location + '|' + res.band.name), OrderedDict())
        key = res.end_key
        partner = theirs.pop(key, None)
        if partner is None:
            mine[key] = res
            while len(mine) > MAX_PENDING:
                mine.popitem(last=False)
            return
        meas, twin = (res, partner) if source == 'measured' else (partner, res)
        if meas.seg.shape[:2] != twin.seg.shape[:2]:
            return
        for j, ch in enumerate(meas.channels):
            if ch not in twin.channels:
                continue
            k = twin.channels.index(ch)
            if not (meas.valid[j] and twin.valid[k]):
                continue
            cross_key = (band_index, meas.band.name)
            entry = self._channels[ch]
            cross = entry.cross.get(cross_key)
            if cross is None:
                n = meas.seg_freqs.size
                cross = entry.cross[cross_key] = _Cross(
                    meas.seg_freqs.copy(), np.zeros(n, dtype=np.complex128), np.zeros(n), np.zeros(n)
                )
            x = meas.seg[:, :, j].astype(np.complex128)
            y = twin.seg[:, :, k].astype(np.complex128)
            cross.sxy += (x * np.conj(y)).sum(axis=0)
            cross.sxx += (np.abs(x) ** 2).sum(axis=0)
            cross.syy += (np.abs(y) ** 2).sum(axis=0)
            cross.pairs += 1

    def rows(self) -> list[ComparisonRow]:
        """Rows for every channel and speed band with measured windows, in channel order."""
        self.changed = False
        out: list[ComparisonRow] = []
        for ch in sorted(self._channels):
            entry = self._channels[ch]
            bands = sorted({b for (src, b, _) in entry.sums if src == 'measured'})
            out.extend(self._row(ch, entry, b) for b in bands)
        return out

    def mean_spectra(
        self, channel: int, speed_high: float, source: str = 'measured'
    ) -> dict[str, tuple[F64, F64]]:
        """Mean amplitude spectra of one channel in the speed band of a row, per analysis band.

        Args:
            channel: Test-layout channel.
            speed_high: ``speed_high`` of the row (m/s); NaN for the band without odometry.
            source: ``measured`` or ``sim``.

        Returns:
            Analysis band name -> (line frequencies from DC (Hz), mean amplitude (m/s^2)): the
            spectra the row's dominant frequency was read from.
        """
        entry = self._channels.get(channel)
        if entry is None:
            return {}
        band_index = (
            NO_SPEED_BAND if not math.isfinite(speed_high) else round(speed_high / self.speed_band - 0.5)
        )
        return {
            name: (sums.freqs, sums.amp / sums.windows)
            for (src, b, name), sums in entry.sums.items()
            if src == source and b == band_index and sums.windows
        }

    def _row(self, ch: int, entry: _Channel, band_index: int) -> ComparisonRow:
        if band_index == NO_SPEED_BAND:
            lo, hi = math.nan, math.nan
        else:
            lo, hi = max(0.0, (band_index - 0.5) * self.speed_band), (band_index + 0.5) * self.speed_band
        # Not modelled: declared unavailable by the twin, or never in any twin stream.
        modelled = not entry.unavailable_in_twin and any(src == 'sim' for (src, _, _) in entry.sums)
        meas = self._best(entry, 'measured', band_index)
        twin = self._best(entry, 'sim', band_index) if modelled else None
        m_f, m_a, m_rms, m_n, m_name = meas or (math.nan, math.nan, math.nan, 0, '')
        t_f, _, t_rms, t_n, _ = twin or (math.nan, math.nan, math.nan, 0, '')
        amp_ratio, coh = math.nan, math.nan
        if twin is not None and meas is not None:
            t_sums = entry.sums.get(('sim', band_index, m_name))
            if t_sums is not None and t_sums.windows:
                amp_ratio = self._amp_at(t_sums, m_f) / m_a if m_a > 0 else math.nan
            cross = entry.cross.get((band_index, m_name))
            if cross is not None and cross.pairs:
                k = int(np.argmin(np.abs(cross.freqs - m_f)))
                denom = cross.sxx[k] * cross.syy[k]
                coh = float(abs(cross.sxy[k]) ** 2 / denom) if denom > 0 else math.nan
        row = ComparisonRow(
            channel=ch,
            location=entry.location,
            axis=entry.axis,
            speed_low=lo,
            speed_high=hi,
            modelled=modelled,
            measured_dominant_frequency=m_f,
            twin_dominant_frequency=t_f,
            frequency_difference=t_f - m_f,
            amplitude_ratio=amp_ratio,
            measured_rms=m_rms,
            twin_rms=t_rms,
            rms_ratio=t_rms / m_rms if m_rms > 0 else math.nan,
            coherence=coh,
            windows=m_n,
            twin_windows=t_n,
        )
        return _judged(row)

    @staticmethod
    def _best(entry: _Channel, source: str, band_index: int) -> tuple[float, float, float, int, str] | None:
        """(dominant Hz, amplitude, RMS, windows, analysis band) of the band with the larger peak."""
        best = None
        rms, windows = math.nan, 0
        for (src, b, name), sums in entry.sums.items():
            if src != source or b != band_index or not sums.windows:
                continue
            mean = (sums.amp / sums.windows).astype(np.float32)
            df = float(sums.freqs[1] - sums.freqs[0])
            f, a = dominant(mean, df, slice(sums.first, mean.size))
            if best is None or a > best[1]:
                best = (f, a, name)
            if not windows or sums.windows > windows:  # RMS of the band with most windows
                rms, windows = math.sqrt(sums.mean_square / sums.windows), sums.windows
        if best is None:
            return None
        return best[0], best[1], rms, windows, best[2]

    @staticmethod
    def _amp_at(sums: _Sums, freq: float) -> float:
        """Interpolated peak amplitude of the mean spectrum within one line of ``freq``."""
        mean = (sums.amp / sums.windows).astype(np.float32)
        k = int(np.argmin(np.abs(sums.freqs - freq)))
        df = float(sums.freqs[1] - sums.freqs[0])
        return dominant(mean, df, slice(max(1, k - 1), min(mean.size, k + 2)))[1]


def _judged(row: ComparisonRow) -> ComparisonRow:
    """The row with its status; rows that compare nothing lose their comparison numbers."""
    if not row.modelled:
        return replace(row, status='not_modelled')
    status: RowStatus
    if min(row.windows, row.twin_windows) < MIN_ROW_WINDOWS:
        status = 'too_few_windows'
    elif math.isnan(row.coherence):
        return replace(row, status='unpaired')
    elif row.coherence < MIN_COHERENCE:
        status = 'low_coherence'
    else:
        return row
    nan = math.nan
    return replace(row, status=status, frequency_difference=nan, amplitude_ratio=nan, rms_ratio=nan)
