"""live_view as a real process during a replay of the bundled (SYNTHETIC) reference run.

A Foxglove client (the ``websockets`` library, subprotocol ``foxglove.sdk.v1``) is offered no
capabilities, subscribes and receives messages shaped like the ROS ones; a ROS client receives the
decimated waveform; with sim_node running the twin beside the replay, the page, loaded in a real
headless Chromium, shows the live speed, the spectrogram, the waveform, spectra per location and
the findings, for the recording and for the twin (its spectra dashed); a screenshot is kept. With the
``parameters`` capability switched on, a Foxglove client reads and sets the watched channel and
cannot set a read-only parameter.
"""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import time
import urllib.error
import urllib.request
from typing import Any

import numpy as np
import pytest
import websockets
from geometry_msgs.msg import Vector3Stamped
from playwright.sync_api import TimeoutError as PlaywrightTimeout
from railtwin.layout import load_layout
from railtwin.topics import SOURCES, SPECTRUM_TOPIC, odom_topic, trace_topic
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data

from tests.browser import browser_page, chromium_path, keep_screenshot
from tests.conftest import RosRun
from tests.ros.conftest import spin_until, start_replay

#: Generous bounds that only catch hangs (the machine may be loaded).
TIMEOUT_S = 150.0
#: What the page shows once everything is drawn, each as a JavaScript condition.
DRAWN = {
    'the speed': "document.getElementById('speed-measured').textContent !== '--'",
    "the twin's speed": "document.getElementById('speed-sim').textContent !== '--'",
    'three spectrum plots': (
        "[...document.querySelectorAll('.spectrum')].filter(d => d.querySelector('.main-svg')).length >= 3"
    ),
    'a finding': "document.querySelectorAll('#findings .finding').length >= 1",
    'the spectrogram': "document.querySelector('#gram-measured .main-svg') !== null",
    "the twin's spectrogram": "document.querySelector('#gram-sim .main-svg') !== null",
    "the twin's spectra (dashed)": (
        "[...document.querySelectorAll('.spectrum')].some(d => (d.data || []).some("
        "t => t.name.startsWith('twin') && t.line.dash === 'dash'))"
    ),
    'the waveform': "document.querySelector('#trace .main-svg') !== null",
    'the speed-frequency map': "document.querySelector('#map-measured .main-svg') !== null",
}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return int(s.getsockname()[1])


def _wait_http(url: str) -> None:
    deadline = time.monotonic() + TIMEOUT_S
    while True:
        try:
            with urllib.request.urlopen(url, timeout=5):  # noqa: S310  # loopback
                return
        except (urllib.error.URLError, ConnectionError):
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)  # polling for the server to come up, not a timing assumption


async def _recv(ws: Any, waiting_for: str) -> str | bytes:
    """The next frame; a timeout names what the client was waiting for."""
    try:
        frame: str | bytes = await asyncio.wait_for(ws.recv(), TIMEOUT_S)
    except TimeoutError:
        pytest.fail(f'Foxglove client: no {waiting_for} within {TIMEOUT_S:g} s')
    return frame


async def _foxglove(port: int, topic: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """(serverInfo, first message payload of ``topic``) from a subscribing client."""
    async with websockets.connect(f'ws://127.0.0.1:{port}', subprotocols=['foxglove.sdk.v1']) as ws:  # type: ignore[list-item]
        info = json.loads(await _recv(ws, 'serverInfo'))
        channel = None
        while channel is None:
            frame = await _recv(ws, f'advertise of {topic}')
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg.get('op') == 'advertise':
                    channel = next((c['id'] for c in msg['channels'] if c['topic'] == topic), None)
        await ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [{'id': 7, 'channelId': channel}]}))
        while True:
            frame = await _recv(ws, f'message on {topic} after subscribing')
            if isinstance(frame, bytes) and frame[0] == 1:  # message data
                sub_id, _log_time = struct.unpack_from('<IQ', frame, 1)
                assert sub_id == 7
                return info, json.loads(frame[13:])


