"""Records of plain values (numbers, text, tuples) that commands print as JSON."""

from __future__ import annotations


class PlainRecord:
    """A base class of dataclasses whose fields are plain values: :meth:`as_dict` for JSON."""

    def as_dict(self) -> dict[str, object]:
        """Plain record for JSON (the fields by name)."""
        return dict(vars(self))
