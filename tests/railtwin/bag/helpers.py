"""Synthetic blocks for the bag tests (labelled synthetic: random noise, not measurements)."""

from __future__ import annotations

import numpy as np
from railtwin.bag.codec import block_to_msg, serialize
from railtwin.blocks import AccelBlock
from railtwin.topics import ACCEL_BLOCK_TYPE

T0 = 1_700_000_000_000_000_000
RATE = 2000.0


def block(first: int, n: int = 200, *, location: str = 'floor/mid', seed: int = 0) -> AccelBlock:
    rng = np.random.default_rng(seed + first)
    noise = rng.standard_normal((n, 3))  # synthetic
    return AccelBlock.in_stream(T0, RATE, first, location, ((31, 32, 33), ('x', 'y', 'z')), samples=noise)


def cdr(b: AccelBlock) -> bytes:
    return serialize(block_to_msg(b), ACCEL_BLOCK_TYPE)
