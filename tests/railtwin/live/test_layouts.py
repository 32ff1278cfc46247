"""The shipped Foxglove and PlotJuggler layouts load the way the apps would, and plot what we publish.

- Foxglove: every panel's type and configuration keys are checked against Foxglove's own typed
  panel schema as the foxglove-sdk package ships it (``foxglove.layouts``, generated from the
  app's layout schema), so a misspelt key or panel type (which the app silently ignores) fails.
- PlotJuggler: the structure its layout loader reads (tabs, dock areas, plots, curves) and the
  state of its ROS 2 topic subscriber plugin (``selected_topics``), as in its
  ``DataStreamROS2::xmlLoadState``.
- Both: every topic is one the session publishes, and every field a message path names exists
  in that topic's message definition (read from the ROS type store with our own messages).
"""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest
from railtwin.analysis.config import HIGH_BAND, LOW_BAND
from railtwin.bag.typestore import typestore
from railtwin.layout import load_layout
from railtwin.topics import (
    COMPARISON_TOPIC,
    COMPARISON_TYPE,
    DETECTION_TOPIC,
    DETECTION_TYPE,
    DIAGNOSTICS_TOPIC,
    IMAGE_TYPE,
    ODOMETRY_TYPE,
    SOURCES,
    SPECTRUM_TOPIC,
    SPECTRUM_TYPE,
    SPEED_MAP_TOPIC,
    VECTOR3_STAMPED_TYPE,
    odom_topic,
    spectrogram_topic,
    spectrum_topic,
    trace_topic,
)

fl = pytest.importorskip('foxglove.layouts')

LAYOUTS = Path(__file__).resolve().parents[3] / 'ros_ws' / 'src' / 'railtwin_ros' / 'layouts'


def _published() -> dict[str, str]:
    """Every topic of a session a viewer may plot, with its message type.

    The per-channel spectra are Foxglove channels of live_view (its band) and, with analysis_node's
    ``split_spectra``, ROS topics.
    """
    layout = load_layout()
    topics = {
        SPECTRUM_TOPIC: SPECTRUM_TYPE,
        SPEED_MAP_TOPIC: IMAGE_TYPE,
        DETECTION_TOPIC: DETECTION_TYPE,
        COMPARISON_TOPIC: COMPARISON_TYPE,
        DIAGNOSTICS_TOPIC: 'diagnostic_msgs/msg/DiagnosticArray',
    }
    for src in SOURCES:
        topics[odom_topic(src)] = ODOMETRY_TYPE
        topics[spectrogram_topic(src)] = IMAGE_TYPE
        for loc in layout.locations:
            topics[trace_topic(src, loc)] = VECTOR3_STAMPED_TYPE
        for band in (LOW_BAND, HIGH_BAND):
            for ch in layout.channels:
                if band.covers(ch.location):
                    topics[spectrum_topic(src, ch.location, ch.axis, band.name)] = SPECTRUM_TYPE
    return topics


def _field_exists(msgtype: str, fields: list[str]) -> bool:
    """Whether a path of field names (array slices stripped) exists under ``msgtype``."""
    store = typestore()
    for name in fields:
        _consts, defs = store.fielddefs[msgtype]
        kinds: dict[str, Any] = dict(defs)
        if name not in kinds:
            return False
        node, details = kinds[name]
        # rosbags: (NAME, 'pkg/msg/T'), (BASE, ('float64', 0)), (SEQUENCE|ARRAY, ((kind, type), size))
        if node.name in {'ARRAY', 'SEQUENCE'}:
            node, details = details[0]
        msgtype = details if node.name == 'NAME' else ''
        if not msgtype and name != fields[-1]:
            return False  # a primitive with fields below it
    return True


def _split_path(path: str, topics: set[str]) -> tuple[str, list[str]]:
    """Foxglove message path ``/a/b.c.d[:]`` -> (``/a/b``, ``['c', 'd']``); the topic is the longest
    published prefix (topic names hold no dots, fields are joined by dots)."""
    topic, _, rest = path.partition('.')
    assert topic in topics, f'{path}: topic {topic} is not published'
    return topic, [re.sub(r'\[.*?\]', '', f) for f in rest.split('.') if f]


def _keys(model: Any) -> set[str]:
    return set(model._to_dict())  # the SDK's own camelCase keys of the schema


#: Panel types of the shipped layout -> the SDK's config model and its nested models by key.
PANELS: dict[str, tuple[Any, dict[str, Any]]] = {
    'Plot': (fl.PlotConfig(), {'paths': fl.PlotSeries()}),
    'Image': (fl.ImageConfig(), {'imageMode': fl.ImageModeConfig()}),
    'RawMessages': (fl.RawMessagesConfig(), {}),
    'DiagnosticsSummary': (fl.DiagnosticsSummaryConfig(), {}),
}


