"""The analysis at any sampling rate, 30 Hz to 51.2 kHz (SYNTHETIC tones with known frequencies).

Buffers and windows follow each stream's own rate; a band edge a stream cannot carry is
lowered (or the band dropped) for that stream with one note, never an error; the P2 band
runs only at the axle boxes.
"""

from __future__ import annotations

import numpy as np
import pytest
from railtwin.analysis.config import PASSBAND_FRACTION, BandConfig
from railtwin.analysis.engine import Analyzer
from railtwin.blocks import AccelBlock

T0 = 1_700_000_000_000_000_000
CHANNELS = {'floor/mid': (31, 32, 33), 'bogie1/axle1': (1, 2, 3)}


def _feed(an: Analyzer, location: str, fs: float, seconds: float, f: float, *, block_s: float = 0.1) -> None:
    rng = np.random.default_rng(1)
    n_block = max(1, round(block_s * fs))
    total = round(seconds * fs)
    for first in range(0, total, n_block):
        k = np.arange(first, min(total, first + n_block))
        tone = np.sin(2 * np.pi * f * k / fs)
        x = np.column_stack([tone, 0.5 * tone, 0.2 * tone]) + 0.01 * rng.standard_normal((k.size, 3))
        an.feed_block(
            'measured',
            AccelBlock(
                stamp_ns=T0 + round(first * 1e9 / fs),
                location=location,
                sample_rate=fs,
                first_sample_index=first,
                channels=CHANNELS[location],
                axes=('x', 'y', 'z'),
                samples=x.astype(np.float32),
            ),
        )


@pytest.mark.parametrize('fs', [100.0, 1000.0, 2560.0, 12_000.0, 51_200.0])
def test_a_low_band_tone_at_any_rate(fs: float) -> None:
    an = Analyzer()
    _feed(an, 'floor/mid', fs, 6.0, 7.3)
    spectra = [s for s in an.poll().spectra if s.channel == 31]
    assert [s.band for s in spectra] == ['low']  # no P2 band on the car floor
    assert spectra[0].dominant_frequency == pytest.approx(7.3, rel=0.002)
    assert an.notes == []  # 0.5-20 Hz fits every rate from 100 Hz on


@pytest.mark.parametrize('fs', [2560.0, 51_200.0])
def test_the_p2_band_at_an_axle_box(fs: float) -> None:
    an = Analyzer()
    _feed(an, 'bogie1/axle1', fs, 2.5, 41.7)
    high = [s for s in an.poll().spectra if s.channel == 1 and s.band == 'high']
    assert high
    assert high[0].dominant_frequency == pytest.approx(41.7, rel=0.002)


def test_a_slow_imu_stream_keeps_what_it_can_carry() -> None:
    an = Analyzer()
    _feed(an, 'floor/mid', 30.0, 6.0, 7.3, block_s=1.0)
    _feed(an, 'bogie1/axle1', 30.0, 6.0, 7.3, block_s=1.0)
    spectra = [s for s in an.poll().spectra if s.channel in {1, 31}]
    assert {(s.channel, s.band) for s in spectra} == {(1, 'low'), (31, 'low')}
    for s in spectra:
        assert s.dominant_frequency == pytest.approx(7.3, rel=0.002)
        assert s.frequencies[-1] <= PASSBAND_FRACTION * 30.0 + 2 * s.frequency_resolution
    # one note per stream and band, none repeated although every block was checked
    usable = '13.5 Hz, 0.45 x the 30 Hz sampling rate'
    assert an.notes == [
        f"/measured/floor/mid: band 'low' (0.5-20 Hz): upper edge lowered to {usable}",
        f"/measured/bogie1/axle1: band 'low' (0.5-20 Hz): upper edge lowered to {usable}",
        f"/measured/bogie1/axle1: band 'high' (20-100 Hz) dropped: the stream carries up to {usable}",
        '/measured/bogie1/axle1: not searched for impulses below 200 Hz',
    ]


def test_the_buffer_follows_the_stream_rate() -> None:
    an = Analyzer()
    _feed(an, 'floor/mid', 51_200.0, 0.2, 7.3)
    (st,) = an._streams.values()  # the buffer size is the point here
    assert st.stream.capacity == round((4.0 + 1.0) * 51_200.0)


def test_band_fit_rules() -> None:
    band = BandConfig('b', 20.0, 100.0, window_s=1.0, segment_s=0.5)
    assert band.fit(2000.0) == (band, None)
    lowered, note = band.fit(200.0)
    assert lowered is not None
    assert lowered.f_high == pytest.approx(90.0)
    assert note is not None
    assert 'lowered' in note
    assert band.fit(50.0)[0] is None  # 22.5 Hz < 1.25 x 20 Hz: too little left
