"""The impulse detector on SYNTHETIC signals: vibration plus half-sine blows of known times."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace

import numpy as np
import pytest
from railtwin.analysis.config import ImpulseConfig
from railtwin.analysis.engine import Analyzer
from railtwin.analysis.impulses import ImpulseEvent, ImpulseLog, ImpulseWatch
from railtwin.analysis.speed import SpeedTrack
from railtwin.blocks import NS_PER_S, AccelBlock
from railtwin.errors import RailtwinError
from railtwin.odometry import OdomSample

FS = 2000.0
BLOCK = 200
CHANNELS = (7, 8, 9)
AXES = ('x', 'y', 'z')


def _vibration(duration_s: float, seed: int = 0) -> np.ndarray:
    """SYNTHETIC: Gaussian noise (0.5 m/s^2 RMS) plus a 12 Hz line (1.5 m/s^2) on three axes."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(duration_s * FS)) / FS
    x = rng.normal(0.0, 0.5, (t.size, 3)) + 1.5 * np.sin(2 * np.pi * 12.0 * t)[:, None]
    x[:, 2] += 9.81  # the z channel carries gravity: the high-pass must remove it
    return x


def _blow(x: np.ndarray, at_s: float, column: int, amplitude: float, width_s: float = 0.005) -> None:
    """Add a half-sine pulse (SYNTHETIC) starting at at_s."""
    n = round(width_s * FS)
    i = round(at_s * FS)
    x[i : i + n, column] += amplitude * np.sin(np.pi * np.arange(n) / n)


def _blocks(x: np.ndarray, start_index: int = 0, stamp0_ns: int = 0) -> list[AccelBlock]:
    return [
        AccelBlock(
            stamp0_ns + round(a * 1e9 / FS),
            'bogie1/frame',
            FS,
            start_index + a,
            CHANNELS,
            AXES,  # type: ignore[arg-type]  # literal axes
            x[a : a + BLOCK].astype(np.float32),
        )
        for a in range(0, x.shape[0], BLOCK)
    ]


def _run(x: np.ndarray, config: ImpulseConfig | None = None) -> list[ImpulseEvent]:
    watch = ImpulseWatch('measured', 'bogie1/frame', config)
    events = [e for b in _blocks(x) for e in watch.push(b)]
    return events + watch.finish()


def test_every_blow_is_found_once_at_its_time_and_axis() -> None:
    x = _vibration(30.0)
    blows = [(5.0, 1, 15.0), (12.299, 1, -12.0), (20.0, 2, 20.0)]  # the second straddles two blocks
    for at, column, amplitude in blows:
        _blow(x, at, column, amplitude)
    events = _run(x)
    assert len(events) == len(blows)
    for ev, (at, column, amplitude) in zip(events, blows, strict=True):
        assert ev.axis == AXES[column]
        assert ev.channel == CHANNELS[column]
        assert abs(ev.stamp_ns / 1e9 - (at + 0.0025)) < 0.003  # the pulse's crest, within 3 ms
        assert math.copysign(1.0, ev.peak) == math.copysign(1.0, amplitude)
        assert ev.crest > 6.0
        assert ev.duration_s < 0.01
        assert math.isnan(ev.distance_m)
    assert 'lateral' in events[0].kind
    assert 'vertical' in events[2].kind


def test_stationary_vibration_and_a_curve_entry_raise_nothing() -> None:
    x = _vibration(60.0, seed=3)
    # A curve entry: the lateral acceleration ramps to 1 m/s^2 over 1 s and stays (quasi-static).
    t = np.arange(x.shape[0]) / FS
    x[:, 1] += np.clip(t - 20.0, 0.0, 1.0)
    assert _run(x) == []


def test_nothing_is_detected_while_the_background_is_learnt() -> None:
    x = _vibration(10.0)
    _blow(x, 1.0, 1, 30.0)  # inside the first background_s (2 s)
    _blow(x, 6.0, 1, 30.0)
    events = _run(x)
    assert [round(e.stamp_ns / 1e9) for e in events] == [6]


