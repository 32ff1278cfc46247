"""The one JSON encoding of the command line: non-finite numbers become null, numpy values plain."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from railtwin import __version__
from railtwin.cli.common import json_text
from railtwin.cli.main import build_parser, main


def test_non_finite_numbers_become_null_and_numpy_values_plain() -> None:
    data = {'inf': math.inf, 'nan': [math.nan, 1.5], 'np': np.float64(-math.inf), 'arr': np.arange(2)}
    assert json.loads(json_text(data)) == {'inf': None, 'nan': [None, 1.5], 'np': None, 'arr': [0, 1]}


def _commands(argv: list[str]) -> list[str]:
    """The subcommands of the parser built for ``argv``."""
    parser = build_parser(argv)
    return [name for a in parser._actions if a.dest == 'command' for name in a.choices or ()]


def test_a_subcommand_loads_its_own_module_only() -> None:
    """``railtwin layout`` builds no other subcommand (their modules load numba and scipy.signal)."""
    every = _commands([])
    assert {'analyze', 'simulate', 'layout', 'campaign'} <= set(every)
    assert _commands(['layout', '--json']) == ['layout']
    assert _commands(['-h']) == every  # the help lists them all
    assert _commands(['nosuch']) == every  # argparse names the choices
    assert _commands(['--version']) == []  # it only prints the version
    assert _commands(['-h', '--version']) == every  # the help comes first and lists them all


def test_version_prints_the_version_and_exits_0(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as done:
        main(['--version'])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f'railtwin {__version__}'


def test_analyze_starts_without_scipy_signal_or_numba() -> None:
    """The analyze command's imports stay light: each of those two cost a CPU-second a start."""
    code = (
        'import sys; from railtwin.cli.main import build_parser; build_parser(["analyze", "x"]); '
        'print(",".join(m for m in ("scipy.signal", "numba", "railtwin.dynamics") if m in sys.modules))'
    )
    out = subprocess.run([sys.executable, '-c', code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == ''
