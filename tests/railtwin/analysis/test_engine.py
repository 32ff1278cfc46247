"""The engine API on synthetic streams: spectra, speed views, quality flags and status."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from railtwin.analysis.config import AnalysisConfig, AnalysisConfigError, BandConfig
from railtwin.analysis.engine import Analyzer
from railtwin.blocks import AccelBlock
from railtwin.errors import RailtwinError
from railtwin.odometry import OdomSample
from railtwin.units import kmh_to_mps

from tests.railtwin.analysis.synth import FS, T0, LineSpec, drive, ramp, run

R = 0.263
CIRC = 2 * math.pi * R
FLOOR = {'floor/mid': 1.0}


def _block(first: int, samples: np.ndarray, location: str = 'floor/mid') -> AccelBlock:
    return AccelBlock.in_stream(T0, FS, first, location, ((31, 32, 33), ('x', 'y', 'z')), samples=samples)


def _noise_blocks(seconds: float, start: int = 0, seed: int = 0) -> list[AccelBlock]:
    rng = np.random.default_rng(seed)
    return [
        _block(i, 0.05 * rng.standard_normal((200, 3)))
        for i in range(start, start + round(seconds * FS), 200)
    ]


def test_spectra_carry_dominant_frequency_wavelength_and_order() -> None:
    an = Analyzer(rolling_radius=R)
    # Constant 18 km/h: the order-1 line is at 5 / 1.652 = 3.026 Hz (synthetic).
    events = run(
        10.0, ramp(18, 18, 1.0), [LineSpec(0.3, wavelength=CIRC, locations=FLOOR)], locations=('floor/mid',)
    )
    for ev in events:
        if ev.odom is not None:
            an.feed_odom('measured', ev.odom)
        elif ev.block is not None:
            an.feed_block('measured', ev.block)
    out = an.poll()
    spectra = [s for s in out.spectra if s.channel == 33 and s.band == 'low']
    assert len(spectra) == 1  # only the newest window of each channel and band is published
    s = spectra[0]
    v = kmh_to_mps(18)
    assert s.speed == pytest.approx(v, rel=1e-6)
    assert s.dominant_frequency == pytest.approx(v / CIRC, rel=0.01)
    assert s.wavelength == pytest.approx(CIRC, rel=0.01)
    assert s.order == pytest.approx(1.0, rel=0.01)
    assert not s.decimated  # 0-20 Hz at 0.25 Hz: fewer lines than a viewer takes
    assert s.window_length == 4.0
    assert s.frequency_resolution == pytest.approx(0.25)
    assert s.rms == pytest.approx(math.sqrt(0.3**2 / 2 + 0.05**2), rel=0.05)
    psd_line = float(s.psd[int(np.argmin(np.abs(s.frequencies - s.dominant_frequency)))])
    assert psd_line > 100 * float(np.median(s.psd))


def test_full_spectra_on_request_and_decimated_by_default() -> None:
    cfg = AnalysisConfig(viewer_lines=32)
    an = Analyzer(cfg)
    for b in _noise_blocks(5.0):
        an.feed_block('measured', b)
    dec = [s for s in an.poll().spectra if s.band == 'low']
    assert dec
    assert all(s.decimated and s.frequencies.size <= 33 for s in dec)
    for b in _noise_blocks(1.0, start=10000):
        an.feed_block('measured', b)
    full = [s for s in an.poll(full_spectra=True).spectra if s.band == 'low']
    assert full
    assert all(not s.decimated and s.frequencies.size > 32 for s in full)


def _published(an: Analyzer, blocks: list[AccelBlock]) -> dict[int, set[int]]:
    """Feed blocks one by one, polling after each: low-band channels published per window end.

    Keyed by the index of the window's last sample (from its stamp).
    """
    out: dict[int, set[int]] = {}
    for b in blocks:
        an.feed_block('measured', b)
        for s in an.poll().spectra:
            if s.band == 'low':
                out.setdefault(round((s.stamp_ns - T0) * FS / 1e9), set()).add(s.channel)
    return out


def test_nan_channel_is_skipped_and_flagged_while_the_others_go_on() -> None:
    an = Analyzer()
    blocks = _noise_blocks(6.0)
    bad = blocks[5].samples.copy()
    bad[3, 2] = np.nan  # channel 33 only, sample 1003
    blocks[5] = replace(blocks[5], samples=bad)
    published = _published(an, blocks)
    # Low band: 8000-sample windows every 2000 samples, ending at 8000, 10000 and 12000 (hand
    # count for 12000 samples). Only the first holds sample 1003: channel 33 is left out of it
    # alone, and comes back in the next window.
    assert published == {7999: {31, 32}, 9999: {31, 32, 33}, 11999: {31, 32, 33}}
    q = an.quality()['/measured/floor/mid']
    assert q['nonfinite_samples'] == 1
    assert q['skipped_windows'] == 1  # one channel window
    assert an.poll().location_status['/measured/floor/mid'].level == 'WARN'


def test_all_channels_bad_is_error_and_silence_is_stale() -> None:
    an = Analyzer()
    blocks = _noise_blocks(5.0)
    blocks[-1] = replace(blocks[-1], samples=np.full((200, 3), np.inf, dtype=np.float32))
    for b in blocks:
        an.feed_block('measured', b)
    out = an.poll()
    assert out.location_status['/measured/floor/mid'].level == 'ERROR'
    assert out.location_status['/measured/bogie1/axle1'].level == 'STALE'  # never seen
    later = an.poll(T0 + 60 * 10**9)
    assert later.location_status['/measured/floor/mid'].level == 'STALE'


def test_a_stream_status_says_where_its_data_begins_and_what_was_lost() -> None:
    # A late joiner: the stream's first block is sample 4000 (2 s after T0), then one block of
    # 200 samples is lost. The values are what a restarted node's first window is measured from.
    an = Analyzer()
    blocks = _noise_blocks(6.0, start=4000)
    del blocks[10]
    for b in blocks:
        an.feed_block('measured', b)
    values = an.poll().location_status['/measured/floor/mid'].values
    assert values['first_sample_stamp_ns'] == T0 + 2 * 10**9
    assert values['last_block_stamp_ns'] == blocks[-1].stamp_ns
    assert values['blocks'] == len(blocks) == 59
    assert values['gaps'] == 1
    assert values['lost_samples'] == 200
    assert values['sample_rate_hz'] == FS


def test_a_lost_block_skips_the_windows_spanning_it() -> None:
    an = Analyzer()
    blocks = _noise_blocks(12.0)
    del blocks[30]  # samples 6000..6200 lost
    published = _published(an, blocks)
    # Low band: 8000-sample windows ending on multiples of 2000. Those ending at 8000..14000
    # hold part of 6000..6200 (4 windows, hand count); the first clean one ends at 16000.
    assert sorted(published) == [15999, 17999, 19999, 21999, 23999]
    assert all(chans == {31, 32, 33} for chans in published.values())
    q = an.quality()['/measured/floor/mid']
    assert q['gaps'] == 1
    assert q['lost_samples'] == 200
    assert q['gap_windows'] == 4
    assert an.poll().location_status['/measured/floor/mid'].level == 'WARN'


def test_speed_frequency_map_follows_the_order_line() -> None:
    an = Analyzer(rolling_radius=R)
    line = LineSpec(0.3, wavelength=CIRC, locations=FLOOR)
    drive(an, run(60.0, ramp(10, 30, 60.0), [line], locations=('floor/mid',)))
    smap = an.views.speed_map('measured', 'floor/mid')
    assert smap is not None
    mean = smap.mean()
    speeds = (smap.speed_edges[:-1] + smap.speed_edges[1:]) / 2
    f_centres = (smap.freq_edges[:-1] + smap.freq_edges[1:]) / 2
    low = f_centres <= 20.0
    rows = [i for i in range(mean.shape[0]) if np.isfinite(mean[i, low]).sum() > 10 and speeds[i] > 3.2]
    assert len(rows) >= 5
    for i in rows:
        f_peak = f_centres[low][int(np.nanargmax(mean[i, low]))]
        assert abs(f_peak - speeds[i] / CIRC) <= 0.35  # within the speed bin's spread + a map bin


def test_unknown_source_and_bad_options_are_one_line_errors() -> None:
    an = Analyzer()
    with pytest.raises(RailtwinError, match='unknown stream source'):
        an.feed_block('replay', _noise_blocks(0.1)[0])
    with pytest.raises(RailtwinError, match='rolling radius'):
        Analyzer(rolling_radius=-1.0)
    with pytest.raises(AnalysisConfigError, match='segment_s'):
        Analyzer(AnalysisConfig(bands=(BandConfig('b', 1.0, 20.0, window_s=4.0, segment_s=8.0),)))
    with pytest.raises(RailtwinError, match='sample rate'):
        an.feed_block('measured', replace(_noise_blocks(0.1)[0], sample_rate=0.0))


def test_unknown_location_is_counted_not_fatal() -> None:
    an = Analyzer()
    an.feed_block('measured', replace(_noise_blocks(0.1)[0], location='roof'))
    assert an.unknown_location_blocks == 1


def test_state_summary_is_plain_json_and_reset_forgets() -> None:
    an = Analyzer(rolling_radius=R)
    for b in _noise_blocks(5.0):
        an.feed_block('measured', b)
    an.feed_odom('measured', OdomSample(T0, 0.0, 5.0))
    text = json.dumps(an.state_summary(), allow_nan=True)
    assert '/measured/floor/mid' in text
    an.reset()
    assert an.state_summary()['streams'] == {}
    assert an.resets == 1


def test_detectors_go_stale_without_data() -> None:
    an = Analyzer(rolling_radius=R)
    for b in _noise_blocks(5.0):
        an.feed_block('measured', b)
    now = an.poll().detector_status
    assert now['measured/wheel_eccentricity'].level == 'STALE'  # no odometry
    assert now['measured/fixed_band'].level == 'OK'
    later = an.poll(T0 + 60 * 10**9).detector_status
    assert later['measured/fixed_band'].level == 'STALE'
    assert 'no data' in later['measured/fixed_band'].message


def test_comparison_table_is_rebuilt_every_compare_interval_or_on_request() -> None:
    an = Analyzer()
    tables = 0
    for i, b in enumerate(_noise_blocks(16.0)):
        an.feed_odom('measured', OdomSample(b.stamp_ns, 0.0, 5.0))
        an.feed_block('measured', b)
        an.feed_block('sim', replace(b, samples=(0.5 * b.samples).astype(np.float32)))
        if i % 10 == 9:  # every second of data
            tables += bool(an.poll().comparison)
    # first windows at 4 s, then every 5 s of data: 4, 9, 14 s
    assert tables == 3
    assert an.poll().comparison == ()  # nothing changed since
    for b in _noise_blocks(1.0, start=32000):
        an.feed_block('measured', b)
    assert an.poll().comparison == ()  # changed, but not yet due
    rows = an.poll(force_comparison=True).comparison
    assert rows
    assert {r.channel for r in rows} == {31, 32, 33}


def _two_source_run(an: Analyzer) -> tuple[list[object], list[tuple[str, int, str, float, float]]]:
    """Feed a SYNTHETIC measured and twin run; the findings and the spectra of every poll."""
    line = [LineSpec(0.3, wavelength=CIRC, locations={'floor/mid': 1.0, 'bogie1/axle1': 2.0})]
    measured = list(run(12.0, ramp(10, 25, 12.0), line, seed=1))
    twin = list(run(12.0, ramp(10, 25, 12.0), line, seed=2, source='sim', odometry=False))
    findings: list[object] = []
    spectra: list[tuple[str, int, str, float, float]] = []
    next_poll = T0 + round(0.5e9)
    for ev_m, ev_s in zip(measured, twin, strict=False):
        for ev in (ev_m, ev_s):
            if ev.odom is not None:
                an.feed_odom(ev.source, ev.odom)
            elif ev.block is not None:
                an.feed_block(ev.source, ev.block)
                if ev.block.stamp_ns >= next_poll:
                    out = an.poll(ev.block.stamp_ns)
                    findings.extend(f.as_dict() for f in out.findings)
                    spectra.extend(
                        (s.source, s.channel, s.band, s.dominant_frequency, s.speed) for s in out.spectra
                    )
                    next_poll += round(0.5e9)
    return findings, spectra


def test_windows_queued_until_the_poll_give_what_windows_analysed_at_once_give(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from railtwin.analysis import engine  # noqa: PLC0415  # its queue bound is patched

    queued = Analyzer(rolling_radius=R)
    got = _two_source_run(queued)
    monkeypatch.setattr(engine, 'MAX_QUEUED_SAMPLES', 20000)  # a few low-band windows at most
    assert _two_source_run(Analyzer(rolling_radius=R)) == got
    monkeypatch.setattr(engine, 'MAX_QUEUED', 1)  # every window analysed as soon as it is cut
    at_once = Analyzer(rolling_radius=R)
    want = _two_source_run(at_once)
    assert got == want
    assert [r.as_dict() for r in queued.comparison.rows()] == [r.as_dict() for r in at_once.comparison.rows()]
    assert queued.quality() == at_once.quality()
    # and the spectra found the line: order 1 of 0.263 m at the window's mean speed
    last = [s for s in got[1] if s[0] == 'measured' and s[1] == 33 and s[2] == 'low'][-1]
    assert last[3] == pytest.approx(last[4] / CIRC, rel=0.02)


def test_views_read_between_polls_hold_every_window_fed() -> None:
    an = Analyzer(rolling_radius=R)
    for ev in run(
        8.0, ramp(18, 18, 1.0), [LineSpec(0.3, wavelength=CIRC, locations=FLOOR)], locations=('floor/mid',)
    ):
        if ev.odom is not None:
            an.feed_odom('measured', ev.odom)
        elif ev.block is not None:
            an.feed_block('measured', ev.block)
    mean = an.views.mean_spectrum('measured', 'floor/mid', 'low')  # no poll: the queue is analysed
    assert mean is not None
    freqs, amp, _ = mean
    assert freqs[int(np.argmax(amp[:, 2]))] == pytest.approx(kmh_to_mps(18) / CIRC, abs=0.25)
