"""The cheap header reader agrees with full CDR deserialization."""

from __future__ import annotations

import numpy as np
import pytest
from railtwin.bag.cdr_block import encode_block
from railtwin.bag.codec import block_to_msg, serialize
from railtwin.bag.peek import peek_block
from railtwin.blocks import AccelBlock
from railtwin.errors import BagError
from railtwin.topics import ACCEL_BLOCK_TYPE


@pytest.mark.parametrize(
    ('location', 'first', 'n', 'unavailable'),
    [('floor/mid', 0, 200, ()), ('bogie1/axle1', 2**40 + 3, 1, (2,)), ('x', 7, 33, (1, 2, 3))],
)
def test_peek_matches_the_block(location: str, first: int, n: int, unavailable: tuple[int, ...]) -> None:
    b = AccelBlock(
        stamp_ns=1_234_567_890_123_456_789,
        location=location,
        sample_rate=1999.5,
        first_sample_index=first,
        channels=(3, 1),
        axes=('z', 'x'),
        samples=np.zeros((n, 2), np.float32),
        unavailable_channels=unavailable,
    )
    head = peek_block(serialize(block_to_msg(b), ACCEL_BLOCK_TYPE))
    assert head.stamp_ns == b.stamp_ns
    assert head.location == location
    assert head.sample_rate == b.sample_rate
    assert head.first_sample_index == first
    assert (head.n_channels, head.n_samples) == (2, n)


def test_peek_rejects_cut_messages() -> None:
    b = AccelBlock(0, 'floor/mid', 2000.0, 0, (1,), ('x',), np.zeros((10, 1), np.float32))
    data = serialize(block_to_msg(b), ACCEL_BLOCK_TYPE)
    for cut in (0, 3, 10, len(data) - 1):
        with pytest.raises(BagError):
            peek_block(data[:cut])


@pytest.mark.parametrize(
    ('location', 'channels', 'axes', 'unavailable', 'n'),
    [
        ('floor/mid', (31, 32, 33), ('x', 'y', 'z'), (), 200),
        ('bogie1/axle1', (3,), ('z',), (1, 2), 1),
        ('ab', (1, 2), ('x', 'y'), (3,), 17),
        ('bogie2/air_spring_right', (30,), ('z',), (28, 29), 0),
    ],
)
def test_fast_encoder_matches_rosbags_byte_for_byte(
    location: str, channels: tuple[int, ...], axes: tuple[str, ...], unavailable: tuple[int, ...], n: int
) -> None:
    b = AccelBlock(
        stamp_ns=1_767_225_600_123_456_789,
        location=location,
        sample_rate=2000.0,
        first_sample_index=2**33 + 5,
        channels=channels,
        axes=axes,  # type: ignore[arg-type]
        samples=np.random.default_rng(n).standard_normal((n, len(channels))).astype(np.float32),
        unavailable_channels=unavailable,
    )
    assert encode_block(b) == serialize(block_to_msg(b), ACCEL_BLOCK_TYPE)
