"""Bag input and output on rosbags (rosbag2: MCAP and sqlite3), free of ROS."""

from __future__ import annotations

from railtwin.bag.reader import BagReader
from railtwin.bag.writer import BagWriter, Storage

__all__ = ['BagReader', 'BagWriter', 'Storage']
