"""Writing synthetic field-data files (labelled synthetic: made-up signals with known answers)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

RATE = 2000.0


def write_csv(path: Path, columns: dict[str, npt.NDArray[np.float64]], *, fmt: str = '%.17g') -> Path:
    names = list(columns)
    data = np.column_stack([columns[n] for n in names])
    np.savetxt(path, data, delimiter=',', header=','.join(names), comments='', fmt=fmt)
    return path


def sine_columns(n: int, channels: list[int], *, seed: int = 0) -> dict[str, npt.NDArray[np.float64]]:
    """time_s plus one channel column each: a 3.5 Hz sine plus noise (synthetic)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    cols: dict[str, npt.NDArray[np.float64]] = {'time_s': t}
    for c in channels:
        cols[f'ch{c:02d}'] = 0.5 * np.sin(2 * np.pi * 3.5 * t) + 0.2 * rng.standard_normal(n)
    return cols
