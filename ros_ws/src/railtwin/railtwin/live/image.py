"""dB levels and their colours for the live maps (no matplotlib in the nodes)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

#: dB reference (ISO 1683): 1 um/s^2.
DB_REF = 1e-6
#: Dynamic range of an image (dB below its highest cell).
SPAN_DB = 60.0

# Viridis at 9 stops (matplotlib's data), linearly interpolated.
_VIRIDIS = np.array(
    [
        [68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
        [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37],
    ],
    dtype=np.float64,
)  # fmt: skip


def db(amp: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Amplitude (m/s^2) in dB re 1 um/s^2; NaN where the amplitude is missing or not positive."""
    a = np.asarray(amp, dtype=np.float64)
    with np.errstate(divide='ignore', invalid='ignore'):
        out = 20.0 * np.log10(a / DB_REF)
    return np.where(np.isfinite(out), out, np.nan)


def rgb(level: npt.NDArray[np.float64], span_db: float = SPAN_DB) -> npt.NDArray[np.uint8]:
    """RGB of dB levels: viridis over the top ``span_db`` dB, missing cells black."""
    top = np.nanmax(level) if np.isfinite(level).any() else 0.0
    x = np.clip((level - (top - span_db)) / span_db, 0.0, 1.0) * (len(_VIRIDIS) - 1)
    x = np.nan_to_num(x, nan=-1.0)
    i = np.clip(np.floor(x).astype(np.int64), 0, len(_VIRIDIS) - 2)
    frac = (x - i)[..., None]
    out = _VIRIDIS[i] * (1 - frac) + _VIRIDIS[i + 1] * frac
    out[x < 0] = 0.0
    return out.astype(np.uint8)
