"""Findings of the detectors and their life cycle (hysteresis, so alarms do not chatter).

The kinds and states are those of ``railtwin_msgs/msg/Detection.msg``. A detector proposes
a :class:`Candidate` at every evaluation; a :class:`FindingTracker` per (source, kind, key)
turns the sequence of candidates into findings:

- idle -> active when the confidence reaches ``activate`` (the candidate's evidence
  already holds the minimum number of windows);
- active -> cleared after ``clear_after`` consecutive evaluations below ``clear`` (a
  missing candidate counts as confidence 0);
- an active finding is published again when it changes notably: its wavelength (or
  frequency) by 2 %, its confidence by 0.1, or its evidence reaches 0.5 m/s further in speed
  (a smaller widening is published once the last report is 5 s old);
- a cleared finding can become active again later (a new finding).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal

FindingKind = Literal['wheel_eccentricity', 'wheel_polygon', 'periodic_track', 'resonance', 'fixed_band']
FindingState = Literal['active', 'cleared']

#: Numeric codes of Detection.msg.
KIND_CODES: dict[FindingKind, int] = {
    'wheel_eccentricity': 1,
    'wheel_polygon': 2,
    'periodic_track': 3,
    'resonance': 4,
    'fixed_band': 5,
}
STATE_CODES: dict[FindingState, int] = {'active': 1, 'cleared': 2}

#: A change of this relative size in frequency, or of this size in confidence, is reported.
_REPORT_FREQ_CHANGE = 0.02
_REPORT_CONF_CHANGE = 0.1
#: Evidence reaching this much further in speed (m/s, 1.8 km/h) is reported at once; any smaller
#: widening is reported once the last report is _REFRESH_NS old. The published finding then
#: says over which speeds it holds, not only where it was first seen, at a bounded rate.
_REPORT_SPEED_CHANGE = 0.5
_REFRESH_NS = 5_000_000_000


@dataclass(frozen=True)
class Finding:
    """One finding, as published (Detection.msg).

    Attributes:
        kind: Kind of signature.
        state: ``active`` or ``cleared``.
        source: ``measured`` or ``sim``.
        stamp_ns: Time of the evidence that produced or updated it (ns).
        frequency: Frequency at the latest evidence (Hz).
        wavelength: Excitation wavelength (m); NaN when not speed-related.
        order: Wheel order (1); NaN when not a wheel order.
        speed_min: Lowest speed with evidence (m/s).
        speed_max: Highest speed with evidence (m/s).
        channels: Channels carrying the signature.
        confidence: Confidence (0..1).
        evidence_windows: Analysis windows supporting the finding.
        mode_kind: For resonance: the kind of the twin mode crossed.
        mode_frequency: For resonance: the natural frequency of that mode (Hz); NaN otherwise.
        label: What the finding is about, e.g. ``order 1`` or ``ribs (1.6 m)``.
        summary: One human-readable sentence.
    """

    kind: FindingKind
    state: FindingState
    source: str
    stamp_ns: int
    frequency: float
    wavelength: float
    order: float
    speed_min: float
    speed_max: float
    channels: tuple[int, ...]
    confidence: float
    evidence_windows: int
    mode_kind: str = ''
    mode_frequency: float = math.nan
    label: str = ''
    summary: str = ''

    @property
    def kind_code(self) -> int:
        """Detection.msg KIND_* code."""
        return KIND_CODES[self.kind]

    @property
    def state_code(self) -> int:
        """Detection.msg STATE_* code."""
        return STATE_CODES[self.state]

    def as_dict(self) -> dict[str, object]:
        """Plain record for JSON."""
        return {
            'kind': self.kind,
            'state': self.state,
            'source': self.source,
            'stamp_ns': self.stamp_ns,
            'frequency_hz': self.frequency,
            'wavelength_m': self.wavelength,
            'order': self.order,
            'speed_min_mps': self.speed_min,
            'speed_max_mps': self.speed_max,
            'channels': list(self.channels),
            'confidence': self.confidence,
            'evidence_windows': self.evidence_windows,
            'mode_kind': self.mode_kind,
            'mode_frequency_hz': self.mode_frequency,
            'label': self.label,
            'summary': self.summary,
        }


@dataclass(frozen=True)
class Candidate:
    """What a detector proposes at one evaluation: a finding without its state.

    Attributes:
        key: Identity of the finding within its kind (e.g. ``order 1``).
        finding: The proposed finding (its ``state`` is ignored).
        support: What the hysteresis compares with its thresholds (0..1): the strength of
            the evidence for the line, before it is shared among rival explanations.
        match_value: Value used to match a candidate to an earlier one when the key alone
            does not identify it (frequency in Hz or wavelength in m); NaN: match by key.
    """

    key: str
    finding: Finding
    support: float
    match_value: float = math.nan


@dataclass
class FindingTracker:
    """Hysteresis state of one finding identity."""

    kind: FindingKind
    key: str
    match_value: float
    active: bool = False
    below: int = 0
    latest: Finding | None = None
    reported: Finding | None = field(default=None)
    reported_at_ns: int = 0

    def update(
        self, cand: Candidate | None, now_ns: int, *, activate: float, clear: float, clear_after: int
    ) -> Finding | None:
        """Advance by one evaluation; returns a finding to publish, or None."""
        conf = cand.support if cand is not None else 0.0
        if cand is not None:
            self.latest = cand.finding
            if math.isfinite(cand.match_value):
                self.match_value = cand.match_value
        if not self.active:
            if cand is not None and conf >= activate:
                self.active = True
                self.below = 0
                return self._report(replace(cand.finding, state='active'), now_ns)
            return None
        if conf < clear:
            self.below += 1
            if self.below >= clear_after and self.latest is not None:
                self.active = False
                self.below = 0
                cleared = replace(self.latest, state='cleared', stamp_ns=now_ns, confidence=conf)
                return self._report(cleared, now_ns)
            return None
        self.below = 0
        assert cand is not None  # conf >= clear > 0 implies a candidate
        current = replace(cand.finding, state='active')
        if self._changed(current, now_ns):
            return self._report(current, now_ns)
        return None

    def _changed(self, new: Finding, now_ns: int) -> bool:
        old = self.reported
        if old is None or old.state != new.state:
            return True
        if abs(new.confidence - old.confidence) >= _REPORT_CONF_CHANGE:
            return True
        wider = max(old.speed_min - new.speed_min, new.speed_max - old.speed_max)
        if wider >= _REPORT_SPEED_CHANGE or (wider > 0 and now_ns - self.reported_at_ns >= _REFRESH_NS):
            return True
        # A speed line's frequency moves with speed by nature: its identity is the wavelength.
        old_v, new_v = (
            (old.wavelength, new.wavelength)
            if math.isfinite(new.wavelength)
            else (old.frequency, new.frequency)
        )
        return old_v > 0 and abs(new_v / old_v - 1) >= _REPORT_FREQ_CHANGE

    def _report(self, finding: Finding, now_ns: int) -> Finding:
        self.reported = finding
        self.reported_at_ns = now_ns
        return finding
