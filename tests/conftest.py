"""Shared fixtures: isolated ROS 2 environments and nodes started from the colcon install tree."""

from __future__ import annotations

import json
import os
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from railtwin.domains import lease_domain
from railtwin.processes import NodeSpec, find_executable, ros_env, start, stop

ROOT = Path(__file__).resolve().parents[1]

# Each test leases its own DDS domain from the machine-wide allocator (railtwin.domains), so
# that tests, benchmarks, demos and concurrent pytest runs in other checkouts never mix.


@dataclass
class RosRun:
    """Nodes of one test, all in the test's own domain; stopped at teardown.

    Each node writes its output to a file of its own, never to a pipe: a pipe that nobody reads
    while the test runs fills after 64 KiB, and the node then blocks on its next log line (an
    analysis_node logging findings through a long replay stalled that way after a few loops).
    """

    domain_id: int
    env: dict[str, str]
    log_dir: Path
    procs: list[subprocess.Popen[bytes]] = field(default_factory=list)
    logs: dict[int, Path] = field(default_factory=dict)

    def start(self, package: str, executable: str, **params: object) -> subprocess.Popen[bytes]:
        """Start a node with ``-p`` parameters; its output goes to its log file."""
        log = self.log_dir / f'{len(self.procs):02d}-{executable}.log'
        with log.open('wb') as sink:  # the child keeps its own copy of the descriptor
            proc = start(NodeSpec(package, executable, params=params), self.env, stdout=sink.fileno())
        self.procs.append(proc)
        self.logs[proc.pid] = log
        return proc

    def output(self, proc: subprocess.Popen[bytes]) -> str:
        """What the node has printed so far."""
        return self.logs[proc.pid].read_bytes().decode(errors='replace')

    def wait(self, proc: subprocess.Popen[bytes], timeout: float = 60.0) -> str:
        """Wait for a node to end by itself; returns its output, whatever its exit code."""
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            stop(proc)
            pytest.fail(f'node did not end within {timeout} s:\n{self.output(proc)}')
        return self.output(proc)

    def finish(self, proc: subprocess.Popen[bytes], timeout: float = 60.0) -> str:
        """Wait for a node to end by itself; returns its output. Fails on a non-zero exit."""
        text = self.wait(proc, timeout)
        assert proc.returncode == 0, text
        return text

    def wait_for_line(self, proc: subprocess.Popen[bytes], text: str, timeout: float = 120.0) -> None:
        """Wait until the node has printed ``text`` (the node ending first, or a hang, fails)."""
        deadline = time.monotonic() + timeout
        while text not in self.output(proc):
            if proc.poll() is not None and text not in self.output(proc):
                pytest.fail(f'the node ended without printing {text!r}:\n{self.output(proc)}')
            if time.monotonic() > deadline:
                pytest.fail(f'the node printed no {text!r} within {timeout} s:\n{self.output(proc)}')
            time.sleep(0.05)

    def stop_all(self) -> None:
        """Stop every node still running."""
        for proc in self.procs:
            if proc.poll() is None:
                stop(proc)


@pytest.fixture
def ros(tmp_path_factory: pytest.TempPathFactory) -> Iterator[RosRun]:
    """An isolated ROS 2 run; skips nothing: the install tree must exist (make test builds it)."""
    find_executable('railtwin_ros', 'topic_monitor')  # a clear error when the tree is missing
    lease = lease_domain(start_at=os.getpid() % 97)
    logs = tmp_path_factory.mktemp('node-logs')
    run = RosRun(domain_id=lease.domain_id, env=ros_env(lease.domain_id), log_dir=logs)
    try:
        yield run
    finally:
        run.stop_all()
        lease.release()


@pytest.fixture
def domain_id() -> Iterator[int]:
    """A ROS domain id held for the test alone (for tests that start processes themselves)."""
    lease = lease_domain(start_at=os.getpid() % 97)
    try:
        yield lease.domain_id
    finally:
        lease.release()


def last_json(text: str) -> dict[str, Any]:
    """The last top-level JSON object printed in a node's output."""
    start_at = text.rfind('\n{')
    start_at = 0 if start_at < 0 and text.startswith('{') else start_at + 1
    data: dict[str, Any] = json.loads(text[start_at:])
    return data
