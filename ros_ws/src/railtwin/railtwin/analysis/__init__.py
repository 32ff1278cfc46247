"""The analysis core: streaming spectra, signature detectors, measured-vs-twin comparison.

ROS-free: a node feeds :class:`~railtwin.blocks.AccelBlock` and
:class:`~railtwin.odometry.OdomSample` records to an ``Analyzer`` and publishes what its
``poll`` returns; ``railtwin analyze`` does the same from a bag.
"""

from __future__ import annotations

from railtwin.analysis.config import DEFAULT_TRACK_SPACINGS, AnalysisConfig, BandConfig, DetectorConfig
from railtwin.analysis.findings import Finding, FindingKind, FindingState

__all__ = [
    'DEFAULT_TRACK_SPACINGS',
    'AnalysisConfig',
    'BandConfig',
    'DetectorConfig',
    'Finding',
    'FindingKind',
    'FindingState',
]
