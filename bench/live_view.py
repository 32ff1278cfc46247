"""The live view's responsiveness at high replay rates (``make bench SECTIONS=live_view``).

Per replay rate (1x, 10x, 20x), the bundled (SYNTHETIC) reference run is replayed in a loop with
``/clock`` into analysis_node (measured stream, ``use_sim_time``) and live_view (defaults: the
page, the Foxglove server, traces of four locations at 50 Hz), and for ``WINDOW_S`` seconds of
wall time after a warm-up:

- ``page_lag``: how far the page's data trails the replay, from ``/state.json`` polled as the
  page polls it: the replay's clock (a ``/clock`` subscriber here) minus the newest spectrum the
  snapshot holds, in record seconds and in wall seconds (divided by the rate); median and 95th
  percentile. It includes the analysis poll (0.25 s of wall time) and the band's 1 s update, and
  this process's own delay in reading ``/clock``;
- ``page_tick_ms``: the page's own update in a headless Chromium, 1400 x 900 px at the top of
  the page (fetch of the snapshot and the redraw of the plots whose data changed and that are in
  view or have waited 5 s out of view, ``performance.now()`` around it), median and 95th
  percentile; ``page_plots_drawn`` how many plots each update redrew (median), and
  ``page_fetch_ms`` its fetch and JSON parse alone (the node's HTTP answer: live_view's Python
  shares its interpreter with the ROS callbacks); the page polls every 500 ms and skips a poll
  while a draw is still running;
- ``cpu_share``: live_view's and analysis_node's CPU over the window, as a share of one core;
- ``trace_completeness``: ``/view/measured/floor/mid/trace`` messages received here over what
  50 Hz of the record in that window holds (a viewer's QoS drops blocks under load: gaps).

Baseline in the same run: the same trial without live_view (``cpu_share.analysis_node`` alone).

``split_spectra``: what analysis_node's per-channel spectrum topics cost it, at each of
``SPLIT_RATES`` with both sources configured (102 split topics advertised; the replay feeds the
measured ones, 51 of them published) and a subscriber here on ``/analysis/spectrum`` in every
case: ``off`` (the default), ``on, none subscribed`` and ``on, all subscribed`` (best effort, as
a viewer would; the case the split was first built for, every topic read). The figure is
``cpu_s_per_data_s``: analysis_node's user+system CPU seconds (``/proc`` through psutil) per
second of record the replay's clock advanced in the window. It is the node's demand only while
the node keeps up, so each trial also gives ``analysis_lag_record_s`` (the replay's clock minus
the newest spectrum received here, median and 95th percentile: a node that keeps up trails by
its window's update and poll, a starved one by more and more) and ``spectra_per_data_s``
(received here: the node publishes only the newest window of a location and band per poll, and
a starved subscriber here loses some of a reliable burst of keep-last writers, so it is a
floor of what was published). The cases are interleaved ``SPLIT_REPEATS`` times
so that a change of the machine's load hits each alike.
Each trial leases its own ROS domain. Not a test: a loaded machine gives worse figures, and the
nodes inherit the niceness of ``make bench`` (recorded in the document: at nice 19 on a loaded
machine they get a small share of a core, and drop blocks of the best-effort viewer streams).
"""

from __future__ import annotations

import json
import math
import os
import socket
import statistics
import subprocess
import time
import urllib.request
from pathlib import Path
from typing import Any

import psutil
from railtwin.analysis.config import HIGH_BAND, LOW_BAND
from railtwin.domains import leased_domain
from railtwin.layout import load_layout
from railtwin.processes import ISOLATION_ENV, NodeSpec, ros_env, start, stop
from railtwin.topics import SOURCES, SPECTRUM_TOPIC, odom_topic, spectrum_topic, trace_topic

ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / 'bags' / 'suspended_monorail_reference'
RATES = (1.0, 10.0, 20.0)
WARM_S = 8.0
WINDOW_S = 20.0
TRACE_HZ = 50.0
#: A lag below minus this (record s) is a replay loop, not a lag.
MAX_LAG_S = 60.0
#: Replay rates of the split_spectra comparison (one the niced node keeps up with on a loaded
#: machine, and the soak's) and its interleaved repeats.
SPLIT_RATES = (2.0, 10.0)
SPLIT_REPEATS = 2
SPLIT_CASES = ('off', 'on, none subscribed', 'on, all subscribed')


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return int(s.getsockname()[1])


