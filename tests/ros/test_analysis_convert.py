"""analysis_node's messages carry every field of the core's records, each with its own value."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest
from railtwin.analysis.compare import ComparisonRow
from railtwin.analysis.findings import Finding
from railtwin.analysis.impulses import ImpulseEvent
from railtwin.analysis.window import ChannelSpectrum

# Generated messages and rclpy come from the colcon install tree (make test sources it).
convert = pytest.importorskip('railtwin_analysis.convert')

#: Record fields that travel under another name or in the header.
RENAMED = {'kind', 'state', 'stamp_ns', 'location'}


def _distinct(record_type: type, **given: Any) -> Any:
    """A record whose every number, text and array differs from the others (0.5 + k, 'v<k>')."""
    values: dict[str, Any] = {}
    for k, f in enumerate(dataclasses.fields(record_type)):
        kind = str(f.type)
        if f.name in given:
            values[f.name] = given[f.name]
        elif kind == 'float':
            values[f.name] = 0.5 + k
        elif kind == 'int':
            values[f.name] = k
        elif kind == 'bool':
            values[f.name] = True
        elif kind == 'str':
            values[f.name] = f'v{k}'
        elif kind.startswith('npt.NDArray'):
            values[f.name] = np.arange(3, dtype=np.float32) + k
        elif kind.startswith('tuple[int'):
            values[f.name] = (k, k + 1)
    return record_type(**values)


def _unmatched(msg: Any, record: Any) -> set[str]:
    """The message fields not named as a record field; each other one must hold the record's value."""
    others = set()
    for name in msg.get_fields_and_field_types():
        if name in RENAMED or not hasattr(record, name):
            others.add(name)
            continue
        held, want = getattr(msg, name), getattr(record, name)
        if isinstance(want, np.ndarray | tuple):
            np.testing.assert_array_equal(np.asarray(held), np.asarray(want), err_msg=name)
        else:
            assert held == want, name
    return others


def test_a_comparison_row_message_holds_every_field_of_the_row() -> None:
    row = _distinct(ComparisonRow, status='ok')
    msg = convert.row_msg(row)
    assert _unmatched(msg, row) == {'location'}
    assert msg.location == row.location


def test_a_detection_message_holds_every_field_of_the_finding() -> None:
    finding = _distinct(Finding, kind='resonance', state='cleared')
    msg = convert.detection_msg(finding)
    assert _unmatched(msg, finding) == {'header', 'kind', 'kind_name', 'state'}
    assert (msg.kind, msg.kind_name, msg.state) == (finding.kind_code, 'resonance', finding.state_code)
    assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == finding.stamp_ns


def test_a_spectrum_message_holds_every_field_of_the_spectrum() -> None:
    spectrum = _distinct(ChannelSpectrum)
    msg = convert.spectrum_msg(spectrum)
    assert _unmatched(msg, spectrum) == {'header'}
    assert msg.header.frame_id == spectrum.location
    assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == spectrum.stamp_ns


def test_an_impulse_message_holds_every_field_of_the_blow() -> None:
    blow = _distinct(ImpulseEvent, axis='y', seen_at=('bogie1/frame', 'bogie2/frame'))
    msg = convert.impulse_msg(blow)
    assert _unmatched(msg, blow) == {'header', 'kind', 'duration', 'distance', 'speed', 'summary'}
    assert (msg.duration, msg.distance, msg.speed) == (blow.duration_s, blow.distance_m, blow.speed_mps)
    assert msg.kind == blow.kind
    assert 'guide or stable wheel' in msg.kind
    assert msg.summary == blow.sentence()
    assert msg.header.frame_id == blow.location
    assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == blow.stamp_ns
