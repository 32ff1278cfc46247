"""Blocks of accelerometer samples: the core's ROS-free form of ``railtwin_msgs/AccelBlock``.

Time convention: integer nanoseconds on the wire and in bags (``stamp_ns``), seconds
inside the models. A stream is a sequence of contiguous blocks; block ``k + 1`` starts at
sample ``first_sample_index + n_samples`` of block ``k``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from railtwin.errors import RailtwinError
from railtwin.layout import Axis, Layout

NS_PER_S = 1_000_000_000


@dataclass(frozen=True, eq=False)
class AccelBlock:
    """Consecutive samples of one sensor location.

    Attributes:
        stamp_ns: Time of the first sample (ns).
        location: Sensor location (the message's ``header.frame_id``).
        sample_rate: Sampling rate (Hz).
        first_sample_index: Index of the first sample since the stream started.
        channels: Test-layout channel number of each column.
        axes: Vehicle axis of each column.
        samples: Acceleration (m/s^2), float32, shape (n_samples, n_columns).
        unavailable_channels: Channels of this location the stream does not carry.
    """

    stamp_ns: int
    location: str
    sample_rate: float
    first_sample_index: int
    channels: tuple[int, ...]
    axes: tuple[Axis, ...]
    samples: npt.NDArray[np.float32]
    unavailable_channels: tuple[int, ...] = field(default=())

    def __post_init__(self) -> None:
        """Check the shape and the metadata once, where the block is made."""
        if self.samples.ndim != 2 or self.samples.shape[1] != len(self.channels):  # noqa: PLR2004
            msg = (
                f'block of {self.location}: samples of shape {self.samples.shape} do not match '
                f'{len(self.channels)} channels'
            )
            raise RailtwinError(msg)
        if len(self.axes) != len(self.channels):
            msg = f'block of {self.location}: {len(self.axes)} axes for {len(self.channels)} channels'
            raise RailtwinError(msg)
        if not self.sample_rate > 0:
            msg = f'block of {self.location}: sample rate {self.sample_rate} Hz must be > 0'
            raise RailtwinError(msg)
        if self.first_sample_index < 0:
            msg = f'block of {self.location}: first sample index {self.first_sample_index} < 0'
            raise RailtwinError(msg)

    @classmethod
    def in_stream(
        cls,
        start_ns: int,
        sample_rate: float,
        first_sample_index: int,
        location: str,
        columns: tuple[tuple[int, ...], tuple[Axis, ...]],
        *,
        samples: npt.ArrayLike,
    ) -> AccelBlock:
        """The block from sample ``first_sample_index`` on of a stream whose sample 0 is at ``start_ns``.

        ``columns`` are the (channels, axes) of the location (:func:`railtwin.layout.columns_of`).
        Its stamp is that sample's (:func:`sample_stamp_ns`); the samples are stored as float32.
        """
        stamp = sample_stamp_ns(start_ns, first_sample_index, sample_rate)
        values = np.asarray(samples, dtype=np.float32)
        return cls(stamp, location, sample_rate, first_sample_index, *columns, values)

    @property
    def n_samples(self) -> int:
        """Number of samples (rows)."""
        return int(self.samples.shape[0])

    @property
    def next_index(self) -> int:
        """First sample index of the block that follows this one."""
        return self.first_sample_index + self.n_samples

    @property
    def stamp_s(self) -> float:
        """Time of the first sample (s)."""
        return self.stamp_ns / NS_PER_S

    def sample_times_ns(self) -> npt.NDArray[np.int64]:
        """Time of every sample (ns)."""
        return sample_stamps_ns(self.stamp_ns, np.arange(self.n_samples), self.sample_rate)

    def column(self, channel: int) -> npt.NDArray[np.float32]:
        """The samples of one channel (m/s^2)."""
        try:
            j = self.channels.index(channel)
        except ValueError:
            msg = f'block of {self.location} has no channel {channel}'
            raise RailtwinError(msg) from None
        return self.samples[:, j]

    def equals(self, other: AccelBlock) -> bool:
        """True when both blocks carry the same metadata and bit-identical samples."""
        return (
            self.stamp_ns == other.stamp_ns
            and self.location == other.location
            and self.sample_rate == other.sample_rate
            and self.first_sample_index == other.first_sample_index
            and self.channels == other.channels
            and self.axes == other.axes
            and self.unavailable_channels == other.unavailable_channels
            and np.array_equal(self.samples, other.samples)
        )


def stamp_parts(stamp_ns: int) -> tuple[int, int]:
    """(sec, nanosec) of a ``builtin_interfaces/Time`` for a stamp in ns (nanosec in 0..1e9-1)."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    return sec, nanosec


def stamp_from_parts(sec: int, nanosec: int) -> int:
    """The stamp (ns) of a ``builtin_interfaces/Time``'s sec and nanosec."""
    return int(sec) * NS_PER_S + int(nanosec)


def samples_to_ns(count: int, sample_rate: float) -> int:
    """Duration of ``count`` sample periods (ns), rounded to the nanosecond."""
    return round(count * NS_PER_S / sample_rate)


def ns_to_samples(duration_ns: int, sample_rate: float) -> int:
    """The number of sample periods nearest to ``duration_ns``."""
    return round(duration_ns * sample_rate / NS_PER_S)


def sample_stamp_ns(start_ns: int, index: int, sample_rate: float) -> int:
    """Stamp of sample ``index`` of a stream whose sample 0 is at ``start_ns`` (ns).

    The one formula for sample stamps (blocks, the analysis streams, the twin's clock):
    computed from the index, never accumulated, so that stamps do not drift.
    """
    return start_ns + samples_to_ns(index, sample_rate)


def sample_stamps_ns(
    start_ns: int, indices: npt.NDArray[np.integer], sample_rate: float
) -> npt.NDArray[np.int64]:
    """:func:`sample_stamp_ns` of many indices at once (both round half to even)."""
    offsets = np.round(indices.astype(np.float64) * NS_PER_S / sample_rate)
    return start_ns + offsets.astype(np.int64)


def columns_of(layout: Layout, location: str) -> tuple[tuple[int, ...], tuple[Axis, ...]]:
    """Channel numbers and axes of a location, in layout order."""
    chans = layout.at(location)
    return tuple(c.number for c in chans), tuple(c.axis for c in chans)
