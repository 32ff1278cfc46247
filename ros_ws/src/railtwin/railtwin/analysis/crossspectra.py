"""Cross-spectral matrices of vertical channels, pooled per speed bin with bounded memory.

What the phase checks read (``axlephase``: wheel or track from the axle boxes; ``ods``: the
operating deflection shape of a resonance): the windows of a set of locations that end at the
same instant (``WindowResult.end_key``) are one group; once every location the stream carries
has given its window (a stream without one of the locations pools the others: a new location
seen starts the pool again) the group is pooled, in the bin of its mean speed, as the spectral
matrix
G = sum over Welch segments of X X^H (locations x locations, per spectral line of the band's
segments), the auto-spectra on its diagonal. One entry per speed bin: the memory does not grow
with the length of the run.

At a speed line of wavelength lambda, each bin contributes its spectral line nearest
f = v / lambda (v the bin's mean speed): :meth:`CrossSpectra.at_line`.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from railtwin.analysis.window import WindowResult

#: Speed bins of the pooled matrices (m/s).
SPEED_BIN = 0.25
#: Window groups waiting for their other locations (bounded).
MAX_PENDING = 16

C128 = npt.NDArray[np.complex128]


@dataclass
class _Bin:
    matrix: C128  # (lines, locations, locations): sum of X X^H
    windows: int = 0
    speed_sum: float = 0.0


@dataclass(frozen=True)
class LineMatrix:
    """The pooled spectral matrix at a speed line.

    Attributes:
        matrix: G (active locations x active locations), Hermitian ((m/s^2)^2 FFT units, summed
            over segments).
        windows: Window groups pooled.
        speed_min: Lowest bin speed that contributed (m/s).
        speed_max: Highest bin speed that contributed (m/s).
    """

    matrix: C128
    windows: int
    speed_min: float
    speed_max: float


class CrossSpectra:
    """Pooled spectral matrices of the vertical channels of ``locations`` (one source and band).

    ``active``: the locations the stream has carried, in the order of ``locations``; the
    matrices' rows and columns.
    """

    def __init__(self, locations: Sequence[str]) -> None:
        self.locations = tuple(locations)
        self.clear()

    @property
    def usable(self) -> bool:
        """True with two locations or more (a relation between them)."""
        return len(self.locations) >= 2  # noqa: PLR2004

    def clear(self) -> None:
        """Forget everything pooled (a restart of the source)."""
        self.active: tuple[str, ...] = ()
        self._restart()

    def _restart(self) -> None:
        self._pending: OrderedDict[int, dict[str, tuple[npt.NDArray[np.complex64], float]]] = OrderedDict()
        self._bins: dict[int, _Bin] = {}
        self.freqs: npt.NDArray[np.float64] | None = None

    def add(self, location: str, res: WindowResult) -> None:
        """Take the vertical channel of one window (other locations are ignored)."""
        if location not in self.locations or 'z' not in res.axes or not self.usable:
            return
        j = res.axes.index('z')
        speed = res.speed.mean
        if not (res.valid[j] and math.isfinite(speed) and speed > 0):
            return
        if location not in self.active:  # one more location: matrices of another size
            self.active = tuple(loc for loc in self.locations if loc in {*self.active, location})
            self._restart()
        if self.freqs is None:
            self.freqs = res.seg_freqs
        elif self.freqs.shape != res.seg_freqs.shape:  # another rate: a restarted stream
            self.clear()
            self.add(location, res)
            return
        key = res.end_key  # the locations' windows of one instant
        group = self._pending.setdefault(key, {})
        group[location] = (res.seg[:, :, j], speed)
        if len(group) == len(self.active) >= 2:  # noqa: PLR2004  # a relation needs two
            del self._pending[key]
            self._pool(group)
        while len(self._pending) > MAX_PENDING:
            self._pending.popitem(last=False)

    def _pool(self, group: dict[str, tuple[npt.NDArray[np.complex64], float]]) -> None:
        x = np.stack([group[loc][0].astype(np.complex128) for loc in self.active])  # (loc, seg, lines)
        speed = group[self.active[0]][1]
        b = self._bins.get(int(speed // SPEED_BIN))
        if b is None:
            n, lines = x.shape[0], x.shape[2]
            b = self._bins[int(speed // SPEED_BIN)] = _Bin(np.zeros((lines, n, n), np.complex128))
        b.matrix += np.einsum('asl,bsl->lab', x, np.conj(x))
        b.windows += 1
        b.speed_sum += speed

    def at_line(
        self, wavelength: float, speed_min: float = -math.inf, speed_max: float = math.inf
    ) -> LineMatrix | None:
        """G at the line f = v / wavelength over the bins of mean speed in [speed_min, speed_max].

        None before any window, for a wavelength that is no length, or when no bin's line lies
        in the band.
        """
        if self.freqs is None or not (math.isfinite(wavelength) and wavelength > 0):
            return None
        n = len(self.active)
        total = np.zeros((n, n), np.complex128)
        windows = 0
        lo, hi = math.inf, -math.inf
        for b in self._bins.values():
            v = b.speed_sum / b.windows
            f = v / wavelength
            if not (speed_min <= v <= speed_max and self.freqs[0] <= f <= self.freqs[-1]):
                continue
            total += b.matrix[int(np.argmin(np.abs(self.freqs - f)))]
            windows += b.windows
            lo, hi = min(lo, v), max(hi, v)
        return LineMatrix(total, windows, lo, hi) if windows else None
