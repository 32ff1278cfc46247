"""Progress bars for long work: shown on a terminal (stderr), silent otherwise."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Protocol

from tqdm import tqdm


class Progress(Protocol):
    """What long-running code may call to report progress."""

    def update(self, n: float = 1) -> object:
        """Advance by ``n`` units."""
        ...


@contextmanager
def progress(
    total: float | None, *, desc: str, unit: str = 's', enabled: bool | None = None
) -> Iterator[Progress]:
    """A progress bar on stderr; disabled when stderr is not a terminal (CI, pipes, ``--json``)."""
    show = sys.stderr.isatty() if enabled is None else enabled
    with tqdm(total=total, desc=desc, unit=unit, disable=not show, file=sys.stderr, leave=False) as bar:
        yield bar
