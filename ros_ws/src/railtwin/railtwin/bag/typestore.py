"""The rosbags type store with the railtwin messages registered.

The message definitions are read from the interface package's ``.msg`` files (linked
into ``railtwin/interfaces/msg``), so that the bag tools and the colcon-built messages
share one definition.
"""

from __future__ import annotations

from functools import cache
from importlib import resources

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

MSG_PACKAGE = 'railtwin_msgs'


def message_names() -> tuple[str, ...]:
    """Names of the railtwin messages (e.g. ``AccelBlock``), sorted."""
    folder = resources.files('railtwin.interfaces').joinpath('msg')
    return tuple(sorted(p.name.removesuffix('.msg') for p in folder.iterdir() if p.name.endswith('.msg')))


def message_text(name: str) -> str:
    """The ``.msg`` definition text of one railtwin message."""
    return resources.files('railtwin.interfaces').joinpath('msg', f'{name}.msg').read_text(encoding='utf-8')


@cache
def typestore() -> Typestore:
    """A ROS 2 Jazzy type store that also knows every ``railtwin_msgs`` message."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for name in message_names():
        types.update(get_types_from_msg(message_text(name), f'{MSG_PACKAGE}/msg/{name}'))
    store.register(types)
    return store
