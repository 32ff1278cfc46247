"""Online calibration on a SYNTHETIC perturbed-model run streamed block by block."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from railtwin.bag.codec import block_from_msg, odom_from_msg
from railtwin.bag.reader import BagReader
from railtwin.calibration.online import OnlineCalibrator, fit_round
from railtwin.calibration.worker import FitWorker
from railtwin.dynamics import load_preset
from railtwin.errors import RailtwinError

from tests.railtwin.calibration.synthrun import Truth, write_run


def _stream(bag: Path, online: OnlineCalibrator) -> Iterator[None]:
    """Feed the bag's messages one by one; yield after each."""
    with BagReader(bag) as reader:
        for topic, _, _, msg in reader.messages():
            if topic == '/measured/odom':
                o = odom_from_msg(msg)
                online.odometry(o.stamp_ns, o.distance, o.speed)
            else:
                online.block(block_from_msg(msg, topic=topic))
            yield


def test_identified_values_settle_as_the_run_plays(tmp_path: Path) -> None:
    truth = Truth()
    bag = write_run(tmp_path / 'run', truth)
    online = OnlineCalibrator(load_preset('suspended_monorail'), every_s=10.0)
    rounds = []
    for _ in _stream(bag, online):
        got = online.update()
        if got is not None:
            rounds.append(got)
    assert len(rounds) >= 3
    assert online.dropped == 0
    last = rounds[-1]
    k, sigma = last.values['secondary.stiffness']
    assert abs(k - truth.k_secondary) <= 3 * sigma
    assert 'secondary.stiffness' in last.settled
    assert last.changes['secondary.stiffness'] == pytest.approx(k)
    assert last.radius == pytest.approx(truth.radius, rel=1e-3)
    # a settled out-of-roundness: each axle's amplitude with the phase fitted with it, in the keys
    # a twin holding it per axle adopts (Twin(per_axle=True))
    for axle, planted in zip(
        ('bogie1_axle1', 'bogie1_axle2', 'bogie2_axle1', 'bogie2_axle2'), truth.eccentricity, strict=True
    ):
        if f'excitation.oor.{axle}.amplitude' in last.settled:
            assert last.changes[f'excitation.oor.{axle}.amplitude'] == pytest.approx(planted, rel=0.1)
            assert f'excitation.oor.{axle}.phase' in last.changes
    assert any(k.startswith('excitation.oor.') for k in last.changes)
    # early rounds (one or two plateaus, no mode crossed yet) change nothing
    assert not rounds[0].changes
    assert set(last.as_dict()) >= {'changes', 'values', 'settled'}


def test_a_round_fitted_in_a_worker_process_gives_the_same_record(tmp_path: Path) -> None:
    """analysis_node fits in a spawned worker (FitWorker): the round's inputs and its fit cross processes."""
    bag = write_run(tmp_path / 'run', Truth())
    here = OnlineCalibrator(load_preset('suspended_monorail'), every_s=20.0)
    there = OnlineCalibrator(load_preset('suspended_monorail'), every_s=20.0)
    for _ in _stream(bag, here):
        pass
    for _ in _stream(bag, there):
        pass
    a, b = here.due(), there.due()
    assert a is not None
    assert b is not None
    worker = FitWorker()
    try:
        worker.submit(b)
        assert worker.busy
        with pytest.raises(RailtwinError, match='already being fitted'):
            worker.submit(b)
        deadline = time.monotonic() + 240.0  # only catches a hang
        while (done := worker.take()) is None and time.monotonic() < deadline:
            time.sleep(0.05)  # polling, as the node's poll does
        assert done is not None
        assert not worker.busy
        job, remote = done
        assert job is b
    finally:
        worker.close()
    local = fit_round(a)
    assert local is not None
    assert remote is not None
    assert remote[0] == local[0]  # the radius estimate
    mine, theirs = here.conclude(a, local), there.conclude(b, remote)
    assert mine is not None
    assert theirs is not None
    assert set(theirs.values) == set(mine.values)
    for key, value in theirs.values.items():  # an unidentified sigma is NaN on both sides
        assert value == pytest.approx(mine.values[key], rel=0, abs=0, nan_ok=True)
    assert 'secondary.stiffness' in theirs.values
