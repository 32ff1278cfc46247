"""railtwin_ros.lifecycle: a signal ends a node through rclpy's orderly shutdown only.

The node of these tests is a small one of the test's own (written to a temporary module) started
the way the console scripts start every railtwin node (``railtwin_ros.entry.run_module``): its
timer callback sends the signal to its own process and then keeps working in Python for a while.
A Python-level handler that raises (the entry's start-up handler once chained by rclpy.init, or
KeyboardInterrupt's) would cut that callback at its next bytecode; the orderly shutdown lets it
end, then runs the node's ``close``.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from tests.conftest import RosRun

NODE = textwrap.dedent(
    """
    import os
    import signal
    import sys
    import time
    from pathlib import Path

    from rclpy.node import Node

    from railtwin_ros.lifecycle import run_node

    MARKS = Path(sys.argv[1])
    SIG = int(sys.argv[2])


    class SelfSignalling(Node):
        def __init__(self):
            super().__init__('self_signalling')
            self._timer = self.create_timer(0.2, self._once)

        def _once(self):
            self._timer.cancel()
            os.kill(os.getpid(), SIG)
            end = time.perf_counter() + 0.5
            steps = 0
            while time.perf_counter() < end:  # Python bytecode, where a raising handler would strike
                steps += 1
            MARKS.write_text(f'callback ended after {steps} steps\\n')

        def close(self):
            with MARKS.open('a') as out:
                out.write('closed\\n')


    def main():
        sys.exit(run_node(SelfSignalling, []))
    """
)


@pytest.mark.ros
@pytest.mark.timeout(120)
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_lets_the_busy_callback_end_and_the_node_close(
    ros: RosRun, tmp_path: Path, sig: signal.Signals
) -> None:
    (tmp_path / 'self_signalling.py').write_text(NODE)
    marks = tmp_path / 'marks.txt'
    env = {**ros.env, 'PYTHONPATH': f'{tmp_path}:{ros.env.get("PYTHONPATH", "")}'}
    code = 'from railtwin_ros.entry import run_module; run_module("self_signalling")'
    done = subprocess.run(
        [sys.executable, '-c', code, str(marks), str(int(sig))],
        env=env,
        capture_output=True,
        text=True,
        timeout=90,
        check=False,
    )
    output = done.stdout + done.stderr
    assert done.returncode == 0, output
    assert 'Traceback' not in output, output
    lines = marks.read_text().splitlines() if marks.exists() else []
    assert len(lines) == 2, f'marks {lines}\n{output}'
    assert lines[0].startswith('callback ended'), lines
    assert lines[1] == 'closed', lines
