"""The live view's core: state snapshots, the map image, the read-only loopback HTTP server.

Spectra here are SYNTHETIC (a line at a known frequency).
"""

from __future__ import annotations

import dataclasses
import json
import urllib.error
import urllib.request

import numpy as np
import pytest
from railtwin.errors import RailtwinError
from railtwin.live.server import LiveServer, check_host
from railtwin.live.state import FindingUpdate, LiveState, SpectrumUpdate


def _spectrum(source: str, speed: float, line_hz: float) -> SpectrumUpdate:
    f = np.arange(0.5, 20.0, 0.25, dtype=np.float32)
    amp = np.full(f.size, 1e-3, dtype=np.float32)
    amp[np.argmin(np.abs(f - line_hz))] = 1.0  # the line on its nearest bin
    return SpectrumUpdate(source, 'floor/mid', 33, 'z', speed, f, amp, line_hz)


def _finding(*, active: bool, summary: str) -> FindingUpdate:
    return FindingUpdate('measured', 'resonance', 'bounce', active, 3.4, 5.0, 6.0, 0.9, summary)


def test_snapshot_holds_the_latest_spectrum_map_findings_and_diagnostics() -> None:
    st = LiveState(33)
    st.on_speed('measured', 1.0, 20 / 3.6)
    for v in (10, 20):
        st.on_spectrum(_spectrum('measured', v / 3.6, v / 3.6 / 1.652))
    finding = _finding(active=True, summary='crosses <b>x</b>')
    st.on_finding(finding)
    st.on_diagnostic('analysis_node: /measured/floor/mid', 3, 'no data for 2 s')
    snap = json.loads(json.dumps(st.snapshot(), allow_nan=False))  # valid JSON, no NaN
    assert snap['speed']['measured']['speed_kmh'] == 20.0
    (spec,) = snap['spectra']  # one per channel: the latest
    assert spec['dominant_hz'] == pytest.approx(20 / 3.6 / 1.652, abs=1e-3)
    m = snap['maps']['measured']
    j = m['frequency_hz'].index(min(m['frequency_hz'], key=lambda f: abs(f - 20 / 3.6 / 1.652)))
    row = m['db'][j]
    assert max(v for v in row if v is not None) == pytest.approx(
        120.0, abs=0.1
    )  # 1 m/s^2 = 120 dB re 1 um/s^2
    assert snap['findings'][0]['summary'] == 'crosses <b>x</b>'  # the page inserts it as text
    assert snap['diagnostics'] == [
        {'name': 'analysis_node: /measured/floor/mid', 'level': 'STALE', 'message': 'no data for 2 s'}
    ]
    st.on_finding(_finding(active=False, summary=''))
    assert st.snapshot()['findings'] == []
    img = st.map_image('measured')
    assert img is not None
    assert img.dtype == np.uint8
    assert img.shape[2] == 3
    assert img.shape[0] == len(m['frequency_hz'])  # rows: frequency


def test_server_is_read_only_on_loopback() -> None:
    server = LiveServer(lambda: {'updates': 7}, port=0)
    server.start()
    try:
        assert server.url.startswith('http://127.0.0.1:')
        with urllib.request.urlopen(server.url + 'state.json', timeout=10) as r:  # noqa: S310  # loopback
            assert json.loads(r.read()) == {'updates': 7}
            assert r.headers['Cache-Control'] == 'no-store'
        with urllib.request.urlopen(server.url, timeout=10) as r:  # noqa: S310
            page = r.read().decode()
        assert 'src="plotly.js"' in page
        assert 'http' not in page.split('<script>')[1]  # no external resource in the page's code
        for method in ('POST', 'PUT', 'DELETE'):
            req = urllib.request.Request(server.url + 'state.json', data=b'{}', method=method)  # noqa: S310
            with pytest.raises(urllib.error.HTTPError) as err:
                urllib.request.urlopen(req, timeout=10)  # noqa: S310
            assert err.value.code == 405
    finally:
        server.stop()


def test_another_host_is_explicit_and_warned() -> None:
    assert check_host('127.0.0.1') is None
    assert check_host('localhost') is None
    warning = check_host('0.0.0.0')  # noqa: S104  # the case under test
    assert warning is not None
    assert 'reachable from other machines' in warning
    with pytest.raises(RailtwinError, match='not an IP address'):
        check_host('my host')


def test_spectrogram_and_waveform_follow_the_watched_channel() -> None:
    st = LiveState(33, columns=8, trace_span_s=1.0, trace_columns=10)
    st.place_watch('floor/mid', 'z')
    for t in range(3):
        spec = _spectrum('measured', 5.0, 2.0 + t)
        st.on_spectrum(dataclasses.replace(spec, stamp_s=float(t)))
    samples = np.zeros((2000, 3), dtype=np.float32)
    samples[:, 2] = np.sin(np.arange(2000) / 50.0)  # z: the watched axis
    samples[:, 0] = 5.0  # x: another channel of the location, not shown
    st.on_samples('measured', 'floor/mid', ['x', 'y', 'z'], 0.0, 2000.0, samples)
    st.on_samples('measured', 'floor/front', ['x', 'y', 'z'], 0.0, 2000.0, samples * 9)  # not watched
    snap = json.loads(json.dumps(st.snapshot(), allow_nan=False))
    gram = snap['spectrograms']['measured']
    assert gram['time_s'] == [-2.0, -1.0, 0.0]  # seconds before the newest data: scrolling left
    assert len(gram['db']) == len(gram['frequency_hz'])  # rows: frequency
    assert all(len(row) == 3 for row in gram['db'])
    trace = snap['traces']['measured']
    assert len(trace['time_s']) == 10
    assert max(trace['max']) == pytest.approx(1.0, abs=1e-3)  # the z column, not x (5) or floor/front
    assert snap['newest_spectrum_s'] == {'measured': 2.0}
    # A dropped block leaves a gap in the waveform (None), never a line across it.
    st.on_samples('measured', 'floor/mid', ['x', 'y', 'z'], 1.5, 2000.0, samples[:200])
    trace = json.loads(json.dumps(st.snapshot()))['traces']['measured']
    assert trace['time_s'].count(None) == 1
    gap = trace['time_s'].index(None)
    assert trace['time_s'][gap + 1] - trace['time_s'][gap - 1] == pytest.approx(0.6)  # 0.95 -> 1.55 s
    img = st.spectrogram_image('measured')
    assert img is not None
    assert img.shape == (80, 8, 3)
    st.watch(31)  # another channel: its views start empty
    assert st.snapshot()['spectrograms'] == {}
    assert st.spectrogram_image('measured') is None
