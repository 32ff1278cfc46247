"""Analysis records of the core as ``railtwin_msgs`` messages."""

from __future__ import annotations

import numpy as np
from railtwin.analysis.compare import ComparisonRow
from railtwin.analysis.findings import Finding
from railtwin.analysis.window import ChannelSpectrum
from railtwin_msgs.msg import ComparisonRow as RowMsg
from railtwin_msgs.msg import Detection, Spectrum
from railtwin_ros.convert import time_msg


def spectrum_msg(s: ChannelSpectrum) -> Spectrum:
    """A ``Spectrum`` message of one channel's window."""
    msg = Spectrum()
    msg.header.stamp = time_msg(s.stamp_ns)
    msg.header.frame_id = s.location
    msg.source = s.source
    msg.channel = int(s.channel)
    msg.axis = s.axis
    msg.band = s.band
    msg.window_length = float(s.window_length)
    msg.frequency_resolution = float(s.frequency_resolution)
    msg.speed = float(s.speed)
    msg.decimated = bool(s.decimated)
    msg.frequencies = np.asarray(s.frequencies, dtype=np.float32)
    msg.psd = np.asarray(s.psd, dtype=np.float32)
    msg.amplitude = np.asarray(s.amplitude, dtype=np.float32)
    msg.dominant_frequency = float(s.dominant_frequency)
    msg.dominant_amplitude = float(s.dominant_amplitude)
    msg.wavelength = float(s.wavelength)
    msg.rms = float(s.rms)
    return msg


def detection_msg(f: Finding) -> Detection:
    """A ``Detection`` message of a finding."""
    msg = Detection()
    msg.header.stamp = time_msg(f.stamp_ns)
    msg.kind = f.kind_code
    msg.kind_name = f.kind
    msg.label = f.label
    msg.state = f.state_code
    msg.source = f.source
    msg.frequency = float(f.frequency)
    msg.wavelength = float(f.wavelength)
    msg.order = float(f.order)
    msg.speed_min = float(f.speed_min)
    msg.speed_max = float(f.speed_max)
    msg.channels = np.asarray(f.channels, dtype=np.uint16)
    msg.confidence = float(f.confidence)
    msg.evidence_windows = int(f.evidence_windows)
    msg.mode_kind = f.mode_kind
    msg.mode_frequency = float(f.mode_frequency)
    msg.summary = f.summary
    return msg


def row_msg(r: ComparisonRow) -> RowMsg:
    """A ``ComparisonRow`` message."""
    msg = RowMsg()
    msg.channel = int(r.channel)
    msg.location = r.location
    msg.axis = r.axis
    msg.speed_low = float(r.speed_low)
    msg.speed_high = float(r.speed_high)
    msg.measured_dominant_frequency = float(r.measured_dominant_frequency)
    msg.twin_dominant_frequency = float(r.twin_dominant_frequency)
    msg.frequency_difference = float(r.frequency_difference)
    msg.amplitude_ratio = float(r.amplitude_ratio)
    msg.measured_rms = float(r.measured_rms)
    msg.twin_rms = float(r.twin_rms)
    msg.rms_ratio = float(r.rms_ratio)
    msg.coherence = float(r.coherence)
    msg.windows = int(r.windows)
    msg.status = r.status
    return msg
