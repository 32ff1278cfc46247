"""Resonance: an excitation line crossing a natural frequency of the twin, amplified.

For a speed line (f = v / lambda, seen at several speeds) and a mode of frequency f_m,
the records are grouped by rho = f / f_m. The line crosses the mode when it was seen both
below (rho <= 1 - far) and above (rho >= 1 + far) it. On each channel the gain is the
median amplitude near the mode (|rho - 1| <= near) over the median amplitude away from it;
a channel where the line is not significant away from the mode counts with the detection
threshold (peak_snr x floor) as its far amplitude, an upper bound, so the gain is a lower
bound. The amplitude-vs-rho profile must peak near rho = 1. The crossing speed is
v* = lambda f_m.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from railtwin.analysis.config import DetectorConfig
from railtwin.analysis.detectors import Context, ModeLike, is_confirmed, support
from railtwin.analysis.findings import Candidate, Finding
from railtwin.analysis.lines import Line, column


class ResonanceDetector:
    """Excitation lines crossing a mode with amplification."""

    def __init__(self, cfg: DetectorConfig, modes: Sequence[ModeLike], rolling_radius: float | None) -> None:
        self.cfg = cfg
        self.modes = tuple(modes)
        self.rolling_radius = rolling_radius

    @property
    def enabled(self) -> bool:
        """False without modes."""
        return bool(self.modes)

    def propose(self, ctx: Context) -> list[Candidate]:
        """One candidate per (line, mode) crossing with amplification."""
        out: list[Candidate] = []
        now_s = ctx.now_ns / 1e9
        for line in ctx.live_speed:
            if not is_confirmed(line, self.cfg) or support(line, ctx.min_windows, self.cfg, now_s) <= 0:
                continue
            for mode in self.modes:
                cand = self._crossing(ctx, line, mode)
                if cand is not None:
                    out.append(cand)
        return out

    def _crossing(self, ctx: Context, line: Line, mode: ModeLike) -> Candidate | None:
        cfg = self.cfg
        fm = float(mode.frequency_hz)
        if not fm > 0:
            return None
        sub = ctx.records[line.members]
        rho = column(sub, 'freq') / fm
        near = np.abs(rho - 1.0) <= cfg.resonance_near
        below = rho <= 1.0 - cfg.resonance_far
        above = rho >= 1.0 + cfg.resonance_far
        if not (below.any() and above.any()):
            return None
        t = column(sub, 't')
        near_windows = int(np.unique(t[near]).size)
        if near_windows < ctx.min_windows:
            return None
        gains = self._gains(sub, near, below | above)
        if not gains:
            return None
        best_ch = max(gains, key=lambda ch: gains[ch])
        best_gain = gains[best_ch]
        on_best = column(sub, 'channel') == best_ch
        if best_gain < cfg.resonance_gain or not self._peaks_at_mode(sub[on_best], rho[on_best]):
            return None
        channels = tuple(sorted(ch for ch, g in gains.items() if g >= cfg.resonance_gain))
        strength = min(1.0, math.log(best_gain) / math.log(2.0 * cfg.resonance_gain))
        evidence = 0.5 + 0.5 * min(1.0, near_windows / (2.0 * ctx.min_windows))
        sup = min(1.0, 0.5 + 0.5 * strength) * evidence
        v_near = column(sub, 'speed')[near]
        v_star = line.wavelength * fm
        order = 2.0 * math.pi * self.rolling_radius / line.wavelength if self.rolling_radius else math.nan
        summary = (
            f'resonance: the line f = v / {line.wavelength:.3f} m crosses {mode.label} '
            f'({mode.kind}, {fm:.2f} Hz) at {v_star * 3.6:.1f} km/h with gain {best_gain:.1f} '
            f'on {len(channels)} channel(s)'
        )
        finding = Finding(
            kind='resonance',
            state='active',
            source=ctx.source,
            stamp_ns=ctx.now_ns,
            frequency=float(np.median(column(sub, 'freq')[near])),
            wavelength=line.wavelength,
            order=order,
            speed_min=float(v_near.min()),
            speed_max=float(v_near.max()),
            channels=channels,
            confidence=sup,
            evidence_windows=near_windows,
            mode_kind=str(mode.kind),
            mode_frequency=fm,
            label=str(mode.label),
            summary=summary,
        )
        return Candidate(
            key=f'resonance:{mode.label}', finding=finding, support=sup, match_value=line.wavelength
        )

    def _gains(self, sub: np.ndarray, near: np.ndarray, far: np.ndarray) -> dict[int, float]:
        """Gain near / far per channel that has records near the mode."""
        chans = column(sub, 'channel')
        amp = column(sub, 'amp')
        floor = column(sub, 'floor')
        gains: dict[int, float] = {}
        for ch in np.unique(chans[near]):
            on = chans == ch
            a_near = float(np.median(amp[on & near]))
            if (on & far).any():
                a_far = float(np.median(amp[on & far]))
            else:  # not significant away from the mode: at most the detection threshold
                a_far = self.cfg.peak_snr * float(np.median(floor[on & near]))
            if a_far > 0:
                gains[int(ch)] = a_near / a_far
        return gains

    def _peaks_at_mode(self, sub: np.ndarray, rho: np.ndarray) -> bool:
        """True when one channel's median amplitude over rho bins (width ``near``) peaks at rho = 1."""
        width = self.cfg.resonance_near
        bins = np.round((rho - 1.0) / width).astype(int)
        amp = column(sub, 'amp')
        levels = {int(b): float(np.median(amp[bins == b])) for b in np.unique(bins)}
        peak_bin = max(levels, key=lambda b: levels[b])
        return abs(peak_bin) <= 1
