"""Track-beam deflection under the moving car: modal superposition of simply supported spans.

One-way coupling (stated): the spans deflect under the moving *static* wheel loads P_i, and the
deflection under each wheel becomes its displacement input (``u_i = -w``, deflection w positive
down); the dynamic wheel forces do not feed back into the beam.

Span k covers ``[k L, (k + 1) L)``; a wheel at track position p is on span ``floor(p / L)`` at
``xi = p - k L``. Mode n of a span: ``q_n'' + 2 zeta omega_n q_n' + omega_n^2 q_n =
(2 / (m' L)) sum_{i on span} P_i sin(n pi xi_i / L)``, and ``w(xi) = sum_n sin(n pi xi / L) q_n``.
The wheel moves along a moving surface, so ``u_i' = -(dw/dt + v dw/dxi)``.

The car's wheel extent is shorter than a span, so two spans at most carry wheels at any time,
one of even and one of odd index. Two *slots* (even, odd) hold the modal states; a slot is
reset to the quasi-static state of its forcing when a wheel enters a new span of its parity
(an unloaded span is at rest; the previous span of that parity has been left behind).

Steady-state lines (for the speed sweep) use the quasi-static deflection (modal inertia
neglected), valid while the span passing frequency v / L is well below the first beam mode.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from railtwin.dynamics.discrete import FohModes
from railtwin.dynamics.excitation import Evaluator, Harmonics
from railtwin.dynamics.modal import ComplexArray, diagonalise
from railtwin.dynamics.model import FloatArray, Model
from railtwin.dynamics.track import BeamSpan
from railtwin.errors import PresetError

_GRID = 1024
_LINES = 128


def _beam(model: Model) -> BeamSpan:
    if model.beam is None:
        msg = f'model {model.name}: beam deflection needs a preset with beam spans'
        raise PresetError(msg)
    xs = model.contact_x
    if np.ptp(xs) >= model.beam.span:
        msg = f'model {model.name}: wheel extent {np.ptp(xs):g} m must be shorter than the span'
        raise PresetError(msg)
    return model.beam


@dataclass(frozen=True)
class BeamDeflection:
    """Deflection of the track-beam spans under the moving static wheel loads."""

    description: str = 'beam deflection under the moving static wheel loads (one-way)'

    def evaluator(self, model: Model, sample_rate: float) -> Evaluator:
        """A fresh evaluator (spans at rest) for a sample rate (Hz)."""
        return _BeamEvaluator.make(model, sample_rate)

    def harmonics(self, model: Model) -> Harmonics:
        """Quasi-static deflection lines, periodic with the span length."""
        beam = _beam(model)
        s = np.arange(_GRID) * (beam.span / _GRID)
        pos = s[None, :] + model.contact_x[:, None]
        span, xi = np.divmod(pos, beam.span)
        loads = _loads(model)
        w = np.zeros_like(pos)
        for n in range(1, beam.n_modes + 1):
            phi = np.sin(n * math.pi * xi / beam.span)
            stiffness = beam.mass_per_length * beam.span / 2.0 * beam.omega(n) ** 2
            for i in range(pos.shape[0]):
                same = span == span[i]
                q = (loads[:, None] * phi * same).sum(axis=0) / stiffness
                w[i] += phi[i] * q
        spec = (
            np.fft.rfft(-w, axis=1)[:, 1 : _LINES + 1] * (2.0 / _GRID) * model.contact_mask('z')[:, None]
        )  # bends vertically
        k = 2.0 * math.pi * np.arange(1, spec.shape[1] + 1) / beam.span
        return Harmonics(k, spec.T.copy())


def _loads(model: Model) -> FloatArray:
    return np.array([c.static_load for c in model.contacts])


@dataclass(eq=False)
class _Slot:
    span: int | None = None
    eta: ComplexArray = field(default_factory=lambda: np.zeros(0, dtype=np.complex128))
    r_prev: ComplexArray = field(default_factory=lambda: np.zeros(0, dtype=np.complex128))


@dataclass(eq=False)
class _BeamEvaluator:
    matrix: FloatArray
    beam: BeamSpan
    x: FloatArray
    loads: FloatArray
    sample_rate: float
    lam_b: ComplexArray
    v0: ComplexArray
    v1: ComplexArray
    w_b: ComplexArray
    static: ComplexArray
    slots: list[_Slot]
    last_distance: float | None = None

    @classmethod
    def make(cls, model: Model, sample_rate: float) -> _BeamEvaluator:
        beam = _beam(model)
        lam, v0, v1, wb, static = [], [], [], [], []
        for n in range(1, beam.n_modes + 1):
            om, zeta = beam.omega(n), beam.damping_ratio
            A = np.array([[0.0, 1.0], [-(om**2), -2.0 * zeta * om]])
            form = diagonalise(A, np.array([[0.0], [1.0]]))
            lam.append(form.lam[0])
            v0.append(form.weight[0] * form.V[0, 0])
            v1.append(form.weight[0] * form.V[1, 0])
            wb.append(form.W[0, 1])
            # Quasi-static modal state for a unit modal forcing g: q = g / om^2, q' = 0.
            static.append(form.W[0, 0] / om**2)
        return cls(
            matrix=np.diag(np.tile(model.contact_mask('z'), 2)),  # the running wheels only
            beam=beam,
            x=model.contact_x,
            loads=_loads(model),
            sample_rate=sample_rate,
            lam_b=np.array(lam),
            v0=np.array(v0),
            v1=np.array(v1),
            w_b=np.array(wb),
            static=np.array(static),
            slots=[_Slot(), _Slot()],
        )

    def basis(self, distance: FloatArray, speed: FloatArray) -> FloatArray:
        beam = self.beam
        h = 1.0 / self.sample_rate
        foh = FohModes.of(self.lam_b, h)
        # The beam moves only the running wheels (the guide wheels' rows stay zero, as the
        # matrix has them), and it is evaluated once per position along the car: the left and
        # right wheels of an axle share theirs (the sines were most of a block's time).
        rows = np.flatnonzero(self.matrix.diagonal()[: self.x.size])
        places, where = np.unique(self.x[rows], return_inverse=True)
        pos = distance[None, :] + places[:, None]
        span_f, xi = np.divmod(pos, beam.span)
        span = span_f.astype(np.int64)
        # A slot starts on a new span when any wheel reaches it (a guide wheel leads the
        # running wheels: the span is then still at rest when the first load arrives).
        every = np.floor_divide(distance[None, :] + self.x[:, None], beam.span).astype(np.int64)
        modes = np.arange(1, beam.n_modes + 1)
        phi = np.sin(modes[:, None, None] * math.pi * xi[None] / beam.span)  # (m, places, N)
        dphi = (modes[:, None, None] * math.pi / beam.span) * np.cos(
            modes[:, None, None] * math.pi * xi[None] / beam.span
        )
        gain = 2.0 / (beam.mass_per_length * beam.span)
        u = np.zeros_like(pos)
        du = np.zeros_like(pos)
        loads = self.loads[rows]
        for parity, slot in enumerate(self.slots):
            on = (span % 2) == parity
            forcing = gain * np.einsum('i,mit->mt', loads, (phi * on[None])[:, where])
            active = np.where(every % 2 == parity, every, np.iinfo(np.int64).min).max(axis=0)
            eta = self._run_slot(slot, active, forcing, foh)
            q = np.real(self.v0[:, None] * eta)
            qd = np.real(self.v1[:, None] * eta)
            w = np.einsum('mit,mt->it', phi, q)
            wt = np.einsum('mit,mt->it', phi, qd)
            wx = np.einsum('mit,mt->it', dphi, q)
            u = np.where(on, -w, u)
            du = np.where(on, -(wt + speed[None, :] * wx), du)
        self.last_distance = float(distance[-1])
        out = np.zeros((2 * self.x.size, distance.size))
        out[rows] = u[where]
        out[self.x.size + rows] = du[where]
        return out

    def _run_slot(self, slot: _Slot, active: np.ndarray, forcing: FloatArray, foh: FohModes) -> ComplexArray:
        none = np.iinfo(np.int64).min
        # Samples without a wheel of this parity keep the previous span (free vibration).
        filled = active.copy()
        last = slot.span if slot.span is not None else none
        missing = filled == none
        if missing.any():
            idx = np.where(~missing, np.arange(filled.size), -1)
            np.maximum.accumulate(idx, out=idx)
            filled = np.where(idx >= 0, filled[np.maximum(idx, 0)], last)
        r = self.w_b[:, None] * forcing
        eta = np.empty(r.shape, dtype=np.complex128)
        changes = np.flatnonzero(np.diff(np.concatenate([[last], filled])) != 0)
        starts = [0, *changes.tolist(), filled.size]
        for j0, j1 in itertools.pairwise(starts):
            if j0 == j1:
                continue
            if j0 in changes or slot.span is None or slot.eta.size == 0:
                # New span (or first block): start from the quasi-static state of its forcing.
                eta0 = self.static * forcing[:, j0]
                eta[:, j0] = eta0
                if j1 > j0 + 1:
                    eta[:, j0 + 1 : j1] = foh.run(r[:, j0 + 1 : j1], eta0, r[:, j0])
                slot.eta = eta0
            else:
                eta[:, j0:j1] = foh.run(r[:, j0:j1], slot.eta, slot.r_prev)
            slot.eta, slot.r_prev = eta[:, j1 - 1], r[:, j1 - 1]
            slot.span = int(filled[j1 - 1]) if filled[j1 - 1] != none else slot.span
        return eta

    def rebind(self, model: Model, distance: float) -> Evaluator:  # noqa: ARG002  # state kept
        fresh = _BeamEvaluator.make(model, self.sample_rate)
        if fresh.beam == self.beam and np.array_equal(fresh.x, self.x):
            fresh.slots = self.slots
        return fresh
