"""Fixtures of the ROS tests: a client node in the test's own domain and a bounded spin."""

from __future__ import annotations

import os
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
import rclpy
from rclpy.node import Node
from rclpy.utilities import try_shutdown

from tests.conftest import ROOT, RosRun

#: The bundled reference recording (synthetic: bags/generate_reference.py).
REFERENCE_BAG = ROOT / 'bags' / 'suspended_monorail_reference'


@pytest.fixture
def client(ros: RosRun, request: pytest.FixtureRequest) -> Iterator[Node]:
    """An rclpy node of the test process, in the domain of the test's nodes."""
    os.environ.update({k: ros.env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    rclpy.init()
    node = rclpy.create_node(request.module.__name__.rsplit('.', 1)[-1].removeprefix('test_') + '_client')
    yield node
    node.destroy_node()
    try_shutdown()


def spin_until(node: Node, done: Callable[[], bool], timeout: float = 120.0) -> bool:
    """Spin ``node`` until ``done()`` or ``timeout`` s (a timeout only catches a hang); returns done()."""
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    return done()


def call_service(node: Node, srv_type: Any, name: str, request: Any, *, attempts: int = 3) -> Any:
    """Call the service ``name`` from ``node`` and return its response (any service type).

    ``wait_for_service`` sees only the server's request reader: a server that has not yet
    matched the new client's response reader drops the response ("failed to send response
    (timeout): client will not receive response", CI of bae2986 under load), so a request that
    got no answer in 10 s is sent again. Every call the tests make this way is idempotent.
    """
    cli = node.create_client(srv_type, name)
    assert cli.wait_for_service(timeout_sec=15.0), name
    for _ in range(attempts):
        future = cli.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
        if future.done() and future.result() is not None:
            return future.result()
        cli.remove_pending_request(future)
    pytest.fail(f'{name}: no response to {attempts} requests')


def spin_for(node: Node, seconds: float) -> None:
    """Spin ``node`` for ``seconds`` of wall time."""
    spin_until(node, lambda: False, seconds)


def start_replay(ros: RosRun, bag: Path = REFERENCE_BAG, **params: object) -> subprocess.Popen[bytes]:
    """Start the replay node on ``bag``: after 1 s, once ``/measured/odom`` has a subscriber.

    ``params`` add to or override those (``rate``, ``start_offset``, ``wait_for_subscribers``...).
    """
    defaults: dict[str, object] = {'delay': 1.0, 'wait_for_subscribers': ['/measured/odom']}
    return ros.start('railtwin_ros', 'replay', bag=str(bag), **{**defaults, **params})
