"""The detector bank: runs every detector on the lines of a store and applies the hysteresis."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import partial

from railtwin.analysis.axlephase import AxlePhases
from railtwin.analysis.candidates import WavelengthCandidate
from railtwin.analysis.config import BandConfig, DetectorConfig
from railtwin.analysis.detectors import Context, FixedBandDetector, ModeLike, Profiles, WavelengthDetector
from railtwin.analysis.findings import Candidate, Finding, FindingKind, FindingTracker
from railtwin.analysis.lines import EvidenceStore, find_lines
from railtwin.analysis.ods import DeflectionShapes
from railtwin.analysis.resonance import ResonanceDetector
from railtwin.analysis.rootcause import RootCause, rank_root_cause
from railtwin.analysis.status import Status

#: Without new evidence a band is evaluated again only after this much data time (ns).
_IDLE_EVAL_NS = 1_000_000_000
#: Trackers kept per source; the oldest idle ones go first (bounded memory).
MAX_TRACKERS = 256

#: Names of the detectors in the status, and the finding kinds each one raises.
DETECTOR_KINDS: dict[str, tuple[FindingKind, ...]] = {
    'wheel_eccentricity': ('wheel_eccentricity',),
    'wheel_polygon': ('wheel_polygon',),
    'periodic_track': ('periodic_track',),
    'resonance': ('resonance',),
    'fixed_band': ('fixed_band',),
}


@dataclass
class _SourceState:
    trackers: list[tuple[str, FindingTracker]] = field(default_factory=list)  # (band, tracker)
    root: dict[str, RootCause] = field(default_factory=dict)  # per band
    evaluated_n: dict[str, int] = field(default_factory=dict)  # store size at the last evaluation
    evaluated_ns: dict[str, int] = field(default_factory=dict)


class DetectorBank:
    """All detectors of one engine, with the per-source hysteresis state."""

    def __init__(
        self,
        cfg: DetectorConfig,
        candidates: list[WavelengthCandidate],
        *,
        modes: Sequence[ModeLike],
        rolling_radius: float | None,
        axle_channels: frozenset[int],
        channel_places: Mapping[int, str],
        trend_locations: frozenset[int] = frozenset(),
        channel_views: Mapping[int, tuple[int, str, str]] | None = None,
    ) -> None:
        self.cfg = cfg
        self.candidates = candidates
        self.rolling_radius = rolling_radius
        self.channel_places = channel_places
        self.detectors: dict[str, WavelengthDetector | FixedBandDetector | ResonanceDetector] = {
            'wheel_eccentricity': WavelengthDetector(['wheel_eccentricity'], candidates, cfg),
            'wheel_polygon': WavelengthDetector(['wheel_polygon'], candidates, cfg),
            'periodic_track': WavelengthDetector(['periodic_track'], candidates, cfg),
            'resonance': ResonanceDetector(cfg, modes, rolling_radius, trend_locations, channel_views),
            'fixed_band': FixedBandDetector(cfg, axle_channels),
        }
        self._state: dict[str, _SourceState] = {}

    def reset_source(self, source: str) -> None:
        """Forget the trackers and root causes of a source."""
        self._state.pop(source, None)

    def evaluate(
        self,
        source: str,
        band: BandConfig,
        store: EvidenceStore,
        now_ns: int,
        *,
        profiles: Profiles | None = None,
        phases: AxlePhases | None = None,
        shapes: DeflectionShapes | None = None,
    ) -> list[Finding]:
        """Run the detectors on one store; the findings that changed.

        ``profiles`` gives the run-long amplitude along a speed line per location (for the
        resonance detector); without it no resonance is looked for. ``phases`` are the pooled
        axle-box phases of the source and band (wheel or track where the wavelength fits both),
        ``shapes`` its pooled floor spectra (which car-body mode a resonance shows).
        """
        state = self._state.setdefault(source, _SourceState())
        n = store.total_written
        last_ns = state.evaluated_ns.get(band.name)
        if state.evaluated_n.get(band.name) == n and last_ns is not None and now_ns - last_ns < _IDLE_EVAL_NS:
            return []  # nothing new: re-evaluate only as time passes (stale lines, clearing)
        state.evaluated_n[band.name] = n
        state.evaluated_ns[band.name] = now_ns
        records = store.records()
        cfg = self.cfg
        lines = partial(
            find_lines,
            records,
            tolerance=cfg.line_tolerance,
            min_windows=band.min_evidence_windows,
            min_speed=cfg.min_speed,
        )
        ctx = Context.build(
            source=source,
            band=band.name,
            now_ns=now_ns,
            records=records,
            speed_lines=lines('speed'),
            fixed_lines=lines('fixed'),
            min_windows=band.min_evidence_windows,
            rolling_radius=self.rolling_radius,
            cfg=cfg,
            profiles=profiles,
            phases=phases,
            shapes=shapes,
        )
        proposals: list[Candidate] = []
        for det in self.detectors.values():
            if getattr(det, 'enabled', True):
                proposals.extend(det.propose(ctx))
        root = rank_root_cause(ctx, self.candidates, cfg, self.channel_places)
        if root is not None:
            state.root[band.name] = root
        else:
            state.root.pop(band.name, None)
        return self._track(state, band.name, proposals, now_ns)

    def _track(
        self, state: _SourceState, band: str, proposals: list[Candidate], now_ns: int
    ) -> list[Finding]:
        cfg = self.cfg
        out: list[Finding] = []
        used: set[int] = set()
        for cand in proposals:
            tracker = self._tracker_for(state, band, cand, used)
            used.add(id(tracker))
            found = tracker.update(
                cand, now_ns, activate=cfg.activate, clear=cfg.clear, clear_after=cfg.clear_after
            )
            if found is not None:
                out.append(found)
        for b, tracker in state.trackers:
            if b == band and id(tracker) not in used:
                found = tracker.update(
                    None, now_ns, activate=cfg.activate, clear=cfg.clear, clear_after=cfg.clear_after
                )
                if found is not None:
                    out.append(found)
        if len(state.trackers) > MAX_TRACKERS:
            idle = [i for i, (_, t) in enumerate(state.trackers) if not t.active]
            for i in reversed(idle[: len(state.trackers) - MAX_TRACKERS]):
                del state.trackers[i]
        return out

    def _tracker_for(self, state: _SourceState, band: str, cand: Candidate, used: set[int]) -> FindingTracker:
        kind = cand.finding.kind
        for b, t in state.trackers:
            if b != band or t.kind != kind or t.key != cand.key or id(t) in used:
                continue
            if not math.isfinite(cand.match_value) or not math.isfinite(t.match_value):
                return t
            tol = self.cfg.fixed_merge if kind == 'fixed_band' else 2 * self.cfg.line_tolerance
            if abs(math.log(cand.match_value / t.match_value)) <= tol:
                return t
        tracker = FindingTracker(kind=kind, key=cand.key, match_value=cand.match_value)
        state.trackers.append((band, tracker))
        return tracker

    def active_findings(self) -> list[Finding]:
        """The latest report of every active finding."""
        return [
            t.reported
            for s in self._state.values()
            for _, t in s.trackers
            if t.active and t.reported is not None
        ]

    def all_findings(self) -> list[Finding]:
        """Every finding ever raised, with its latest evidence and its current state."""
        out = []
        for s in self._state.values():
            for _, t in s.trackers:
                if t.reported is None:
                    continue
                latest = t.latest if t.active and t.latest is not None else t.reported
                out.append(replace(latest, state='active' if t.active else 'cleared'))
        return out

    def root_causes(self) -> dict[str, RootCause]:
        """Per source, the root cause of the band whose dominant line has the most evidence."""
        out: dict[str, RootCause] = {}
        for source, state in self._state.items():
            if state.root:
                out[source] = max(state.root.values(), key=lambda r: (r.several_speeds, r.windows))
        return out

    def status(
        self, has_odometry: dict[str, bool], latest_ns: dict[str, int], now_ns: int, timeout_s: float
    ) -> dict[str, Status]:
        """Status per ``<source>/<detector>``.

        OK: nothing found, or disabled; WARN: a finding is active; STALE: no data of the
        source for ``timeout_s``, or no odometry for a speed-related detector.
        """
        out: dict[str, Status] = {}
        active = self.active_findings()
        for source in sorted(latest_ns):
            age_s = (now_ns - latest_ns[source]) / 1e9
            for name, det in self.detectors.items():
                key = f'{source}/{name}'
                hits = [f for f in active if f.source == source and f.kind in DETECTOR_KINDS[name]]
                if not getattr(det, 'enabled', True):
                    out[key] = Status('OK', _disabled_reason(name))
                elif age_s > timeout_s:
                    out[key] = Status('STALE', f'no data for {age_s:.1f} s')
                elif hits:
                    best = max(hits, key=lambda f: f.confidence)
                    out[key] = Status('WARN', best.summary)
                elif name != 'fixed_band' and not has_odometry.get(source, False):
                    out[key] = Status('STALE', 'no odometry: speed-related evidence cannot be formed')
                else:
                    out[key] = Status('OK', 'no finding')
        return out


def _disabled_reason(name: str) -> str:
    return {
        'wheel_eccentricity': 'disabled: no rolling radius given',
        'wheel_polygon': 'disabled: no rolling radius given',
        'periodic_track': 'disabled: no track spacing given',
        'resonance': 'disabled: no twin modes given',
    }.get(name, 'disabled')
