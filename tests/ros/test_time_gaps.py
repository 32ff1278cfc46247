"""Time gaps are events end to end (issue 13, case 16): a replay of a run with an hour of
nothing in the middle skips the hour (it used to wait it out at 1x) and the twin restarts across
it instead of simulating 36,000 blocks of the gap at the last speed.

The run is SYNTHETIC (noise blocks, constant 20 km/h odometry): 3 s, an hour's gap, 3 s.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from railtwin.bag import BagWriter
from railtwin.odometry import OdomSample
from railtwin.topics import accel_topic, odom_topic

from tests.conftest import RosRun, last_json
from tests.railtwin.bag.helpers import block
from tests.ros.conftest import start_replay

HOUR_NS = 3600 * 1_000_000_000
BLOCKS = 30  # 3 s of 200-sample blocks at 2 kHz on each side of the gap


def _gapped_run(path: Path) -> None:
    with BagWriter(path) as w:
        for part in (0, 1):
            for k in range(BLOCKS):
                b = block(200 * (k + part * BLOCKS))
                b = replace(b, stamp_ns=b.stamp_ns + part * HOUR_NS)
                w.write_block(accel_topic('measured', 'floor/mid'), b)
                for j in range(5):  # odometry at 50 Hz
                    stamp = b.stamp_ns + j * 20_000_000
                    w.write_odom(odom_topic('measured'), OdomSample(stamp, 0.0, 20 / 3.6))


@pytest.mark.ros
def test_a_replay_skips_an_hour_long_gap_and_the_twin_restarts_across_it(ros: RosRun, tmp_path: Path) -> None:
    bag = tmp_path / 'gapped'
    _gapped_run(bag)
    topic = '/sim/floor/mid/accel'
    monitor = ros.start('railtwin_ros', 'topic_monitor', topics=[topic], timeout=5.0, quiet=True)
    sim = ros.start('railtwin_sim', 'sim_node', use_sim_time=True)
    replay = start_replay(ros, bag, rate=1.0)
    text = ros.finish(replay, timeout=120)  # an hour of waiting would be a hang
    assert 'gap of 3600.0 s in the bag' in text
    counts = last_json(ros.finish(monitor, timeout=120))['topics'][topic]
    assert counts['restarts'] == 1  # a new stream after the gap
    assert counts['lost_samples'] == 0
    assert counts['blocks'] <= 2 * BLOCKS + 2  # nothing of the gap simulated
    sim.terminate()
    out = ros.wait(sim, timeout=60)
    assert 'jumped 3600.' in out
