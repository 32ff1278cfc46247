"""Bag input and output (rosbag2: MCAP and sqlite3), free of ROS.

- :class:`BagWriter` / :class:`BagReader`: whole bags of blocks and odometry (import, tools).
- :class:`McapBagWriter`: streaming MCAP writer on the ``mcap`` package (chunks, zstd, CRCs).
- :class:`Recorder`: the record node's core; :func:`recover` salvages a cut recording.
- :class:`Player`: the replay node's core (scheduling, rate, pause, loop, clock).
"""

from __future__ import annotations

from railtwin.bag.mcap_writer import McapBagWriter
from railtwin.bag.peek import BlockHeader, peek_block
from railtwin.bag.player import Event, Player, PlayerOptions
from railtwin.bag.reader import BagReader
from railtwin.bag.recorder import Recorder
from railtwin.bag.recover import RecoverReport, recover
from railtwin.bag.writer import BagWriter, Storage

__all__ = [
    'BagReader',
    'BagWriter',
    'BlockHeader',
    'Event',
    'McapBagWriter',
    'Player',
    'PlayerOptions',
    'Recorder',
    'RecoverReport',
    'Storage',
    'peek_block',
    'recover',
]
