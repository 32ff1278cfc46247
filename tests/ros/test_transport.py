"""Blocks cross process boundaries over DDS: every sample arrives, in order, correctly stamped.

Both nodes are real executables from the colcon install tree; the stream is the SYNTHETIC
test signal of ``synthetic_source``.
"""

from __future__ import annotations

import pytest

from tests.conftest import RosRun, last_json

LOCATIONS = 13


@pytest.mark.ros
@pytest.mark.parametrize('rate', [1.0, 10.0])
def test_every_block_arrives_in_order_with_consistent_stamps(ros: RosRun, rate: float) -> None:
    duration = 2.0 if rate == 1.0 else 10.0
    samples = round(duration * 2000)
    monitor = ros.start('railtwin_ros', 'topic_monitor', source='sim', expect_samples=samples, quiet=True)
    source = ros.start('railtwin_ros', 'synthetic_source', duration=duration, rate=rate, min_subscribers=1)
    ros.finish(source)
    summary = last_json(ros.finish(monitor))
    assert summary['silent_topics'] == []
    topics = summary['topics']
    assert isinstance(topics, dict)
    assert len(topics) == LOCATIONS
    for counts in topics.values():
        assert counts['samples'] == samples
        assert counts['lost_samples'] == 0
        assert counts['repeated_blocks'] == 0
        assert counts['stamp_errors'] == 0
        assert counts['next_index'] == samples
