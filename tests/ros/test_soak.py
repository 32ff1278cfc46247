"""Soak: minutes of replay at 10x through the twin, the analysis and the recorder keep the
resident memory of every node flat. The replayed run is the bundled SYNTHETIC reference, looped.
"""

from __future__ import annotations

import time
from pathlib import Path

import psutil
import pytest

from tests.conftest import ROOT, RosRun

BAG = ROOT / 'bags' / 'suspended_monorail_reference'
WARM_UP_S = 50.0
SOAK_S = 150.0


@pytest.mark.ros
@pytest.mark.timeout(400)
def test_resident_memory_of_every_node_stays_flat(ros: RosRun, tmp_path: Path) -> None:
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
    time.sleep(WARM_UP_S)  # past the first loop: every buffer has filled once
    start = {name: psutil.Process(p.pid).memory_info().rss for name, p in procs.items()}
    end = dict(start)
    deadline = time.monotonic() + SOAK_S
    while time.monotonic() < deadline:
        time.sleep(5.0)
        for name, p in procs.items():
            assert p.poll() is None, f'{name} died during the soak'
            end[name] = max(end[name], psutil.Process(p.pid).memory_info().rss)
    growth = {name: end[name] / start[name] - 1 for name in procs}
    assert all(g <= 0.10 for g in growth.values()), {k: f'{v:+.1%}' for k, v in growth.items()}
