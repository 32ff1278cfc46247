"""Helpers shared by the subcommands: output in text or JSON."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from railtwin.errors import RailtwinError
from railtwin.text import printable

Handler = Callable[[argparse.Namespace], int]


def add_command(
    sub: argparse._SubParsersAction[argparse.ArgumentParser], name: str, doc: str | None, summary: str
) -> argparse.ArgumentParser:
    """A subcommand's parser, ``summary`` its line in ``railtwin --help``.

    The first line of ``doc`` (the command module's docstring) is the description of its own
    ``--help``.
    """
    return sub.add_parser(name, help=summary, description=doc.splitlines()[0] if doc else None)


def add_cluster_flags(parser: argparse.ArgumentParser, what: str) -> None:
    """Add ``--scheduler`` and ``--workers``: where ``what`` is evaluated (default: this process)."""
    parser.add_argument(
        '--scheduler', metavar='tcp://HOST:PORT', help=f'evaluate {what} on this Dask scheduler'
    )
    parser.add_argument(
        '--workers', type=int, metavar='N', help=f'evaluate {what} on a local Dask cluster of N workers'
    )


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """Add the ``--json`` flag every subcommand has."""
    parser.add_argument('--json', action='store_true', help='print machine-readable JSON on stdout')


def add_record_flags(parser: argparse.ArgumentParser, what: str) -> None:
    """Add ``--report DIR`` (the folder the command writes ``what`` into) and ``--json``.

    For the commands whose result is one record (:func:`print_record`, :func:`write_json_file`).
    """
    parser.add_argument('--report', metavar='DIR', help=f'write {what}')
    add_json_flag(parser)


def write_json_file(directory: Path, name: str, record: object) -> Path:
    """Write ``record`` as ``directory/name`` in the JSON of :func:`json_text`, creating the folder.

    Raises RailtwinError (one line naming the folder and the problem) when it cannot be written.
    """
    path = directory / name
    try:
        directory.mkdir(parents=True, exist_ok=True)
        path.write_text(json_text(record) + '\n', encoding='utf-8')
    except OSError as err:
        msg = f'{directory}: cannot write {name}: {err}'
        raise RailtwinError(msg) from err
    return path


def print_record(args: argparse.Namespace, record: object, text: Callable[[], None]) -> int:
    """Print the command's result: ``record`` as JSON with ``--json``, else the text ``text`` prints."""
    if args.json:
        print_json(record)
    else:
        text()
    return 0


def _default(obj: object) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    msg = f'cannot write {type(obj).__name__} as JSON'
    raise TypeError(msg)


def print_json(data: object) -> None:
    """Print ``data`` as indented JSON (NaN and infinities become null)."""
    sys.stdout.write(json_text(data) + '\n')


def json_text(data: object) -> str:
    """Indented JSON of plain data and numpy values; NaN and infinities become null.

    JSON has neither; stdout and the JSON files the commands write use this one encoding.
    """
    return json.dumps(_finite_or_none(data), indent=2, default=_default, allow_nan=False)


def _finite_or_none(data: object) -> object:
    if isinstance(data, float) and not math.isfinite(data):
        return None
    if isinstance(data, dict):
        return {k: _finite_or_none(v) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [_finite_or_none(v) for v in data]
    return data


def print_table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
    """Print an aligned plain-text table."""
    cells = [[str(h) for h in headers]] + [[_fmt(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    for n, row in enumerate(cells):
        sys.stdout.write('  '.join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() + '\n')
        if n == 0:
            sys.stdout.write('  '.join('-' * w for w in widths) + '\n')


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f'{value:.4g}'
    return printable(str(value), None)  # a name read from a file must not drive the terminal
