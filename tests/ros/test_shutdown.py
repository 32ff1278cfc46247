"""Graceful shutdown under load: every node, signalled while the streams flow, exits 0 with no
traceback (issue 13, case 10: SIGTERM used to end busy nodes with RCLError tracebacks).

The replayed run is the bundled SYNTHETIC reference at 10x; each node is signalled while it is
busy (the consumers first, while the replay still drives them; the replay last, mid-bag).
"""

from __future__ import annotations

import signal
import subprocess
from pathlib import Path

import pytest
from railtwin.bag import BagReader
from railtwin_msgs.msg import AccelBlock
from rclpy.node import Node

from tests.conftest import ROOT, RosRun
from tests.ros.conftest import spin_until

BAG = ROOT / 'bags' / 'suspended_monorail_reference'


def _wait_for_blocks(client: Node, topic: str, count: int, timeout: float = 180.0) -> None:
    """Spin until ``count`` blocks of ``topic`` arrived (the timeout only catches a hang)."""
    got: list[int] = []

    def on_block(m: AccelBlock) -> None:
        got.append(m.first_sample_index)

    client.create_subscription(AccelBlock, topic, on_block, 100)
    assert spin_until(client, lambda: len(got) >= count, timeout), (
        f'only {len(got)} blocks of {topic} within {timeout} s'
    )


def _stop(ros: RosRun, proc: subprocess.Popen[bytes], sig: signal.Signals) -> tuple[int, str]:
    proc.send_signal(sig)
    text = ros.wait(proc, timeout=60)
    return proc.returncode, text


@pytest.mark.ros
@pytest.mark.timeout(400)
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_every_node_ends_cleanly_when_signalled_while_busy(
    ros: RosRun, client: Node, tmp_path: Path, sig: signal.Signals
) -> None:
    nodes = {
        'analysis_node': ros.start('railtwin_analysis', 'analysis_node', use_sim_time=True),
        'sim_node': ros.start('railtwin_sim', 'sim_node', use_sim_time=True),
        'record': ros.start(
            'railtwin_ros', 'record', output=str(tmp_path / 'rec'), sources=['sim', 'measured']
        ),
        'topic_monitor': ros.start('railtwin_ros', 'topic_monitor', source='measured', quiet=True),
        'replay': ros.start(
            'railtwin_ros',
            'replay',
            bag=str(BAG),
            rate=10.0,
            loop=True,  # never ends by itself before it is signalled
            delay=1.0,
            wait_for_subscribers=['/measured/odom:2'],
        ),
    }
    _wait_for_blocks(client, '/sim/floor/mid/accel', 50)  # the twin is publishing: every node is busy
    for name in ('analysis_node', 'record', 'topic_monitor', 'sim_node', 'replay'):
        assert nodes[name].poll() is None, f'{name} ended before it was signalled'
        code, text = _stop(ros, nodes[name], sig)
        assert code == 0, f'{name}: exit {code}\n{text}'
        assert 'Traceback' not in text, f'{name}:\n{text}'
    with BagReader(tmp_path / 'rec') as bag:  # the recorder closed its bag on the signal
        assert sum(bag.message_counts.values()) > 0