def _quantiles(values: list[float], digits: int = 3) -> dict[str, float | int | None]:
    if not values:
        return {'n': 0, 'median': None, 'p95': None}
    ordered = sorted(values)
    return {
        'n': len(values),
        'median': round(statistics.median(ordered), digits),
        'p95': round(ordered[min(len(ordered) - 1, int(0.95 * len(ordered)))], digits),
    }


class _Clock:
    """The replay's /clock and the floor trace, in a ROS client of the bench process.

    ``record_s`` sums the clock's forward steps (a replay loop's jump back adds nothing).
    """

    def __init__(self, domain: int) -> None:
        import rclpy  # noqa: PLC0415  # only this section needs ROS in the bench process
        from geometry_msgs.msg import Vector3Stamped  # noqa: PLC0415
        from rclpy.context import Context  # noqa: PLC0415
        from rclpy.executors import SingleThreadedExecutor  # noqa: PLC0415
        from rclpy.qos import qos_profile_sensor_data  # noqa: PLC0415
        from rosgraph_msgs.msg import Clock  # noqa: PLC0415

        os.environ.update(ISOLATION_ENV)
        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node('bench_live_view', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.now_s = float('nan')
        self.record_s = 0.0
        self.traces = 0
        self.spectra = 0
        self.newest_spectrum_s = float('nan')
        self._qos = qos_profile_sensor_data
        self.node.create_subscription(Clock, '/clock', self._on_clock, 10)
        self.node.create_subscription(
            Vector3Stamped, trace_topic('measured', 'floor/mid'), self._on_trace, qos_profile_sensor_data
        )

    def _on_clock(self, m: Any) -> None:
        now = m.clock.sec + m.clock.nanosec * 1e-9
        if now > self.now_s:  # False while NaN and across a loop
            self.record_s += now - self.now_s
        self.now_s = now

    def subscribe_spectra(self, topics: list[str]) -> None:
        """Count the spectra of the aggregated topic; read the others best effort, as a viewer."""
        from railtwin_msgs.msg import Spectrum  # noqa: PLC0415

        def count(m: Any) -> None:
            self.spectra += 1
            stamp = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
            newest = self.newest_spectrum_s
            if not stamp <= newest or stamp < newest - MAX_LAG_S:  # NaN at first; a loop's restart
                self.newest_spectrum_s = stamp

        def drop(_m: Any) -> None:
            pass

        for topic in topics:
            aggregated = topic == SPECTRUM_TOPIC
            qos: Any = 100 if aggregated else self._qos
            self.node.create_subscription(Spectrum, topic, count if aggregated else drop, qos)

    def _on_trace(self, _m: Any) -> None:
        self.traces += 1

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        from rclpy.utilities import try_shutdown  # noqa: PLC0415

        self.executor.shutdown()
        self.node.destroy_node()  # type: ignore[no-untyped-call]  # rclpy's annotations are partial
        try_shutdown(context=self.context)


def _cpu(procs: dict[str, psutil.Process]) -> dict[str, float]:
    return {k: sum(p.cpu_times()[:2]) for k, p in procs.items()}


def _nodes(env: dict[str, str], rate: float, http_port: int, *, live: bool) -> dict[str, Any]:
    """analysis_node (and live_view), then the looping replay gated on their odometry subscriptions."""
    quiet = {'stdout': subprocess.DEVNULL, 'stderr': subprocess.DEVNULL}
    analysis = NodeSpec(
        'railtwin_analysis', 'analysis_node', params={'use_sim_time': True, 'sources': ['measured']}
    )
    procs = {'analysis_node': start(analysis, env, **quiet)}
    if live:
        view = NodeSpec('railtwin_ros', 'live_view', params={'port': http_port, 'foxglove_port': 0})
        procs['live_view'] = start(view, env, **quiet)
    gate = [f'{odom_topic("measured")}:{2 if live else 1}']
    replay = {'bag': str(BAG), 'rate': rate, 'loop': True, 'delay': 1.0, 'wait_for_subscribers': gate}
    procs['replay'] = start(NodeSpec('railtwin_ros', 'replay', params=replay), env, **quiet)
    return procs


def _lag(http_port: int, now_s: float) -> float | None:
    """Record seconds between the replay's clock and the newest spectrum of the page's snapshot."""
    with urllib.request.urlopen(f'http://127.0.0.1:{http_port}/state.json', timeout=10) as r:
        snap = json.loads(r.read())
    newest = snap['newest_spectrum_s'].get('measured')
    if newest is None:
        return None
    lag = now_s - float(newest)
    # Slightly negative: the page holds data up to the replay's clock (a block's samples run 0.1 s
    # past its stamp). Far below zero: the replay looped and the page still shows the last pass.
    return lag if lag > -MAX_LAG_S else None


def _trial(rate: float, *, live: bool) -> dict[str, Any]:
    """One trial: warm-up, then ``WINDOW_S`` of wall time sampled every 0.25 s."""
    http_port = _free_port()
    lags: list[float] = []
    ticks: list[float] = []
    fetches: list[float] = []
    drawn: list[float] = []
    with leased_domain() as domain:
        procs = _nodes(ros_env(domain), rate, http_port, live=live)
        clock = _Clock(domain)
        try:
            watched = {k: psutil.Process(p.pid) for k, p in procs.items() if k != 'replay'}
            deadline = time.monotonic() + 240.0  # only catches a hang: the replay waits for discovery
            while math.isnan(clock.now_s) and time.monotonic() < deadline:
                clock.spin(0.2)
            clock.spin(WARM_S)
            page = _Browser(f'http://127.0.0.1:{http_port}/') if live else None
            c0, w0, n0 = _cpu(watched), time.monotonic(), clock.traces
            try:
                while time.monotonic() < w0 + WINDOW_S:
                    clock.spin(0.25)
                    if page is not None:
                        if (lag := _lag(http_port, clock.now_s)) is not None:
                            lags.append(lag)
                        if (tick := page.tick_ms()) is not None:
                            ticks.append(tick[0])
                            fetches.append(tick[1])
                            drawn.append(tick[2])
            finally:
                c1, w1, n1 = _cpu(watched), time.monotonic(), clock.traces
                if page is not None:
                    page.close()
        finally:
            clock.close()
            for p in procs.values():
                stop(p)
    wall = w1 - w0
    out: dict[str, Any] = {
        'rate': rate,
        'window_wall_s': round(wall, 2),
        'cpu_share': {k: round((c1[k] - c0[k]) / wall, 3) for k in c0},
    }
    if live:
        out['page_lag_record_s'] = _quantiles(lags)
        out['page_lag_wall_s'] = _quantiles([v / rate for v in lags])
        out['page_tick_ms'] = _quantiles(ticks, 1)
        out['page_fetch_ms'] = _quantiles(fetches, 1)
        out['page_plots_drawn'] = _quantiles(drawn, 1)
        out['trace_completeness'] = round((n1 - n0) / (TRACE_HZ * rate * wall), 3)
    return out


class _Browser:
    """The live page in Debian's headless Chromium (as the browser tests drive it)."""

    def __init__(self, url: str) -> None:
        import shutil  # noqa: PLC0415
        import tempfile  # noqa: PLC0415

        from playwright.sync_api import sync_playwright  # noqa: PLC0415

        exe = shutil.which('chromium')
        if exe is None:
            msg = 'chromium is not installed (make setup installs it)'
            raise RuntimeError(msg)
        self._profile = tempfile.TemporaryDirectory(prefix='railtwin-bench-')
        self._pw = sync_playwright().start()
        self._ctx = self._pw.chromium.launch_persistent_context(
            self._profile.name, executable_path=exe, headless=True,
            args=['--headless', '--no-sandbox', '--disable-gpu'], viewport={'width': 1400, 'height': 900},
        )  # fmt: skip
        self._page = self._ctx.new_page()
        self._page.goto(url, timeout=120_000)
        self._last: str | None = None

    def tick_ms(self) -> tuple[float, float, int] | None:
        """The page's last update, its fetch alone (ms) and the plots it redrew, once per update."""
        value = self._page.evaluate(
            "(d => d.tickMs ? [d.tickMs, d.fetchMs, d.drawn, d.updates].join(' ') : null)"
            '(document.body.dataset)'
        )
        if value is None or value == self._last:
            return None
        self._last = value
        tick, fetch, drawn, _ = value.split()
        return float(tick), float(fetch), int(drawn)

    def close(self) -> None:
        self._ctx.close()
        self._pw.stop()
        self._profile.cleanup()


def _split_topics() -> list[str]:
    """Every per-channel spectrum topic analysis_node advertises with both sources."""
    layout = load_layout()
    return [
        spectrum_topic(src, ch.location, ch.axis, band.name)
        for src in SOURCES
        for band in (LOW_BAND, HIGH_BAND)
        for ch in layout.channels
        if band.covers(ch.location)
    ]


def _split_trial(case: str, rate: float) -> dict[str, Any]:
    """analysis_node alone at ``rate`` with the split off or on: CPU per record second, lag."""
    split = case != 'off'
    lags: list[float] = []
    with leased_domain() as domain:
        env = ros_env(domain)
        quiet = {'stdout': subprocess.DEVNULL, 'stderr': subprocess.DEVNULL}
        clock = _Clock(domain)
        read_all = case.endswith('all subscribed')
        clock.subscribe_spectra([SPECTRUM_TOPIC, *(_split_topics() if read_all else [])])
        params = {'use_sim_time': True, 'sources': list(SOURCES), 'split_spectra': split}
        analysis = start(NodeSpec('railtwin_analysis', 'analysis_node', params=params), env, **quiet)
        replay = {'bag': str(BAG), 'rate': rate, 'loop': True, 'delay': 1.0,
                  'wait_for_subscribers': [f'{odom_topic("measured")}:1']}  # fmt: skip
        player = start(NodeSpec('railtwin_ros', 'replay', params=replay), env, **quiet)
        try:
            proc = psutil.Process(analysis.pid)
            deadline = time.monotonic() + 240.0  # only catches a hang: the replay waits for discovery
            while math.isnan(clock.now_s) and time.monotonic() < deadline:
                clock.spin(0.2)
            clock.spin(WARM_S)
            c0, r0, n0, w0 = sum(proc.cpu_times()[:2]), clock.record_s, clock.spectra, time.monotonic()
            while time.monotonic() < w0 + WINDOW_S:
                clock.spin(0.25)
                lag = clock.now_s - clock.newest_spectrum_s
                if -MAX_LAG_S < lag < MAX_LAG_S:  # NaN before the first spectrum; a loop
                    lags.append(lag)
            c1, r1, n1, w1 = sum(proc.cpu_times()[:2]), clock.record_s, clock.spectra, time.monotonic()
        finally:
            clock.close()
            stop(player)
            stop(analysis)
    record = r1 - r0
    return {
        'split_spectra': case,
        'rate': rate,
        'window_wall_s': round(w1 - w0, 2),
        'record_s': round(record, 2),
        'cpu_s_per_data_s': round((c1 - c0) / record, 4) if record > 0 else None,
        'cpu_share': round((c1 - c0) / (w1 - w0), 3),
        'analysis_lag_record_s': _quantiles(lags, 2),
        'spectra_per_data_s': round((n1 - n0) / record, 1) if record > 0 else None,
    }


def _split_comparison() -> dict[str, Any]:
    trials = [
        _split_trial(case, rate) for rate in SPLIT_RATES for _ in range(SPLIT_REPEATS) for case in SPLIT_CASES
    ]
    summary: dict[str, Any] = {}
    for rate in SPLIT_RATES:
        for case in SPLIT_CASES:
            mine = [t for t in trials if t['split_spectra'] == case and t['rate'] == rate]
            cpu = [t['cpu_s_per_data_s'] for t in mine if t['cpu_s_per_data_s'] is not None]
            done = [t['spectra_per_data_s'] for t in mine if t['spectra_per_data_s'] is not None]
            summary[f'{rate:g}x, {case}'] = {
                'cpu_s_per_data_s_mean': round(statistics.fmean(cpu), 4) if cpu else None,
                'spectra_per_data_s_mean': round(statistics.fmean(done), 1) if done else None,
                'analysis_lag_record_s_median': [t['analysis_lag_record_s']['median'] for t in mine],
            }
    return {
        'what': 'analysis_node alone, sources measured and sim (only measured fed: 51 of 102 split topics '
        f'published), replay at {", ".join(f"{r:g}x" for r in SPLIT_RATES)}, a subscriber on '
        '/analysis/spectrum in every case',
        'baseline': 'split_spectra off (the default), same run, interleaved',
        'summary': summary,
        'trials': trials,
    }


def run_live_view_benchmark() -> dict[str, Any]:
    """The live view at 1x, 10x and 20x, analysis_node alone at 20x as the baseline.

    And what analysis_node's split spectrum topics cost it (``split_spectra``).
    """
    trials = [_trial(rate, live=True) for rate in RATES]
    baseline = _trial(RATES[-1], live=False)
    return {
        'what': 'bundled SYNTHETIC reference run replayed in a loop with /clock -> analysis_node (measured) '
        '-> live_view (page, Foxglove server, 4 traced locations at 50 Hz) + the page in headless Chromium',
        'baseline': 'analysis_node alone at the top rate, same bag (cpu_share.analysis_node)',
        'trials': trials,
        'baseline_trial': baseline,
        'split_spectra': _split_comparison(),
    }