def _panel_type(panel_id: str) -> str:
    return panel_id.split('!', 1)[0]


def test_foxglove_layout_matches_the_apps_panel_schema() -> None:
    doc = json.loads((LAYOUTS / 'railtwin.foxglove.json').read_text())
    assert set(doc) >= {'configById', 'layout'}

    def ids(node: object) -> set[str]:
        if isinstance(node, str):
            return {node}
        assert isinstance(node, dict)
        assert node['direction'] in {'row', 'column'}
        assert 0 < node['splitPercentage'] < 100
        return ids(node['first']) | ids(node['second'])

    assert ids(doc['layout']) == set(doc['configById'])  # every panel placed, none missing
    sdk_types = {
        cls()._to_dict()['panelType']
        for cls in (fl.PlotPanel, fl.ImagePanel, fl.RawMessagesPanel, fl.DiagnosticsSummaryPanel)
    }
    for panel_id, config in doc['configById'].items():
        kind = _panel_type(panel_id)
        assert kind in sdk_types, f'{panel_id}: {kind} is not a Foxglove panel type'
        model, nested = PANELS[kind]
        # The app's export keeps a panel's own title in its config as foxglovePanelTitle.
        keys = _keys(model) | {'foxglovePanelTitle'}
        assert set(config) <= keys, f'{panel_id}: unknown keys {set(config) - keys}'
        for key, sub in nested.items():
            items = config.get(key, [])
            for item in items if isinstance(items, list) else [items]:
                assert set(item) <= _keys(sub), f'{panel_id}.{key}: unknown keys {set(item) - _keys(sub)}'


def test_foxglove_layout_plots_fields_that_exist() -> None:
    doc = json.loads((LAYOUTS / 'railtwin.foxglove.json').read_text())
    published = _published()
    paths = [
        (pid, p['value'])
        for pid, c in doc['configById'].items()
        if _panel_type(pid) == 'Plot'
        for p in c['paths']
    ]
    assert len(paths) >= 10
    for pid, path in paths:
        topic, fields = _split_path(path, set(published))
        assert _field_exists(published[topic], fields), f'{pid}: {path}: no such field in {published[topic]}'
    by_kind = {_panel_type(pid): c for pid, c in doc['configById'].items()}
    assert by_kind['Image']['imageMode']['imageTopic'] == spectrogram_topic('measured')
    assert published[by_kind['RawMessages']['topicPath']] == DETECTION_TYPE
    assert by_kind['DiagnosticsSummary']['topicToRender'] == DIAGNOSTICS_TOPIC


def test_the_field_check_catches_a_wrong_field() -> None:
    assert _field_exists(VECTOR3_STAMPED_TYPE, ['vector', 'z'])
    assert _field_exists(SPECTRUM_TYPE, ['amplitude'])
    assert _field_exists(ODOMETRY_TYPE, ['twist', 'twist', 'linear', 'x'])
    assert not _field_exists(VECTOR3_STAMPED_TYPE, ['vector', 'w'])
    assert not _field_exists(SPECTRUM_TYPE, ['speed_kmh'])
    assert not _field_exists(SPECTRUM_TYPE, ['rms', 'x'])  # below a number


def test_plotjuggler_layout_loads_as_its_loader_reads_it() -> None:
    root = ET.parse(LAYOUTS / 'railtwin.plotjuggler.xml').getroot()  # noqa: S314  # our own file
    assert root.tag == 'root'
    tabs = root.findall('./tabbed_widget/Tab')
    assert tabs
    plots = [p for tab in tabs for p in tab.iter('plot')]
    assert plots
    for plot in plots:
        assert plot.get('mode') == 'TimeSeries'
        assert plot.findall('curve')
    (plugin,) = [p for p in root.findall('./Plugins/plugin') if p.get('ID') == 'ROS2 Topic Subscriber']
    assert plugin.find('use_header_stamp').get('value') == 'true'  # type: ignore[union-attr]  # record time
    subscribed = {t.get('name') or '' for t in plugin.findall('./selected_topics/topic')}
    published = _published()
    assert subscribed <= set(published), subscribed - set(published)
    for curve in root.iter('curve'):
        name = curve.get('name') or ''
        # PlotJuggler's ROS 2 parser names a series <topic>/<field>/<field>...
        topic = max((t for t in subscribed if name.startswith(t + '/')), key=len, default='')
        assert topic, f'{name}: not on a subscribed topic'
        fields = name[len(topic) + 1 :].split('/')
        assert _field_exists(published[topic], fields), f'{name}: no such field in {published[topic]}'
