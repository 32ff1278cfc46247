"""Errors of the railtwin core.

Every error the core raises on bad input is a :class:`RailtwinError` whose message
names the input and the problem in one line; the command line prints that line and
exits non-zero, without a traceback.
"""

from __future__ import annotations


class RailtwinError(Exception):
    """A bad input or an impossible request, explained in one line."""


class LayoutError(RailtwinError):
    """The sensor layout file is malformed."""


class BagError(RailtwinError):
    """A bag cannot be read or written."""


class PresetError(RailtwinError):
    """A vehicle preset or a parameter override is invalid."""