def test_blows_closer_than_merge_s_are_one_event_at_the_largest_crest() -> None:
    x = _vibration(10.0)
    _blow(x, 5.0, 1, 12.0)
    _blow(x, 5.02, 2, 25.0)
    events = _run(x)
    assert len(events) == 1
    assert events[0].axis == 'z'
    assert events[0].duration_s == pytest.approx(0.02 + 0.0045, abs=0.002)


def test_a_blow_does_not_raise_its_own_threshold() -> None:
    """A run of blows 0.2 s apart (a wheel flat at speed): each one is found, none hides the next."""
    x = _vibration(20.0)
    times = np.arange(5.0, 15.0, 0.2)
    for at in times:
        _blow(x, float(at), 2, 15.0)
    assert len(_run(x)) == times.size


def test_a_gap_restarts_the_warm_up_and_reports_the_open_event() -> None:
    x = _vibration(10.0)
    _blow(x, 9.98, 1, 20.0)  # open when the stream breaks off
    after = _vibration(10.0, seed=1)
    _blow(after, 1.0, 1, 20.0)  # within the new warm-up: not detected
    _blow(after, 5.0, 1, 20.0)
    watch = ImpulseWatch('sim', 'bogie1/frame')
    events = [e for b in _blocks(x) for e in watch.push(b)]
    assert events == []  # still open: merge_s has not passed
    later = _blocks(after, start_index=x.shape[0] + 4000, stamp0_ns=12_000_000_000)
    events += [e for b in later for e in watch.push(b)]
    events += watch.finish()
    assert [round(e.stamp_ns / 1e9, 2) for e in events] == [9.98, 17.0]
    assert {e.source for e in events} == {'sim'}


def test_a_non_finite_sample_is_no_blow() -> None:
    x = _vibration(10.0)
    x[12000, 1] = np.nan
    x[13000, 2] = np.inf
    assert _run(x) == []


def test_thresholds_are_checked() -> None:
    with pytest.raises(RailtwinError, match='crest, merge_s'):
        ImpulseConfig(crest=0.0, merge_s=math.nan).check()
    with pytest.raises(RailtwinError, match='max_events'):
        ImpulseWatch('measured', 'bogie1/frame', ImpulseConfig(max_events=0))


def test_the_sentence_names_place_time_and_size() -> None:
    ev = ImpulseEvent('measured', 'bogie1/frame', 8, 'y', 5_002_500_000, 14.6, 21.0, 0.004, 123.4, 5.0)
    text = ev.sentence()
    assert 'guide or stable wheel' in text
    assert 'bogie1/frame' in text
    assert '123.4 m, 18.0 km/h' in text
    assert 't=5.003 s' in text


# -- where the vehicle was, and the engine's grouping of the locations ----------------------------


def test_speed_track_locates_an_instant_between_and_beyond_its_samples() -> None:
    track = SpeedTrack()
    for k in range(11):  # 0..10 s at 5 m/s, one sample a second
        track.feed(OdomSample(k * NS_PER_S, 100.0 + 5.0 * k, 5.0))
    assert track.at(2_500_000_000) == pytest.approx((112.5, 5.0))
    assert track.at(10_400_000_000) == pytest.approx((152.0, 5.0))  # runs on at the last speed
    assert all(math.isnan(v) for v in track.at(12 * NS_PER_S))  # 2 s beyond: unknown
    assert all(math.isnan(v) for v in SpeedTrack().at(0))


def _car(duration_s: float, blows: list[float]) -> Iterator[tuple[float, AccelBlock]]:
    """SYNTHETIC blocks of two bogie locations and one floor location; each blow is felt at both
    bogie locations (the second a millisecond later and weaker) and at the floor."""
    places = {
        'bogie1/frame': ((7, 8, 9), 1.0, 0.0),
        'bogie1/axle1': ((1, 2, 3), 0.5, 0.001),
        'floor/mid': ((31, 32, 33), 1.0, 0.0),
    }
    series = {}
    for k, (location, (channels, gain, delay)) in enumerate(places.items()):
        x = _vibration(duration_s, seed=k)
        for at in blows:
            _blow(x, at + delay, 2, 30.0 * gain)
        series[location] = (channels, x)
    for a in range(0, round(duration_s * FS), BLOCK):
        for location, (channels, x) in series.items():
            yield (
                a / FS,
                AccelBlock(
                    round(a * 1e9 / FS),
                    location,
                    FS,
                    a,
                    channels,
                    AXES,  # type: ignore[arg-type]  # literal axes
                    x[a : a + BLOCK].astype(np.float32),
                ),
            )


