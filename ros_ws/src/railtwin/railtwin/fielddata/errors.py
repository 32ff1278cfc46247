"""Errors of the field-data importers."""

from __future__ import annotations

from railtwin.errors import RailtwinError


class FieldDataError(RailtwinError):
    """A field-data file cannot be imported; the message names the file and the problem."""
