"""Analysis records of the core as ``railtwin_msgs`` messages."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from railtwin.analysis.compare import ComparisonRow
from railtwin.analysis.findings import Finding
from railtwin.analysis.impulses import ImpulseEvent
from railtwin.analysis.window import ChannelSpectrum
from railtwin_msgs.msg import ComparisonRow as RowMsg
from railtwin_msgs.msg import Detection, Impulse, Spectrum
from railtwin_ros.convert import time_msg


def _fill(msg: Any, record: object, kind: Callable[[Any], Any], *names: str) -> None:
    """``msg.<name> = kind(record.<name>)`` for the message fields named as the record's."""
    for name in names:
        setattr(msg, name, kind(getattr(record, name)))


def spectrum_msg(s: ChannelSpectrum) -> Spectrum:
    """A ``Spectrum`` message of one channel's window."""
    msg = Spectrum()
    msg.header.stamp = time_msg(s.stamp_ns)
    msg.header.frame_id = s.location
    msg.channel = int(s.channel)
    msg.decimated = bool(s.decimated)
    _fill(msg, s, str, 'source', 'axis', 'band')
    _fill(msg, s, _float32_array, 'frequencies', 'psd', 'amplitude')
    _fill(
        msg,
        s,
        float,
        'window_length',
        'frequency_resolution',
        'speed',
        'dominant_frequency',
        'dominant_amplitude',
        'wavelength',
        'rms',
    )
    return msg


def detection_msg(f: Finding) -> Detection:
    """A ``Detection`` message of a finding."""
    msg = Detection()
    msg.header.stamp = time_msg(f.stamp_ns)
    msg.kind = f.kind_code
    msg.kind_name = f.kind
    msg.state = f.state_code
    msg.channels = np.asarray(f.channels, dtype=np.uint16)
    msg.evidence_windows = int(f.evidence_windows)
    _fill(msg, f, str, 'label', 'source', 'mode_kind', 'summary')
    _fill(
        msg,
        f,
        float,
        'frequency',
        'wavelength',
        'order',
        'speed_min',
        'speed_max',
        'confidence',
        'mode_frequency',
    )
    return msg


def impulse_msg(e: ImpulseEvent) -> Impulse:
    """An ``Impulse`` message of one blow."""
    msg = Impulse()
    msg.header.stamp = time_msg(e.stamp_ns)
    msg.header.frame_id = e.location
    msg.channel = int(e.channel)
    msg.seen_at = list(e.seen_at)
    msg.summary = e.sentence()
    _fill(msg, e, str, 'source', 'axis', 'kind')
    _fill(msg, e, float, 'peak', 'crest')
    msg.duration = float(e.duration_s)
    msg.distance = float(e.distance_m)
    msg.speed = float(e.speed_mps)
    return msg


def row_msg(r: ComparisonRow) -> RowMsg:
    """A ``ComparisonRow`` message (its fields are named as the row's)."""
    msg = RowMsg()
    _fill(msg, r, int, 'channel', 'windows')
    _fill(msg, r, str, 'location', 'axis', 'status')
    _fill(
        msg,
        r,
        float,
        'speed_low',
        'speed_high',
        'measured_dominant_frequency',
        'twin_dominant_frequency',
        'frequency_difference',
        'amplitude_ratio',
        'measured_rms',
        'twin_rms',
        'rms_ratio',
        'coherence',
    )
    return msg


def _float32_array(values: Any) -> Any:
    return np.asarray(values, dtype=np.float32)