@pytest.mark.ros
def test_live_page_and_foxglove_during_a_replay(ros: RosRun, client: Node) -> None:
    chromium_path()  # skip early without a browser
    http_port, fox_port = _free_port(), _free_port()
    ros.start('railtwin_analysis', 'analysis_node', use_sim_time=True)
    ros.start('railtwin_sim', 'sim_node', use_sim_time=True)
    ros.start('railtwin_ros', 'live_view', port=http_port, foxglove_port=fox_port)
    url = f'http://127.0.0.1:{http_port}/'
    _wait_http(url)
    stamps: list[int] = []
    z: list[float] = []

    def on_trace(msg: Vector3Stamped) -> None:
        stamps.append(msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)
        z.append(msg.vector.z)

    client.create_subscription(
        Vector3Stamped, trace_topic('measured', 'floor/mid'), on_trace, qos_profile_sensor_data
    )
    replay = start_replay(ros, rate=4.0, wait_for_subscribers=['/measured/odom:3'])
    info, odom = asyncio.run(_foxglove(fox_port, odom_topic('measured')))
    assert info['op'] == 'serverInfo'
    assert info['capabilities'] == []  # a client can publish, call or set nothing
    assert isinstance(odom['twist']['twist']['linear']['x'], float)  # shaped like nav_msgs/Odometry
    # The waveform: one message per output sample, on the 50 Hz grid of the record.
    assert spin_until(client, lambda: len(stamps) >= 200, TIMEOUT_S)
    steps = np.diff(np.asarray(stamps))
    assert np.median(steps) == 20_000_000  # ns: 50 Hz (blocks a viewer drops leave gaps, not jitter)
    assert np.all(np.isfinite(z))
    # analysis_node's default: the spectra on /analysis/spectrum only, no writer per channel.
    names = {name for name, _ in client.get_topic_names_and_types()}
    assert SPECTRUM_TOPIC in names
    assert not [n for n in names if n.startswith('/analysis/measured/')]
    with browser_page() as (page, errors):
        page.goto(url, timeout=TIMEOUT_S * 1000)
        # The findings as shown when everything is drawn (they clear as the run moves on).
        drawn = ' && '.join(f'({js})' for js in DRAWN.values())
        try:  # the findings' text read in the same evaluation (reading it later races the detector)
            shown = page.wait_for_function(
                f"{drawn} && document.getElementById('findings').innerText", timeout=TIMEOUT_S * 1000
            ).json_value()
        except PlaywrightTimeout:
            missing = [name for name, js in DRAWN.items() if not page.evaluate(js)]
            pytest.fail(f'the page did not show: {", ".join(missing)} (status: {page.inner_text("#status")})')
        # The spectrogram scrolls in record time: its columns are increasing window end times.
        times = page.eval_on_selector('#gram-measured', 'd => d.data[0].x')
        assert len(times) >= 2
        assert times == sorted(times)
        assert page.inner_text('#watch-place') == 'floor/mid z'
        kmh = float(page.inner_text('#speed-measured'))
        assert 0 <= kmh <= 31  # the run's speeds: 0-30 km/h (it may have ended when the page is read)
        assert '[measured]' in shown
        locations = page.eval_on_selector_all('.spectrum', 'e => e.map(x => x.dataset.location)')
        assert 'floor/mid' in locations
        assert not errors
        keep_screenshot(page, 'live_view', full_page=True)
    ros.finish(replay, timeout=TIMEOUT_S)


async def _parameters(port: int) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """(serverInfo, parameters after setting watch_channel to 31, after trying to set port)."""
    async with websockets.connect(f'ws://127.0.0.1:{port}', subprotocols=['foxglove.sdk.v1']) as ws:  # type: ignore[list-item]
        info = json.loads(await _recv(ws, 'serverInfo'))

        async def answer(request: dict[str, object]) -> dict[str, object]:
            await ws.send(json.dumps(request))
            while True:
                frame = await _recv(ws, f'answer to setParameters {request["id"]}')
                if isinstance(frame, str) and (msg := json.loads(frame)).get('id') == request['id']:
                    return {p['name']: p.get('value') for p in msg['parameters']}

        changed = await answer(
            {'op': 'setParameters', 'parameters': [{'name': 'watch_channel', 'value': 31}], 'id': 'a'}
        )
        refused = await answer(
            {'op': 'setParameters', 'parameters': [{'name': 'port', 'value': 1}], 'id': 'b'}
        )
        return info, changed, refused


@pytest.mark.ros
def test_foxglove_parameters_only_when_switched_on(ros: RosRun) -> None:
    fox_port = _free_port()
    ros.start(
        'railtwin_ros', 'live_view', port=0, foxglove_port=fox_port,
        foxglove_capabilities=['parameters'], trace_locations=[''],
    )  # fmt: skip
    deadline = time.monotonic() + TIMEOUT_S
    while True:  # polling for the server to come up, not a timing assumption
        try:
            info, changed, refused = asyncio.run(_parameters(fox_port))
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)
    assert set(info['capabilities']) == {'parameters', 'parametersSubscribe'}  # nothing else
    assert changed['watch_channel'] == 31  # through the node's own parameter checks
    assert refused['port'] != 1  # read-only: refused, the value unchanged


@pytest.mark.ros
def test_every_channel_can_be_traced(ros: RosRun, client: Node) -> None:
    """``trace_locations: ['all']``: a trace topic per location and source, 39 channels each."""
    ros.start('railtwin_ros', 'live_view', port=0, foxglove_port=-1, trace_locations=['all'])
    wanted = {trace_topic(src, loc) for src in SOURCES for loc in load_layout().locations}

    def advertised() -> set[str]:
        return {
            n
            for n, types in client.get_topic_names_and_types()
            if 'geometry_msgs/msg/Vector3Stamped' in types
        }

    assert spin_until(client, lambda: wanted <= advertised(), TIMEOUT_S), sorted(wanted - advertised())
    assert len(wanted) == 2 * 13
