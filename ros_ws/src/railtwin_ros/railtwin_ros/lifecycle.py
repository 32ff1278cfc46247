"""Running a node to the end: the Jazzy shutdown pattern, SIGTERM included.

Jazzy's rclpy has no ``with rclpy.init()``; the node is spun inside try/except/finally.
rclpy installs its own SIGINT handler; SIGTERM is routed to the same orderly shutdown so a
supervisor or ``kill`` stops the node without a traceback.

A signal can arrive while a callback is busy (publishing, writing a bag): the shutdown it
starts invalidates the context under that callback, whose next rclpy call then raises
(``RCLError: ... context is invalid``). Such an error, raised once the shutdown has begun, is
the shutdown itself and ends the node with exit 0; the same error while the node runs is a
bug and is raised. The node's ``close`` (e.g. the recorder finishing its bag) runs in any case,
with further signals ignored so that a second Ctrl-C cannot cut it short.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import rclpy
from railtwin.errors import RailtwinError
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.utilities import ok, try_shutdown

EXIT_BAD_INPUT = 2


def finish(node: Node, code: int = 0) -> None:
    """End the node's spin from inside a callback, with an exit code for :func:`run_node`."""
    node.exit_code = code  # type: ignore[attr-defined]  # read back by run_node
    try_shutdown()


#: Signals that arrived while only the Python handler was installed (just before rclpy.init).
_SIGNALLED: list[int] = []


def _note_signal(signum: int, frame: object) -> None:
    """SIGINT's and SIGTERM's Python handler: it only takes note.

    Once rclpy.init has run, rclpy's handler (which calls this one) has begun the orderly
    shutdown; before, nothing has, and :func:`run_node` ends on the note.
    """
    del frame
    _SIGNALLED.append(signum)


def run_node(make: Callable[[], Node], args: Sequence[str] | None = None) -> int:
    """Initialise rclpy, build the node with ``make``, spin until shutdown; returns the exit code.

    A :class:`RailtwinError` raised while building or spinning (a bad parameter or input file)
    is logged as one line and gives exit code 2.
    """
    # rclpy's own handlers (installed by init for SIGINT and SIGTERM) wake the executor from C
    # and shut the context down; each also chains to the Python handler it found. Those were
    # railtwin_ros.entry's start-up handlers raising SystemExit (and KeyboardInterrupt's for
    # SIGINT before that), which Python raises at whatever bytecode runs next: it cut a bag
    # write between the message and its count (CI: metadata 168 messages, the MCAP file 169)
    # and an executor's Task half-built in its __init__ (CI: a traceback from Future.__del__ on
    # SIGTERM). A Python handler that only takes note leaves the orderly shutdown alone. Python
    # handlers alone would not do: they run only when the main thread next runs bytecode, so a
    # node idle in the executor's wait (a replay between two messages) would never see them.
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _note_signal)
    rclpy.init(args=None if args is None else list(args))
    if _SIGNALLED:  # stopped in the instant between the two: nothing was started
        try_shutdown()
        return 0

    node: Node | None = None
    code = 0
    try:
        node = make()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RailtwinError as err:
        name = node.get_name() if node is not None else Path(sys.argv[0]).name
        sys.stderr.write(f'[{name}] error: {err}\n')
        code = EXIT_BAD_INPUT
    except Exception:
        if ok():
            raise
        # A callback cut short by the shutdown (a signal arrived while it was busy).
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
        if node is not None:
            _close(node)
        try_shutdown()
    return int(getattr(node, 'exit_code', code)) if code == 0 else code


def _close(node: Node) -> None:
    """Run the node's own ``close`` (its results), then destroy it; neither may be lost."""
    try:
        close = getattr(node, 'close', None)
        if callable(close):
            close()
    finally:
        try:
            node.destroy_node()
        except Exception:  # its handles may already be gone with the context
            if ok():
                raise
