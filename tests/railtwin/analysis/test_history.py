"""The time history: envelope per bucket with bounded memory (synthetic signals)."""

from __future__ import annotations

import numpy as np
from railtwin.analysis.history import TimeHistory
from railtwin.blocks import AccelBlock
from railtwin.odometry import OdomSample


def _block(i: int, n: int, fs: float, value: np.ndarray) -> AccelBlock:
    return AccelBlock(
        stamp_ns=round(i * n / fs * 1e9), location='floor/mid', sample_rate=fs, first_sample_index=i * n,
        channels=(33,), axes=('z',), samples=value.reshape(-1, 1).astype(np.float32),
    )  # fmt: skip


def test_envelope_of_a_sine_and_the_speed_trace() -> None:
    fs, n = 2000.0, 200
    hist = TimeHistory(bucket_s=0.5)
    t = np.arange(20 * n) / fs  # 2 s of a 5 Hz sine of amplitude 2 (synthetic)
    x = 2.0 * np.sin(2 * np.pi * 5 * t)
    for i in range(20):
        hist.add_block('measured', _block(i, n, fs, x[i * n : (i + 1) * n]))
        hist.add_odom('measured', OdomSample(round(i * 0.1e9), 0.0, 5.0))
    env = hist.envelope('measured', 'floor/mid')
    assert env is not None
    assert env.t.tolist() == [0.0, 0.5, 1.0, 1.5]
    np.testing.assert_allclose(env.hi[:, 0], 2.0, rtol=1e-3)
    np.testing.assert_allclose(env.lo[:, 0], -2.0, rtol=1e-3)
    np.testing.assert_allclose(env.rms[:, 0], 2 / np.sqrt(2), rtol=1e-3)
    speed = hist.speed('measured')
    assert speed is not None
    np.testing.assert_allclose(speed[1], 5.0)


def test_a_long_run_merges_buckets_and_keeps_the_extremes() -> None:
    fs, n = 100.0, 100
    hist = TimeHistory(bucket_s=1.0, max_buckets=8)
    for i in range(40):  # 40 s at 1 s buckets: merged to 8 s buckets (5 of them)
        value = np.full(n, float(i))
        value[0] = -1.0 if i == 17 else value[0]
        hist.add_block('measured', _block(i, n, fs, value))
    env = hist.envelope('measured', 'floor/mid')
    assert env is not None
    assert len(env.t) <= 8
    assert env.t[1] - env.t[0] == 8.0
    assert env.hi[-1, 0] == 39.0
    assert env.lo[2, 0] == -1.0  # the dip at 17 s lies in the 16-24 s bucket


def test_blocks_across_bucket_edges_with_nan_samples() -> None:
    """Each bucket's min, max and RMS are those of its samples, whatever the block cut (synthetic)."""
    fs, n, c = 1000.0, 70, 3  # 70-sample blocks: every block edge falls inside a 0.25 s bucket
    rng = np.random.default_rng(4)
    x = rng.standard_normal((40 * n, c))
    x[rng.integers(0, x.shape[0], 30), rng.integers(0, c, 30)] = np.nan
    hist = TimeHistory(bucket_s=0.25)
    for i in range(40):
        hist.add_block(
            'measured',
            AccelBlock(
                stamp_ns=round(i * n / fs * 1e9), location='floor/mid', sample_rate=fs,
                first_sample_index=i * n, channels=(31, 32, 33), axes=('x', 'y', 'z'),
                samples=x[i * n : (i + 1) * n].astype(np.float32),
            ),
        )  # fmt: skip
    env = hist.envelope('measured', 'floor/mid')
    assert env is not None
    x32 = x.astype(np.float32).astype(np.float64)
    per = 250  # samples per bucket
    buckets = [x32[k : k + per] for k in range(0, x32.shape[0], per)]
    np.testing.assert_array_equal(env.lo, [np.nanmin(b, axis=0) for b in buckets])
    np.testing.assert_array_equal(env.hi, [np.nanmax(b, axis=0) for b in buckets])
    rms = [np.sqrt(np.nansum(b * b, axis=0) / b.shape[0]) for b in buckets]
    np.testing.assert_allclose(env.rms, rms, rtol=1e-12)
