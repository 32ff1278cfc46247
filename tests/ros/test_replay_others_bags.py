"""The replay node plays bags that other projects wrote: rosbag2's own test bags, MCAP and sqlite3.

The bags live in ``shared/testdata/rosbag2-resources`` beside the clone (see its README). For
each playable bag, a subscriber in the test process receives, per topic, exactly the messages
the file holds: the same count, in the recorded order, byte for byte (so every stamp and field
inside them too), under the remapped name where one is given. Service-event topics are skipped
with a warning; what cannot be replayed (no metadata, a serialization that is not CDR, a Git
LFS pointer, a topic that cannot play, a bag whose file gives fewer messages than it lists)
ends with exit 2 and one error line that names the bag.

Real processes over DDS from the colcon install tree, in the test's own domain.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import pytest
from railtwin.bag import BagReader
from railtwin_ros.msgtypes import message_class
from railtwin_ros.qos import stream_qos
from rclpy.node import Node

from tests.conftest import RosRun
from tests.railtwin.bag.test_others_bags import TESTDATA
from tests.ros.conftest import spin_until

pytestmark = pytest.mark.skipif(TESTDATA is None, reason='shared/testdata is not beside the clone')

BAGS = TESTDATA / 'rosbag2-resources' if TESTDATA else Path('/nonexistent')
#: Output names of some bag topics (the replay's ``remap``).
REMAP = {'/test_topic': '/played/test_topic'}
#: The error of a bag whose storage file gives fewer messages than it lists.
SHORT = 'the bag lists 10 messages on /rosout but its file gave 0'
#: The playable bags: (playback rate, topics the bag holds messages on).
PLAYABLE = {
    # 6074 messages on 8 topics recorded within 411 ns: a burst, all due at once
    'mcap_wbag': (1.0, {'AAA', 'BBB', 'CCC', 'DDD', 'EEE', 'FFF', 'GGG', 'HHH'}),
    'sqlite3_wbag': (1.0, {'AAA', 'BBB', 'CCC', 'DDD', 'EEE', 'FFF', 'GGG', 'HHH'}),
    'rosbag2_tests_resources_mcap_cdr_test': (1.0, {'/array_topic', '/test_topic'}),
    'rosbag2_tests_resources_sqlite3_cdr_test': (1.0, {'/array_topic', '/test_topic'}),
    'rosbag2_tests_resources_mcap_bag_with_topics_and_service_events': (
        1.0,
        {'/test_topic1', '/test_topic2'},
    ),
    'mcap_test_bag_for_seek': (1.0, {'topic1'}),  # an early rosbag2 type name: test_msgs/BasicTypes
}
RECEIVE_QOS = stream_qos('reliable')  # what railtwin's own consumers use: KEEP_ALL


def _same_payload(received: bytes, held: bytes) -> bool:
    """The bytes of the file, up to the CDR alignment padding (< 4 zero bytes) DDS may append."""
    pad = received[len(held) :]
    return received[: len(held)] == held and len(pad) < 4 and not pad.strip(b'\x00')


def _absolute(topic: str) -> str:
    return topic if topic.startswith('/') else f'/{topic}'


def _held(bag: Path) -> tuple[dict[str, str], dict[str, list[tuple[int, bytes]]]]:
    """(type, [(log time, payload)]) of every topic with messages, as the file holds them."""
    with BagReader(bag) as reader:
        types = reader.topics
        held: dict[str, list[tuple[int, bytes]]] = {}
        for topic, _, log_ns, data in reader.raw_messages():
            held.setdefault(topic, []).append((log_ns, bytes(data)))
    return types, held


@pytest.mark.ros
@pytest.mark.parametrize('name', sorted(PLAYABLE))
def test_a_subscriber_receives_what_the_bag_holds(name: str, ros: RosRun, client: Node) -> None:
    bag = BAGS / name
    rate, topics = PLAYABLE[name]
    types, held = _held(bag)
    assert set(held) == topics  # the bag is what this test says it is
    received: dict[str, list[tuple[float, bytes]]] = {t: [] for t in topics}

    def on_message(topic: str) -> Callable[[bytes], None]:
        return lambda data: received[topic].append((time.monotonic(), bytes(data)))

    for topic in topics:
        out = _absolute(REMAP.get(topic, topic))
        client.create_subscription(message_class(types[topic]), out, on_message(topic), RECEIVE_QOS, raw=True)
    replay = ros.start(
        'railtwin_ros',
        'replay',
        bag=str(bag),
        rate=rate,
        delay=0.5,
        qos='reliable',
        remap=[f'{a}:={b}' for a, b in REMAP.items() if a in topics] or [''],
        wait_for_subscribers=[REMAP.get(t, t) for t in sorted(topics)],
    )
    done = spin_until(client, lambda: all(len(received[t]) >= len(held[t]) for t in topics))
    text = ros.finish(replay, timeout=120)
    counts = {t: (len(received[t]), len(held[t])) for t in topics}
    assert done, f'received/held per topic: {counts}\n{text}'
    for topic in topics:
        got, want = [data for _, data in received[topic]], [data for _, data in held[topic]]
        assert len(got) == len(want), topic
        for k, (a, b) in enumerate(zip(got, want, strict=True)):  # every byte, in order
            assert _same_payload(a, b), f'{topic} message {k}: {a!r} != {b!r}'
    assert f'end of bag: {sum(len(v) for v in held.values())} messages published' in text
    if 'service_events' in name:
        assert 'skipped /test_service1/_service_event (test_msgs/srv/BasicTypes_Event)' in text


@pytest.mark.ros
def test_an_empty_bag_plays_nothing_and_ends(ros: RosRun) -> None:
    replay = ros.start('railtwin_ros', 'replay', bag=str(BAGS / 'empty_bag'), delay=0.0)
    assert 'end of bag: 0 messages published' in ros.finish(replay, timeout=60)


def _lfs_pointer() -> Path:
    assert TESTDATA is not None
    return next(p for p in sorted((TESTDATA / 'mcap-conformance').glob('*/*.mcap')))


#: What cannot be replayed: (bag, extra parameters, what the one error line says).
REFUSED = {
    'no metadata.yaml': ('mcap_reindex_test_bags_multiple_files', {}, 'bag folder has no metadata.yaml'),
    'not CDR': ('rosbag2_tests_resources_mcap_wrong_rmw_test', {}, "Serialization format {'wrong_format'}"),
    'a service-event topic asked for': (
        'rosbag2_tests_resources_mcap_bag_with_topics_and_service_events',
        {'topics': ['/test_service1/_service_event']},
        'no topic /test_service1/_service_event in the bag',
    ),
    'Git LFS pointer': ('', {}, 'a Git LFS pointer, not the file itself'),
    # rosbags reads none of the talker bags' messages (their storage files describe the topics
    # otherwise than metadata.yaml): an error at the end, never "end of bag" after nothing
    'MCAP talker read short': ('mcap_talker', {}, SHORT),
    'sqlite3 talker read short': ('sqlite3_talker', {}, SHORT),
}


@pytest.mark.ros
@pytest.mark.parametrize('case', sorted(REFUSED))
def test_what_cannot_be_replayed_is_one_error_line(case: str, ros: RosRun) -> None:
    name, params, expect = REFUSED[case]
    bag = BAGS / name if name else _lfs_pointer()
    replay = ros.start('railtwin_ros', 'replay', bag=str(bag), delay=0.0, **params)
    text = ros.wait(replay, timeout=60)
    assert replay.returncode == 2, text
    assert 'Traceback' not in text, text
    errors = [line for line in text.splitlines() if 'error' in line.lower()]
    assert len(errors) == 1, text
    assert str(bag) in errors[0]
    assert expect in errors[0], errors[0]
