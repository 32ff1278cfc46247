"""railtwin's CDR decoders give what rosbags' deserializer gives, or hand the message back.

Every message here is SYNTHETIC (random samples, random field lengths); rosbags is the
reference: the fast decoder must give the same block or odometry sample for every message it
takes, and return None (so that rosbags decides) for every message it does not take for certain.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from railtwin.bag import BagReader, BagWriter
from railtwin.bag.cdr_block import decode_block, encode_block
from railtwin.bag.cdr_odom import decode_odom
from railtwin.bag.codec import block_from_fields, block_from_msg, block_to_msg, odom_from_msg, odom_to_msg
from railtwin.bag.typestore import typestore
from railtwin.blocks import AccelBlock
from railtwin.errors import BagError
from railtwin.layout import AXES
from railtwin.odometry import OdomSample
from railtwin.topics import ACCEL_BLOCK_TYPE, ODOMETRY_TYPE, accel_topic, odom_topic


def _random_block(rng: np.random.Generator) -> AccelBlock:
    """A SYNTHETIC block whose strings and sequences have random lengths (every CDR padding)."""
    c = int(rng.integers(1, 7))
    n = int(rng.integers(0, 40))
    location = 'L' * int(rng.integers(1, 12)) + '/é' * int(rng.integers(0, 2))
    return AccelBlock(
        stamp_ns=int(rng.integers(0, 2**31 * 10**9)),
        location=location,
        sample_rate=float(rng.uniform(1.0, 1e5)),
        first_sample_index=int(rng.integers(0, 2**63)),
        channels=tuple(int(v) for v in rng.integers(0, 2**16, c)),
        axes=tuple(AXES[int(v)] for v in rng.integers(0, 3, c)),
        samples=rng.standard_normal((n, c)).astype(np.float32),
        unavailable_channels=tuple(int(v) for v in rng.integers(0, 2**16, int(rng.integers(0, 5)))),
    )


def _reference(data: bytes) -> AccelBlock:
    return block_from_msg(typestore().deserialize_cdr(data, ACCEL_BLOCK_TYPE))


def _fast(data: bytes) -> AccelBlock | None:
    fields = decode_block(data)
    return None if fields is None else block_from_fields(**fields)


def test_blocks_of_random_layouts_decode_as_rosbags_does() -> None:
    rng = np.random.default_rng(2026)
    for _ in range(300):
        block = _random_block(rng)
        data = bytes(typestore().serialize_cdr(block_to_msg(block), ACCEL_BLOCK_TYPE, little_endian=True))
        assert data == encode_block(block)
        fast = _fast(data)
        assert fast is not None
        assert fast.equals(_reference(data))
        assert fast.equals(block)  # and both are the block written


def test_a_changed_middle_is_parsed_again() -> None:
    """Two blocks of one location whose channel lists differ (the parse is cached per location)."""
    base = _random_block(np.random.default_rng(1))
    other = AccelBlock(
        stamp_ns=base.stamp_ns,
        location=base.location,
        sample_rate=base.sample_rate,
        first_sample_index=base.first_sample_index,
        channels=tuple(c ^ 1 for c in base.channels),
        axes=base.axes,
        samples=base.samples,
        unavailable_channels=(7, 8, 9),
    )
    for block in (base, other, base):
        fast = _fast(encode_block(block))
        assert fast is not None
        assert fast.equals(block)


def _odom_msg(rng: np.random.Generator) -> Any:
    msg = odom_to_msg(
        OdomSample(int(rng.integers(0, 2**31 * 10**9)), float(rng.normal()), float(rng.normal()))
    )
    msg.header.frame_id = 'o' * int(rng.integers(1, 10))
    msg.child_frame_id = 'b' * int(rng.integers(1, 10))
    msg.pose.covariance[:] = rng.normal(size=36)
    msg.twist.twist.linear.y = 99.0  # not the speed
    return msg


def test_odometry_decodes_as_rosbags_does() -> None:
    rng = np.random.default_rng(5)
    for _ in range(200):
        data = bytes(typestore().serialize_cdr(_odom_msg(rng), ODOMETRY_TYPE, little_endian=True))
        assert decode_odom(data) == odom_from_msg(typestore().deserialize_cdr(data, ODOMETRY_TYPE))


def test_what_the_decoders_do_not_take_for_certain_goes_back_to_rosbags() -> None:
    rng = np.random.default_rng(9)
    block = _random_block(rng)
    good = encode_block(block)
    big = bytes(typestore().serialize_cdr(block_to_msg(block), ACCEL_BLOCK_TYPE, little_endian=False))
    bad_utf8 = bytearray(good)
    bad_utf8[16] = 0xFF  # the first byte of frame_id
    for data in (big, good[:-1], good + bytes(8), bytes(bad_utf8), good[:10], b''):
        assert decode_block(data) is None
    odom = bytes(typestore().serialize_cdr(_odom_msg(rng), ODOMETRY_TYPE, little_endian=True))
    odom_big = bytes(typestore().serialize_cdr(_odom_msg(rng), ODOMETRY_TYPE, little_endian=False))
    for data in (odom_big, odom[:-8], odom + bytes(8), odom[:12]):
        assert decode_odom(data) is None


def test_inconsistent_fields_are_refused_as_by_the_reference() -> None:
    block = AccelBlock(1, 'floor/mid', 2000.0, 0, (1, 2), ('x', 'z'), np.zeros((3, 2), np.float32))
    msg = block_to_msg(block)
    msg.axes = ['x', 'q']
    data = bytes(typestore().serialize_cdr(msg, ACCEL_BLOCK_TYPE, little_endian=True))
    fields = decode_block(data)
    assert fields is not None
    with pytest.raises(BagError, match='unknown axis labels'):
        block_from_fields(**fields, topic='t')
    with pytest.raises(BagError, match='unknown axis labels'):
        block_from_msg(typestore().deserialize_cdr(data, ACCEL_BLOCK_TYPE), topic='t')


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_the_reader_gives_the_same_records_either_way(tmp_path: Path, storage: str) -> None:
    rng = np.random.default_rng(3)
    blocks = [_random_block(rng) for _ in range(20)]
    path = tmp_path / 'run'
    with BagWriter(path, storage=storage) as bag:  # type: ignore[arg-type]
        for k, b in enumerate(blocks):
            bag.write(accel_topic('measured', 'floor/mid'), ACCEL_BLOCK_TYPE, k * 1000, encode_block(b))
            bag.write_odom(odom_topic('measured'), OdomSample(k * 1000 + 1, 0.5 * k, 2.0))
    with BagReader(path) as reader:
        fast = list(reader.records())
        ref = list(reader.records(reference=True))
    assert [r[:3] for r in fast] == [r[:3] for r in ref]
    got_blocks = [r[3] for r in fast if isinstance(r[3], AccelBlock)]
    assert all(a.equals(b) for a, b in zip(got_blocks, blocks, strict=True))
    assert [r[3] for r in fast if isinstance(r[3], OdomSample)] == [
        r[3] for r in ref if isinstance(r[3], OdomSample)
    ]
