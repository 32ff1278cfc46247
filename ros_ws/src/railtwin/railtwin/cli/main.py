"""Entry point of the ``railtwin`` command line.

Every subcommand lives in a module ``railtwin.cli.<name>_cmd`` of its own with a
``register(subparsers)`` function and an integer ``ORDER`` (its place in ``--help``);
the modules are found by name, so adding a subcommand touches no shared file.
A :class:`~railtwin.errors.RailtwinError` becomes one line on stderr and exit code 2;
no traceback is shown for bad input.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence
from types import ModuleType

import railtwin.cli
from railtwin import __version__
from railtwin.errors import RailtwinError
from railtwin.text import printable

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
#: Longest error line (characters); a longer message is cut and says so.
ERROR_LIMIT = 600


def command_modules(only: str | None = None) -> list[ModuleType]:
    """The subcommand modules, in the order ``--help`` lists them (``only``: that one alone).

    A subcommand ``NAME`` lives in ``NAME_cmd``; ``only`` naming none of them gives them all.
    """
    names = [m.name for m in pkgutil.iter_modules(railtwin.cli.__path__) if m.name.endswith('_cmd')]
    if f'{only}_cmd' in names:
        names = [f'{only}_cmd']
    modules = [importlib.import_module(f'railtwin.cli.{name}') for name in names]
    return sorted(modules, key=lambda m: (getattr(m, 'ORDER', 100), m.__name__))


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser with every subcommand, or with the one ``argv`` names.

    Only the module of the subcommand being run is imported: the others would load what they
    need (the dynamics core, numba, scipy.signal) for nothing, about a CPU-second at every start.
    ``--help`` and a name that is no subcommand get them all (argparse lists the choices).
    """
    parser = argparse.ArgumentParser(
        prog='railtwin',
        description='Digital twin for railway and monorail field tests: layout, bags, simulation, analysis.',
    )
    parser.add_argument('--version', action='version', version=f'railtwin {__version__}')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    given = list(argv or ())
    if given == ['--version']:
        return parser  # it prints the version and exits before anything needs a subcommand
    chosen = next((a for a in given if not a.startswith('-')), None)
    for module in command_modules(chosen):
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except RailtwinError as err:
        # one line, whatever the message quotes from a file (control bytes escaped, length bounded)
        sys.stderr.write(f'railtwin {args.command}: error: {printable(str(err), ERROR_LIMIT)}\n')
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write(f'railtwin {args.command}: interrupted\n')
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return 0


if __name__ == '__main__':
    sys.exit(main())
