"""A campaign of small SYNTHETIC bags, and a real Dask cluster (scheduler + 2 workers) on loopback.

Each good bag is 12 s of SYNTHETIC data (tests/railtwin/analysis/synth.py): two speed steps
(15 and 20 km/h), an eccentric wheel at the rolling radius ``RADIUS`` on axle box
``bogie1/axle1`` whose first-order amplitude grows run after run (wear, known per run), a weaker
constant one on ``bogie1/axle2``, and the car floor; the same bag holds a twin stream of the
floor (0.8 x measured), so that ``railtwin analyze --json`` has its comparison rows. Four
runs are bad on purpose: a truncated storage file, a folder of garbage, a bag without
accelerometer topics, and a manifest line naming no bag.
"""

from __future__ import annotations

import csv
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pytest
from distributed import Client
from railtwin.bag import BagWriter
from railtwin.topics import accel_topic, odom_topic

from tests.railtwin.analysis.synth import LineSpec, run, steps

RADIUS = 0.263
CIRC = 2 * math.pi * RADIUS
GOOD = 18
#: First-order amplitude (m/s^2) at axle box 1 of good run i: grows with wear.
WEAR_0, WEAR_STEP = 0.20, 0.02
AXLE2 = 0.12
LOCATIONS = ('bogie1/axle1', 'bogie1/axle2', 'floor/mid')
BAD = ('truncated', 'garbage', 'no-accel', 'missing')


@dataclass(frozen=True)
class Campaign:
    """The bags and the manifest of the test campaign."""

    folder: Path
    manifest: Path
    good: tuple[str, ...]
    bad: tuple[str, ...]

    def bag(self, run_id: str) -> Path:
        """The bag of a run."""
        return self.folder / run_id


def wear(i: int) -> float:
    """Axle box 1's first-order amplitude in good run ``i`` (m/s^2)."""
    return WEAR_0 + WEAR_STEP * i


def write_bag(path: Path, i: int, *, accel: bool = True) -> None:
    """Good run ``i`` (SYNTHETIC)."""
    lines = [
        LineSpec(wear(i), wavelength=CIRC, locations={'bogie1/axle1': 1.0, 'floor/mid': 0.3}),
        LineSpec(AXLE2, wavelength=CIRC, locations={'bogie1/axle2': 1.0}),
    ]
    with BagWriter(path) as w:
        w.custom_data['synthetic'] = 'true'
        w.custom_data['generator'] = 'tests/railtwin/campaign/conftest.py (SYNTHETIC)'
        for ev in run(12.0, steps([15.0, 20.0], 6.0), lines, locations=LOCATIONS, seed=i, noise=0.02):
            if ev.odom is not None:
                w.write_odom(odom_topic('measured'), ev.odom)
                w.write_odom(odom_topic('sim'), ev.odom)
                continue
            b = ev.block
            assert b is not None
            if not accel:
                continue
            w.write_block(accel_topic('measured', b.location), b)
            if b.location == 'floor/mid':
                twin = replace(b, samples=(0.8 * b.samples).astype(np.float32))
                w.write_block(accel_topic('sim', b.location), twin)


@pytest.fixture(scope='session')
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Campaign:
    """18 good and 4 bad runs with a manifest (dates in order, two vehicles, a fix on day 10)."""
    folder = tmp_path_factory.mktemp('campaign')
    good = tuple(f'run{i:02d}' for i in range(GOOD))
    for i, name in enumerate(good):
        write_bag(folder / name, i)
    write_bag(folder / 'truncated', 0)
    (storage,) = (folder / 'truncated').glob('*.mcap')
    data = storage.read_bytes()
    storage.write_bytes(data[: len(data) // 2])
    (folder / 'garbage').mkdir()
    (folder / 'garbage' / 'metadata.yaml').write_bytes(b'\x00\x01 not yaml: [')
    (folder / 'garbage' / 'garbage.mcap').write_bytes(os.urandom(4096))
    write_bag(folder / 'no-accel', 0, accel=False)
    manifest = folder / 'manifest.csv'
    with manifest.open('w', newline='', encoding='utf-8') as f:
        out = csv.writer(f)
        out.writerow(['run', 'bag', 'date', 'vehicle', 'direction', 'load', 'notes', 'depot'])
        for i, name in enumerate([*good, *BAD]):
            day = 1 + i
            notes = 'old wheels' if day < 10 else 'renewed'
            out.writerow([name, name, f'2026-05-{day:02d}', f'car{i % 2 + 1}', 'up', '0', notes, 'north'])
    return Campaign(folder, manifest, good, BAD)


def free_port() -> int:
    """A TCP port free on loopback now."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return int(s.getsockname()[1])


@dataclass
class DaskCluster:
    """A ``dask scheduler`` and ``dask worker`` processes started by the test."""

    address: str
    scheduler: subprocess.Popen[bytes]
    workers: list[subprocess.Popen[bytes]]
    log: Path

    def client(self) -> Client:
        """A client that waits for the workers."""
        c = Client(self.address, timeout=60)  # type: ignore[no-untyped-call]  # distributed's __init__ is untyped
        c.wait_for_workers(len(self.workers), timeout=120)
        return c


def _dask() -> str:
    exe = Path(sys.executable).parent / 'dask'
    found = str(exe) if exe.exists() else shutil.which('dask')
    assert found, 'the dask command line is installed with distributed (make setup)'
    return found


def start_worker(address: str, name: str, log: Path) -> subprocess.Popen[bytes]:
    """One single-threaded worker without a nanny (a killed worker stays dead)."""
    cmd = [_dask(), 'worker', address, '--nthreads', '1', '--no-nanny', '--no-dashboard']
    cmd += ['--host', '127.0.0.1', '--name', name, '--memory-limit', '2GiB']
    with (log / f'{name}.log').open('ab') as out:
        return subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)


@contextmanager
def start_cluster(log: Path) -> Iterator[DaskCluster]:
    """A scheduler and two workers on 127.0.0.1, on a free port; stopped at the end."""
    port = free_port()
    address = f'tcp://127.0.0.1:{port}'
    cmd = [_dask(), 'scheduler', '--host', '127.0.0.1', '--port', str(port), '--no-dashboard']
    with (log / 'scheduler.log').open('ab') as out:
        scheduler = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT)
    cluster = DaskCluster(address, scheduler, [], log)
    try:
        _wait_listening(port, scheduler, log / 'scheduler.log')
        cluster.workers = [start_worker(address, f'w{i}', log) for i in (1, 2)]
        yield cluster
    finally:
        for proc in [*cluster.workers, scheduler]:
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in [*cluster.workers, scheduler]:
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


@pytest.fixture(scope='session')
def shared_cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[DaskCluster]:
    """A cluster for the tests that leave it whole (its start costs seconds on a loaded machine)."""
    with start_cluster(tmp_path_factory.mktemp('dask')) as cluster:
        yield cluster


@pytest.fixture
def dask_cluster(tmp_path: Path) -> Iterator[DaskCluster]:
    """A cluster of the test's own (the test may kill its workers)."""
    with start_cluster(tmp_path) as cluster:
        yield cluster


def _wait_listening(port: int, proc: subprocess.Popen[bytes], log: Path) -> None:
    """Until the scheduler accepts connections (generous bound: only catches a hang)."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        assert proc.poll() is None, f'dask scheduler ended: {log.read_text(errors="replace")[-2000:]}'
        with socket.socket() as s:
            if s.connect_ex(('127.0.0.1', port)) == 0:
                return
        time.sleep(0.1)  # polling for the event, not a fixed wait
    pytest.fail(f'dask scheduler did not listen on {port}')
