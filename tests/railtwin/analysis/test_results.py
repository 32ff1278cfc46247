"""The results tables: one model, measured before twin, agreement judged both ways, rounded cells."""

from __future__ import annotations

import math
from dataclasses import replace

from railtwin.analysis.compare import ComparisonRow
from railtwin.analysis.results import (
    AGREE_AMPLITUDE,
    agreement,
    comparison_table,
    psd_peak_table,
    quality_table,
    speed_band_label,
)


def _row(f_m: float, f_t: float, ratio: float, *, modelled: bool = True, channel: int = 33) -> ComparisonRow:
    return ComparisonRow(
        channel=channel, location='floor/mid', axis='z', speed_low=10 / 3.6, speed_high=15 / 3.6,
        modelled=modelled, measured_dominant_frequency=f_m, twin_dominant_frequency=f_t,
        frequency_difference=f_t - f_m, amplitude_ratio=ratio, measured_rms=1.0, twin_rms=ratio,
        rms_ratio=ratio, coherence=0.912345, windows=12, twin_windows=12,
    )  # fmt: skip


def test_agreement_is_judged_on_frequency_and_amplitude_both_ways() -> None:
    assert agreement(_row(3.48, 3.50, 1.0)) == 'agrees'
    assert agreement(_row(3.48, 3.98, 1.0)) == 'frequency off'
    assert agreement(_row(3.48, 3.48, AGREE_AMPLITUDE * 1.5)) == 'amplitude off'
    assert agreement(_row(3.48, 3.48, 1 / (AGREE_AMPLITUDE * 1.5))) == 'amplitude off'  # too small too
    assert agreement(_row(3.48, 4.5, 0.1)) == 'both off'
    assert agreement(_row(3.48, math.nan, math.nan)) == '-'
    assert agreement(replace(_row(3.48, 3.48, 1.0), speed_low=0.0)) == 'standstill'
    assert agreement(replace(_row(3.48, 3.48, 1.0), windows=2)) == 'few windows'


def test_comparison_table_puts_measured_before_twin_and_rounds() -> None:
    table = comparison_table([_row(3.4812, 3.9790, 3.8), _row(2.0, 2.0, 1.0, modelled=False, channel=31)])
    keys = [c.key for c in table.columns]
    assert keys.index('measured_dominant_frequency') < keys.index('twin_dominant_frequency')
    (cells,) = table.text_rows()  # the unmodelled channel is not a row ...
    assert 'channels 31' in table.note  # ... but named
    assert cells[keys.index('speed_band_kmh')] == '10-15'
    assert cells[keys.index('measured_dominant_frequency')] == '3.48'
    assert cells[keys.index('coherence')] == '0.91'
    assert cells[-1] == 'both off'
    assert table.rows[0].tone == 'bad'
    (record,) = table.records()
    assert record['measured_dominant_frequency'] == 3.4812  # JSON keeps the raw value


def test_band_labels_and_quality_rows_are_for_people() -> None:
    assert speed_band_label(10 / 3.6, 15 / 3.6) == '10-15'
    assert speed_band_label(math.nan, math.nan) == 'no odometry'
    table = quality_table(
        {'/measured/floor/mid': {'blocks': 10, 'gaps': 2, 'lost_samples': 400}, '/sim/x': {}}
    )
    assert table.text_rows() == [['/measured/floor/mid', 'gaps 2, lost samples 400'], ['/sim/x', 'clean']]


def test_psd_peak_table_puts_measured_beside_twin_and_names_a_missing_peak() -> None:
    peaks: list[dict[str, object]] = [
        {'source': 'measured', 'location': 'bogie1/frame', 'axis': 'z', 'frequency': 3.7012,
         'bandwidth': 0.1432, 'amplitude': 0.1812, 'psd': 1.0, 'resolution': 0.061, 'segments': 50},
        {'source': 'sim', 'location': 'bogie1/frame', 'axis': 'z', 'frequency': 4.4003,
         'bandwidth': None, 'amplitude': 0.21, 'psd': 1.0, 'resolution': 0.061, 'segments': 50},
        {'source': 'sim', 'location': 'floor/mid', 'axis': 'z', 'error': 'PSD: no lines in 0.5-15 Hz'},
    ]  # fmt: skip
    table = psd_peak_table(peaks, (0.5, 15.0))
    rows = {r[0]: dict(zip(table.headers, r, strict=True)) for r in table.text_rows()}
    bogie = rows['bogie1/frame']
    assert (bogie['measured f (Hz)'], bogie['twin f (Hz)'], bogie['twin - measured (Hz)']) == (
        '3.70',
        '4.40',
        '0.70',
    )
    assert (bogie['measured bandwidth (Hz)'], bogie['twin bandwidth (Hz)']) == ('0.143', '-')  # did not close
    assert rows['floor/mid']['measured f (Hz)'] == '-'
    assert rows['floor/mid']['note'] == 'twin: PSD: no lines in 0.5-15 Hz'
    assert [r.tone for r in table.rows] == ['', 'bad']
    assert '0.5-15 Hz' in table.note