def test_the_engine_reports_each_blow_once_with_every_bogie_location_and_its_distance() -> None:
    an = Analyzer()
    got: list[ImpulseEvent] = []
    next_odom = 0.0
    for t, block in _car(20.0, [6.0, 13.0]):
        while next_odom <= t + 0.1:  # odometry a little ahead of the blocks, as over DDS
            an.feed_odom('measured', OdomSample(round(next_odom * NS_PER_S), 50.0 + 10.0 * next_odom, 10.0))
            next_odom += 0.02
        an.feed_block('measured', block)
        if block.location == 'floor/mid' and round(t * FS) % 2000 == 0:
            got += an.poll().impulses
    got += an.poll(final=True).impulses
    assert [round(e.stamp_ns / 1e9) for e in got] == [6, 13]
    for e in got:
        assert e.location == 'bogie1/frame'  # where it stood out most
        assert e.seen_at == ('bogie1/frame', 'bogie1/axle1')  # the floor is not searched
        assert e.distance_m == pytest.approx(50.0 + 10.0 * e.stamp_ns / 1e9, abs=0.01)
        assert e.speed_mps == pytest.approx(10.0)
    assert an.impulses['measured'].count == 2
    assert an.impulses['measured'].by_location == {'bogie1/frame': 2}
    assert an.impulses['sim'].count == 0


def test_a_blow_is_held_until_every_location_has_passed_it() -> None:
    log = ImpulseLog(ImpulseConfig(), hold_s=0.5)
    track = SpeedTrack()
    first = ImpulseEvent('sim', 'bogie1/frame', 5, 'y', 5 * NS_PER_S, 10.0, 8.0, 0.003)
    late = replace(first, location='bogie2/frame', channel=14, stamp_ns=5 * NS_PER_S + 2_000_000, crest=12.0)
    log.add([first])
    assert log.take(5 * NS_PER_S + 100_000_000, track) == []  # the other locations may still report it
    log.add([late])
    (blow,) = log.take(6 * NS_PER_S, track)
    assert blow.location == 'bogie2/frame'  # the larger crest
    assert blow.seen_at == ('bogie2/frame', 'bogie1/frame')
    assert log.take(7 * NS_PER_S, track) == []


def test_the_largest_blows_are_kept_and_every_one_counted() -> None:
    log = ImpulseLog(ImpulseConfig(max_events=3), hold_s=0.0)
    track = SpeedTrack()
    crests = [7.0, 30.0, 9.0, 12.0, 8.0, 20.0]
    log.add(
        [
            ImpulseEvent('sim', 'bogie1/frame', 5, 'z', k * NS_PER_S, 10.0, c, 0.003)
            for k, c in enumerate(crests)
        ]
    )
    assert len(log.take(None, track)) == len(crests)
    assert log.count == len(crests)
    assert [e.crest for e in log.largest] == [30.0, 12.0, 20.0]  # the three largest, in time order
    assert log.summary() == {'count': 6, 'by_location': {'bogie1/frame': 6}, 'by_axis': {'z': 6}}


def test_a_jump_back_reports_what_was_held_before_the_odometry_is_forgotten() -> None:
    an = Analyzer()
    for t, block in _car(8.0, [6.0]):
        an.feed_odom('sim', OdomSample(round(t * NS_PER_S), 10.0 * t, 10.0))
        an.feed_block('sim', block)
    # A loop of the replay: the stamps start again; the blow at 6 s is still held.
    an.feed_odom('sim', OdomSample(0, 0.0, 10.0))
    (blow,) = an.poll().impulses
    assert blow.stamp_ns == pytest.approx(6.0025e9, abs=3e6)
    assert blow.distance_m == pytest.approx(60.0, abs=0.2)
