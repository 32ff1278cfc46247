"""Soak: five loops of the replay (asked for at 10x) through the twin, the analysis and the
recorder keep the resident memory of every node flat, while the data keep flowing through all
of them (a stalled pipeline would keep its memory flat too). The replayed run is the bundled
SYNTHETIC reference, looped.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import psutil
import pytest
from railtwin.bag.codec import stamp_to_ns
from railtwin_msgs.msg import AccelBlock, Spectrum
from railtwin_ros.qos import stream_qos
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from tests.conftest import ROOT, RosRun
from tests.ros.conftest import spin_for, spin_until

BAG = ROOT / 'bags' / 'suspended_monorail_reference'
WARM_UP_LOOPS = 2
#: Loops of the run the soak covers after the warm-up. Counted in loops, not seconds: with the
#: reliable KEEP_ALL profile the chain runs at the pace of its slowest consumer, which on a
#: loaded machine is below the replay's 10x.
SOAK_LOOPS = 3
#: Wall time between checks of memory and of the flow (s).
CHECK_S = 5.0
#: Longest wall time for the soak's loops (s): 3 loops at 1.5x; only catches a chain that crawls.
SOAK_TIMEOUT_S = 300.0


@pytest.mark.ros
@pytest.mark.timeout(900)
def test_resident_memory_of_every_node_stays_flat(ros: RosRun, client: Node, tmp_path: Path) -> None:
    counts = {'twin_blocks': 0, 'spectra': 0, 'loops': 0}
    last_clock = [0]

    def on_clock(msg: Clock) -> None:
        now = stamp_to_ns(msg.clock)
        if now < last_clock[0]:
            counts['loops'] += 1
        last_clock[0] = now

    def bump(key: str) -> Callable[[object], None]:
        return lambda _msg: counts.__setitem__(key, counts[key] + 1)

    client.create_subscription(Clock, '/clock', on_clock, 10)
    client.create_subscription(
        AccelBlock, '/sim/floor/mid/accel', bump('twin_blocks'), stream_qos('reliable')
    )
    client.create_subscription(Spectrum, '/analysis/spectrum', bump('spectra'), 100)
    procs = {
        'analysis_node': ros.start('railtwin_analysis', 'analysis_node', use_sim_time=True),
        'sim_node': ros.start('railtwin_sim', 'sim_node', use_sim_time=True),
        'record': ros.start('railtwin_ros', 'record', output=str(tmp_path / 'soak'), sources=['sim']),
        'replay': ros.start(
            'railtwin_ros',
            'replay',
            bag=str(BAG),
            rate=10.0,
            loop=True,
            delay=1.0,
            wait_for_subscribers=['/measured/odom'],
        ),
    }

    # Warm-up: until the replay has looped twice (30 s at 10x: every buffer and evidence history
    # has filled); the timeout only catches a hang.
    assert spin_until(client, lambda: counts['loops'] >= WARM_UP_LOOPS, 300.0), counts
    loops_at_start = counts['loops']
    start = {name: psutil.Process(p.pid).memory_info().rss for name, p in procs.items()}
    end = dict(start)
    recording = next((tmp_path / 'soak').glob('*.mcap'))
    sizes = [recording.stat().st_size]
    deadline = time.monotonic() + SOAK_TIMEOUT_S
    while counts['loops'] - loops_at_start < SOAK_LOOPS:
        assert time.monotonic() < deadline, f'{SOAK_LOOPS} loops not done in {SOAK_TIMEOUT_S} s: {counts}'
        before = dict(counts)
        spin_for(client, CHECK_S)
        for name, p in procs.items():
            assert p.poll() is None, f'{name} died during the soak'
            end[name] = max(end[name], psutil.Process(p.pid).memory_info().rss)
        # The pipeline flows: the twin and the analysis publish in every interval (a spectrum
        # per band every 0.25 s and 1 s of data), and the recording grows. A node blocked on its
        # own output (as analysis_node was when the tests piped it and never read) fails here.
        assert counts['twin_blocks'] > before['twin_blocks'], counts
        assert counts['spectra'] > before['spectra'], counts
        sizes.append(recording.stat().st_size)
    assert sizes[-1] > sizes[0]
    growth = {name: end[name] / start[name] - 1 for name in procs}
    assert all(g <= 0.10 for g in growth.values()), {k: f'{v:+.1%}' for k, v in growth.items()}
