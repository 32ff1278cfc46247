"""Two-way vehicle-bridge interaction: the straddle train and the track-beam spans as one system.

State ``x = [q, q', y, y']``: the train's DOFs q (m, rad; from the static equilibrium on a rigid
track, :mod:`railtwin.dynamics.train`) and the modal coordinates y (m, up) of the spans under
the train. Span k covers ``[k L, (k + 1) L)`` of the track and is simply supported (finger
plates at the joints carry no moment and no shear from span to span, so each span has its own
modes); its vertical displacement is ``z_k(xi, t) = sum_n sin(n pi xi / L) y_kn(t)``.

Contact i (a running tyre, stiffness k_i, damping c_i, static load P_i, direction d_i over the
train DOFs) is at the track point ``p_i = s + x_i`` on span ``k_i`` at ``xi_i``. Its input is
the beam under it plus the track profile r_i (roughness, finger plates, wheel out-of-roundness):

    u_i = z(p_i) + r_i,    u_i' = dz/dt + v dz/dxi + r_i'       (the tyre runs along a moving surface)
    f_i = k_i (u_i - d_i q) + c_i (u_i' - d_i q')                (dynamic tyre force, up on the train)
    M q'' + C_s q' + K_s q = sum_i d_i f_i                       (suspension only in K_s, C_s)
    y_kn'' + 2 zeta omega_n y_kn' + omega_n^2 y_kn = -(2 / (m' L)) sum_{i on k} sin(n pi xi_i / L) (P_i + f_i)

a linear system whose coefficients vary with the tyre positions. ``one_way`` drops ``f_i`` from
the beam equation (the spans bend under the static loads only, the model the twin had before).

Modes per span: ``beam.modes`` (3 by default: 5.2, 21 and 47 Hz for the 22 m span, three times
the band seed 002 compares, < 15 Hz; the static deflection under a tyre, a series in ``1/n^4``,
is then within 1 % of the exact influence line, which a test checks).

Spans in the state: a tyre extent E loads at most ``floor(E / L) + 2`` spans at once; that many
*slots* hold their modal states, span k in slot ``k mod S``. A span ahead of the train is at rest
and unloaded until its first tyre arrives (its slot starts from zero then: exact); a span the
last tyre has left no longer acts on the train and its slot is reused.

Time stepping: classical Runge-Kutta 4 over two samples (1 ms at 2 kHz), so that every stage
lies on a sample: the tyre positions, mode shapes and track inputs are exact there and are
tabulated in numpy once per block; the sample in between is read from the step's cubic Hermite
interpolant (O(h^4)). The highest frequency of the system is the third beam mode (47 Hz,
``omega h = 0.30``), well inside RK4's accuracy (the bench compares the stream with
``solve_ivp`` on the same equations: 2e-4 of the peak). The steps run in one compiled loop
(:mod:`railtwin.dynamics.vbi_kernel`, numba: a per-sample Python loop would be two orders of
magnitude slower). The state is carried from block to block, and the steps lie on one grid of
the stream (:func:`_plan`): blocks of an even number of samples give the same samples as one
block; a block of odd length ends with one single-sample step (a difference at the
integration error, 1e-4 of the peak). The first sample of a stream starts
from the static equilibrium of the coupled system under the tyres (no start-up jump).

The guide and stabilising wheels are contacts too, lateral ones, listed after the tyres: their
input is the beam's lateral position (alignment) alone, and they do not load the spans (the
beam's lateral bending and torsion are not modelled), so the mode shapes are the tyres' only
(:meth:`CoupledSystem.shapes`).

Not covered: tyre lift-off (linear tyres: flagged through the wheel loads), the beam's torsion
and lateral bending (vertical model), the bearings' and piers' flexibility (rigid supports),
the guide and stabilising wheels' vertical stiffness (seed 002 eq. 3), the finger plates' own
stiffness (the joint is a shape in the profile), the mass of the tyres (in the bogie frames).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import sparse

from railtwin.dynamics.beam import BeamDeflection
from railtwin.dynamics.excitation import Evaluator, Excitation
from railtwin.dynamics.model import FloatArray, Model, assemble
from railtwin.dynamics.params import Preset
from railtwin.dynamics.scenarios import default_excitation
from railtwin.dynamics.simulate import BlockStream, SimBlock, Simulator, Speeds
from railtwin.dynamics.track import BeamSpan
from railtwin.dynamics.train import build_train
from railtwin.dynamics.vbi_kernel import IntArray, SystemArrays, run_steps, shapes
from railtwin.dynamics.vehicles import build_model, checked_model
from railtwin.errors import PresetError, RailtwinError
from railtwin.layout import Axis

#: Largest omega * h of a beam mode (h: the RK4 step, two samples): RK4 is stable to 2.83 and
#: accurate well below (amplitude error per step (omega h)^6 / 144); the preset's 47 Hz third
#: mode at 2 kHz has 0.30.
_MAX_OMEGA_H = 1.5

#: Intervals of a two-sample RK4 step.
_PAIR = 2

#: ``beam.coupling`` options.
COUPLINGS = ('two_way', 'one_way')


def is_coupled(preset: Preset) -> bool:
    """True when the preset asks for the train-beam system (``beam.coupling`` set)."""
    return preset.has('beam.coupling')


def _point_key(a: Mapping[str, float], b: Mapping[str, float]) -> tuple[tuple[str, float], ...]:
    return (*sorted(a.items()), ('|', 0.0), *sorted(b.items()))


@dataclass(frozen=True, eq=False)
class _Csr:
    ptr: IntArray
    idx: IntArray
    val: FloatArray

    @classmethod
    def of(cls, dense: FloatArray) -> _Csr:
        m = sparse.csr_matrix(dense)
        m.eliminate_zeros()
        return cls(m.indptr.astype(np.int64), m.indices.astype(np.int64), m.data.astype(np.float64))


@dataclass(frozen=True, eq=False)
class CoupledSystem:
    """The coupled train-beam system of a preset, in the arrays the stepping loop uses.

    Attributes:
        model: The train model (its K, C include the tyres on a rigid track).
        beam: The span (None: rigid track, no beam in the state).
        two_way: True for the two-way coupling, False for one way (static loads on the beam).
        n_slots: Span slots in the state.
        mass: Diagonal of M (kg, kg m^2).
        K_s: Suspension stiffness (N/m, dense, no tyres).
        C_s: Suspension damping (N s/m, dense, no tyres).
        D: Contact directions (n_contacts, n_dofs).
        k: Tyre stiffnesses (N/m).
        c: Tyre dampings (N s/m).
        P: Static tyre loads (N).
        x: Contact positions from the measured car's centre (m).
        Wk: Weights (n_contacts, model contacts) of the model's tyre inputs u in a contact's.
        Wc: The same for the inputs u'.
        on_beam: True for the contacts on the beam (running tyres), False for the lateral ones.

    Tyres at the same position on the same point of the train act on one train point and one
    beam point, so they are one contact of the summed stiffness, damping and load whose input
    is the stiffness-weighted mean of theirs (and the damping-weighted mean of the input
    rates): exact for the linear tyres. (The straddle's left and right tyres are apart: the
    bogie's roll moves them oppositely.)
    """

    model: Model
    beam: BeamSpan | None
    two_way: bool
    n_slots: int
    mass: FloatArray
    K_s: FloatArray
    C_s: FloatArray
    D: FloatArray
    k: FloatArray
    c: FloatArray
    P: FloatArray
    x: FloatArray
    Wk: FloatArray
    Wc: FloatArray
    on_beam: npt.NDArray[np.bool_]

    @classmethod
    def of(cls, preset: Preset) -> CoupledSystem:
        """The system of a straddle preset with ``beam.coupling``."""
        coupling = preset.text('beam.coupling')
        if coupling not in COUPLINGS:
            msg = f'preset {preset.name}: beam.coupling {coupling!r} is not one of {", ".join(COUPLINGS)}'
            raise PresetError(msg)
        model = build_train(preset)
        _, C_s, K_s, _, _ = assemble(model.dofs, model.springs, ())
        groups: dict[tuple[float, tuple[tuple[str, float], ...]], list[int]] = {}
        for i, c in enumerate(model.contacts):
            groups.setdefault((c.x, _point_key(c.a, c.b)), []).append(i)
        members = list(groups.values())
        contacts = model.contacts
        k_all = np.array([c.stiffness for c in contacts])
        c_all = np.array([c.damping for c in contacts])
        Wk = np.zeros((len(members), len(contacts)))
        Wc = np.zeros_like(Wk)
        for j, idx in enumerate(members):
            Wk[j, idx] = k_all[idx] / k_all[idx].sum()
            Wc[j, idx] = c_all[idx] / c_all[idx].sum() if c_all[idx].sum() > 0 else 1.0 / len(idx)
        first = [idx[0] for idx in members]
        D = np.array([model.vector(contacts[i].a) - model.vector(contacts[i].b) for i in first])
        beam = model.beam if preset.flag('beam.deflection') else None
        x = np.array([contacts[i].x for i in first])
        on_beam = np.array([contacts[i].axis == 'z' for i in first])  # the model lists tyres first
        slots = 0 if beam is None else math.floor(float(np.ptp(x[on_beam])) / beam.span) + 2
        return cls(
            model=model,
            beam=beam,
            two_way=coupling == 'two_way',
            n_slots=slots,
            mass=np.diag(model.M).copy(),
            K_s=K_s,
            C_s=C_s,
            D=D,
            k=np.array([k_all[idx].sum() for idx in members]),
            c=np.array([c_all[idx].sum() for idx in members]),
            P=np.array([sum(contacts[i].static_load for i in idx) for idx in members]),
            x=x,
            Wk=Wk,
            Wc=Wc,
            on_beam=on_beam,
        )

    @property
    def n_modes(self) -> int:
        """Modes per span."""
        return 0 if self.beam is None else self.beam.n_modes

    @property
    def n_dofs(self) -> int:
        """Train DOFs."""
        return len(self.model.dofs)

    @property
    def n_state(self) -> int:
        """Length of the state vector."""
        return 2 * (self.n_dofs + self.n_slots * self.n_modes)

    def modal_constants(self) -> tuple[FloatArray, FloatArray, float]:
        """(omega_n^2, 2 zeta omega_n, 2 / (m' L)) of the span modes."""
        if self.beam is None:
            return np.zeros(0), np.zeros(0), 0.0
        om = np.array([self.beam.omega(n) for n in range(1, self.beam.n_modes + 1)])
        gain = 2.0 / (self.beam.mass_per_length * self.beam.span)
        return om**2, 2.0 * self.beam.damping_ratio * om, gain

    def shapes(self, distance: FloatArray, speed: FloatArray) -> tuple[IntArray, FloatArray, FloatArray]:
        """Span index (P, nt), mode shapes sin (P, nt, m) and v * d/dxi of them (1/s) at the points.

        Of the nt contacts on the beam (the tyres, listed first): the guide wheels neither read
        nor load the spans.
        """
        n_pts, nt = distance.size, self.n_tyres
        if self.beam is None:
            empty = np.zeros((n_pts, nt, 0))
            return np.zeros((n_pts, nt), dtype=np.int64), empty, empty
        span = np.empty((n_pts, nt), dtype=np.int64)
        phi = np.empty((n_pts, nt, self.beam.n_modes))
        dphiv = np.empty_like(phi)
        shapes(distance, speed, self.x[:nt], self.beam.span, span, phi, dphiv)
        return span, phi, dphiv

    @property
    def n_tyres(self) -> int:
        """Contacts on the beam: the first of the contacts."""
        return int(self.on_beam.sum())

    def static_state(self, span: IntArray, phi: FloatArray, r: FloatArray) -> FloatArray:
        """Static equilibrium state (velocities zero) with the tyres at one point of the tables.

        Args:
            span: Span index of every tyre (nt,).
            phi: Mode shapes at the tyres (nt, m).
            r: Track-profile inputs of every contact (nc,).
        """
        nv, nm, ns = self.n_dofs, self.n_modes, self.n_slots
        nb = ns * nm
        Phi = np.zeros((nb, self.x.size))
        for i, k in enumerate(span):
            if nm:
                Phi[(k % ns) * nm : (k % ns + 1) * nm, i] = phi[i]
        kD = self.k[:, None] * self.D
        A = np.zeros((nv + nb, nv + nb))
        A[:nv, :nv] = self.K_s + self.D.T @ kD
        A[:nv, nv:] = -(self.D.T * self.k) @ Phi.T
        w2, _, gain = self.modal_constants()
        rhs = np.concatenate([self.D.T @ (self.k * r), -gain * (Phi @ self.P)])
        if nb:
            A[nv:, nv:] = np.diag(np.tile(w2, ns))
            if self.two_way:
                A[nv:, nv:] += gain * (Phi * self.k) @ Phi.T
                A[nv:, :nv] = -gain * Phi @ kD
                rhs[nv:] -= gain * Phi @ (self.k * r)
        sol = np.linalg.solve(A, rhs)
        state = np.zeros(self.n_state)
        state[:nv] = sol[:nv]
        state[2 * nv : 2 * nv + nb] = sol[nv:]
        return state

    def reference_derivative(
        self, x: FloatArray, distance: float, speed: float, *, r: FloatArray, rd: FloatArray, first_span: int
    ) -> FloatArray:
        """State derivative in dense numpy with one state per span (no slots), for validation.

        ``x = [q, q', y, y']`` where y holds every span from ``first_span`` on (m modes each),
        as many as ``x`` has room for. An independent implementation of the equations above
        for ``scipy.integrate.solve_ivp``.
        """
        nv, nm = self.n_dofs, self.n_modes
        nb = (x.size - 2 * nv) // 2
        q, qd, y, yd = x[:nv], x[nv : 2 * nv], x[2 * nv : 2 * nv + nb], x[2 * nv + nb :]
        span, phi, dphiv = self.shapes(np.array([distance]), np.array([speed]))
        Phi = np.zeros((nb, self.x.size))
        dPhi = np.zeros((nb, self.x.size))
        for i, k in enumerate(span[0]):
            j = (k - first_span) * nm
            if nm and not 0 <= j < nb:
                msg = f'span {k} outside the reference state (spans {first_span}..)'
                raise RailtwinError(msg)
            Phi[j : j + nm, i] = phi[0, i]
            dPhi[j : j + nm, i] = dphiv[0, i]
        u = Phi.T @ y + r
        ud = Phi.T @ yd + dPhi.T @ y + rd
        f = self.k * (u - self.D @ q) + self.c * (ud - self.D @ qd)
        qdd = (-self.K_s @ q - self.C_s @ qd + self.D.T @ f) / self.mass
        w2, c2, gain = self.modal_constants()
        load = self.P + (f if self.two_way else 0.0)
        ydd = -np.tile(w2, nb // nm if nm else 0) * y - np.tile(c2, nb // nm if nm else 0) * yd
        ydd -= gain * (Phi @ load)
        return np.concatenate([qd, qdd, yd, ydd])


@dataclass(frozen=True, eq=False)
class Tables:
    """Everything time-dependent of one block, at its samples and midpoints (points 0..2N).

    Attributes:
        distance: Measured-car distance at the points (m).
        speed: Speed at the points (m/s).
        span: Span index of every tyre (P, nt).
        slot: Slot of that span (P, nt).
        phi: Mode shapes at the tyres (P, nt, m).
        dphiv: Speed times their slopes (1/s) (P, nt, m).
        r: Track-profile inputs (m) (P, nc).
        rd: Their time derivatives (m/s) (P, nc).
    """

    distance: FloatArray
    speed: FloatArray
    span: IntArray
    slot: IntArray
    phi: FloatArray
    dphiv: FloatArray
    r: FloatArray
    rd: FloatArray


class CoupledSimulator(BlockStream):
    """Streaming simulator of the coupled train-beam system (the :class:`Simulator` contract).

    Args:
        preset: A straddle preset with ``beam.coupling``.
        excitation: The track profile and wheel inputs (a :class:`BeamDeflection` component,
            the one-way model's beam, is left out: the beam is in the state here).
        sample_rate: Output sampling rate (Hz).
        seed: Seed of the sensor-noise generator.
        noise_std: Sensor-noise standard deviation (m/s^2); default: the preset's ``noise.std``.
        keep_states: Also keep the state at every sample (``last_states``), for validation.
        wheel_loads: Also give the total load of every running tyre (``SimBlock.wheel_load``;
            tyres merged into one contact share its load by stiffness); negative means
            lift-off, which the linear tyres do not model.
    """

    def __init__(
        self,
        preset: Preset,
        excitation: Excitation,
        *,
        sample_rate: float = 2000.0,
        seed: int | None = None,
        noise_std: float | None = None,
        keep_states: bool = False,
        wheel_loads: bool = False,
    ) -> None:
        super().__init__(sample_rate, seed, noise_std)
        self._keep = keep_states
        self._wheel_loads = wheel_loads
        self._follow_seed: tuple[int | None, ...] = ()
        self._bind(CoupledSystem.of(preset), excitation)
        self._x: FloatArray | None = None
        self._top = 0
        self.last_states: FloatArray = np.zeros((0, self.system.n_state))
        self.last_tables: Tables | None = None
        #: Accelerations of the train DOFs at the last block's samples (m/s^2, rad/s^2).
        self.last_accelerations: FloatArray = np.zeros((0, self.system.n_dofs))
        #: (point before which, slot) of the slots zeroed in the last block.
        self.last_resets: list[tuple[int, int]] = []

    def _bind(self, system: CoupledSystem, excitation: Excitation) -> None:
        w2, _, _ = system.modal_constants()
        if w2.size and math.sqrt(float(w2.max())) * 2.0 * self._h > _MAX_OMEGA_H:
            top_hz = math.sqrt(float(w2.max())) / (2 * math.pi)
            msg = (
                f'preset {system.model.preset.name}: beam mode {w2.size} at {top_hz:.4g} Hz '
                f'is too fast for the {self.sample_rate:g} Hz samples (RK4 over two samples needs omega h < '
                f'{_MAX_OMEGA_H:g}): '
                'fewer beam.modes or a higher sample rate'
            )
            raise PresetError(msg)
        self.system = system
        self._excitation = excitation
        parts = tuple(c for c in excitation.components if not isinstance(c, BeamDeflection))
        self._evaluators: tuple[Evaluator, ...] = Excitation(parts).evaluators(system.model, self.sample_rate)
        # Each evaluator's map from its basis straight to the merged contacts' [r; r'].
        nc = len(system.model.contacts)
        weights = np.block([[system.Wk, np.zeros_like(system.Wk)], [np.zeros_like(system.Wc), system.Wc]])
        self._maps = tuple(weights @ e.matrix[: 2 * nc] for e in self._evaluators)
        self._ks = _Csr.of(system.K_s)
        self._cs = _Csr.of(system.C_s)
        self._d = _Csr.of(system.D)
        self._S = system.model.output_matrix()
        self._outputs: tuple[tuple[str, Axis], ...] = tuple(
            (o.location, o.axis) for o in system.model.outputs
        )
        self._static = np.linalg.solve(system.model.K, system.model.gravity_load())

    @classmethod
    def from_preset(
        cls, preset: Preset, *, sample_rate: float = 2000.0, seed: int | None = 0, keep_states: bool = False
    ) -> CoupledSimulator:
        """A simulator of the preset and its default excitation that follows the preset on update."""
        sim = cls(
            preset,
            default_excitation(preset, seed=seed),
            sample_rate=sample_rate,
            seed=seed,
            keep_states=keep_states,
        )
        sim._follow_seed = (seed,)
        return sim

    @property
    def model(self) -> Model:
        """The train model."""
        return self.system.model

    @property
    def outputs(self) -> tuple[tuple[str, Axis], ...]:
        """(location, axis) of the output columns."""
        return self._outputs

    def inputs(self, distance: FloatArray, speed: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Track-profile inputs r (P, nc) and their rates r' (P, nc) at distances and speeds."""
        nc = self.system.x.size
        w = np.zeros((2 * nc, distance.size))
        for e, m in zip(self._evaluators, self._maps, strict=True):
            w += m @ e.basis(distance, speed)
        return w[:nc].T, w[nc:].T

    def tables(self, distance: FloatArray, speed: FloatArray) -> Tables:
        """The time-dependent arrays at the points (shapes and inputs exact at every point)."""
        system = self.system
        span, phi, dphiv = system.shapes(distance, speed)
        r, rd = self.inputs(distance, speed)
        slots = max(system.n_slots, 1)
        return Tables(
            distance, speed, span, span % slots, phi, dphiv, np.ascontiguousarray(r), np.ascontiguousarray(rd)
        )

    def step(self, n_samples: int, speeds: Speeds) -> SimBlock:
        """Simulate the next ``n_samples`` samples (see :meth:`Simulator.step`)."""
        first = self._x is None
        t, v, s = self._begin(n_samples, speeds, first=first)
        h = self._h
        # Points: the sample before the block (none for the first), the samples, then the
        # midpoints of the single-sample steps (see _plan).
        ss = s if first else np.concatenate([[self._distance], s])
        vs = v if first else np.concatenate([[self._speed], v])
        steps = ss.size - 1
        step_len, singles = _plan(0 if first else self._index - 1, steps)
        mids = list(range(steps + 1, steps + 1 + len(singles)))
        if singles:
            js = np.array(singles)
            ss = np.concatenate([ss, ss[js] + h * (3.0 * vs[js] + vs[js + 1]) / 8.0])
            vs = np.concatenate([vs, 0.5 * (vs[js] + vs[js + 1])])
        starts = np.concatenate([[0], np.cumsum(step_len)[:-1]]).astype(np.int64)
        step_mid = np.where(step_len == _PAIR, starts + 1, 0)
        step_mid[step_len == 1] = mids
        tab = self.tables(ss, vs)
        system = self.system
        if self._x is None:
            self._x = system.static_state(tab.span[0], tab.phi[0], tab.r[0])
            self._top = int(tab.span[0].max())
        reset = self._resets(tab, steps, starts, step_len)
        qdd = np.empty((n_samples, system.n_dofs))
        states = np.empty((n_samples if self._keep else 0, system.n_state))
        loads = np.empty((n_samples if self._wheel_loads else 0, system.x.size))
        w2, c2, gain = system.modal_constants()
        arrays: SystemArrays = (
            system.n_dofs, system.n_modes, tab.slot, tab.phi, tab.dphiv, tab.r, tab.rd, 1.0 / system.mass,
            self._ks.ptr, self._ks.idx, self._ks.val, self._cs.ptr, self._cs.idx, self._cs.val,
            self._d.ptr, self._d.idx, self._d.val, system.k, system.c, system.P,
            w2 if w2.size else np.ones(1), c2 if c2.size else np.ones(1), gain, system.two_way,
        )  # fmt: skip
        run_steps(self._x, h, reset, step_len, step_mid, qdd, states, loads, first, arrays)
        self.last_states, self.last_tables, self.last_accelerations = states, tab, qdd
        y = self._S @ qdd.T
        self._add_noise(y)
        wheel = (loads @ system.Wk)[:, : system.model.n_wheels] if self._wheel_loads else None
        block = SimBlock(self._index, self.sample_rate, t, s, v, self.outputs, y.T, wheel)
        self._advance(s, v)
        return block

    def _resets(self, tab: Tables, steps: int, starts: IntArray, step_len: IntArray) -> IntArray:
        """Slot to zero before each interval (-1: none): a span whose first tyre arrives in it."""
        reset = np.full(steps, -1, dtype=np.int64)
        self.last_resets = []
        if self.system.n_slots == 0 or steps == 0:
            return reset
        top = tab.span[1 : steps + 1].max(axis=1)
        before = np.maximum.accumulate(np.concatenate([[self._top], top]))[:-1]
        jump = top - before
        if np.any(jump > 1):
            msg = 'simulator: a step longer than a beam span'
            raise RailtwinError(msg)
        reset[jump > 0] = top[jump > 0] % self.system.n_slots
        self._top = max(self._top, int(top.max()))
        # The kernel zeroes a slot at the start of the step holding the interval.
        owner = np.repeat(starts, step_len)
        self.last_resets = [(int(owner[j]), int(reset[j])) for j in np.flatnonzero(jump > 0)]
        return reset

    def update(self, preset_or_model: Preset | Model, excitation: Excitation | None = None) -> None:
        """Apply new parameters (and optionally a new excitation) between blocks, keeping the state.

        Train DOFs keep their displacement from the new static equilibrium (as in
        :meth:`Simulator.update`) and their velocity; the spans keep their modal states when
        the beam's span, modes and slots are unchanged, else the state restarts from the
        static equilibrium at the current position.
        """
        preset = preset_or_model.preset if isinstance(preset_or_model, Model) else preset_or_model
        old = self.system
        new = CoupledSystem.of(preset)
        if excitation is None:
            excitation = (
                default_excitation(preset, seed=self._follow_seed[0])
                if self._follow_seed
                else self._excitation
            )
        old_static = self._static
        self._bind(new, excitation)
        if self._x is None:
            return
        same_beam = old.beam == new.beam and old.n_slots == new.n_slots and np.array_equal(old.x, new.x)
        if same_beam and old.model.dof_names == new.model.dof_names:
            self._x[: new.n_dofs] += old_static - self._static
            return
        # Another train or beam: restart from the static equilibrium at the last sample.
        here = (np.array([self._distance]), np.array([self._speed]))
        span, phi, _ = new.shapes(*here)
        self._x = new.static_state(span[0], phi[0], self.inputs(*here)[0][0])
        self._top = int(span[0].max())

    def reference_problem(self, n_samples: int, speed: float) -> ReferenceProblem:
        """The next ``n_samples`` at a constant ``speed`` as an initial-value problem (validation).

        The equations of :meth:`CoupledSystem.reference_derivative` (dense numpy, one state per
        span from the rearmost loaded span to the foremost the run reaches, in place of the
        reused slots), from the state the next block starts from, with the track inputs of the
        samples (where the RK4 stages lie), linear in between for a general integrator's own
        stages (``scipy.integrate.solve_ivp``). Call it before the :meth:`step` it checks.
        """
        if self._x is None:
            msg = 'the reference problem starts from a streamed state: step once first'
            raise RailtwinError(msg)
        system = self.system
        nv, nm, ns = system.n_dofs, system.n_modes, system.n_slots
        s0, h = self._distance, self._h
        length = system.beam.span if system.beam is not None else 1.0
        tyres = system.x[system.on_beam]  # the guide wheels take the leading tyre's span
        first_span = math.floor((s0 + tyres.min()) / length)
        last_span = math.floor((s0 + speed * n_samples * h + tyres.max()) / length)
        nb = (last_span - first_span + 1) * nm
        x0 = np.zeros(2 * nv + 2 * nb)
        x0[: 2 * nv] = self._x[: 2 * nv]
        nb_slots = ns * nm
        for k in range(first_span, math.floor((s0 + tyres.max()) / length) + 1):
            src, dst = 2 * nv + (k % ns) * nm, 2 * nv + (k - first_span) * nm
            x0[dst : dst + nm] = self._x[src : src + nm]  # displacements, then rates
            x0[dst + nb : dst + nb + nm] = self._x[src + nb_slots : src + nb_slots + nm]
        t = np.arange(n_samples + 1) * h
        r, rd = self.inputs(s0 + speed * t, np.full(n_samples + 1, speed))

        def rhs(time: float, x: FloatArray) -> FloatArray:
            j = min(int(time / h), n_samples - 1)
            w = time / h - j
            return system.reference_derivative(
                x,
                s0 + speed * time,
                speed,
                r=(1 - w) * r[j] + w * r[j + 1],
                rd=(1 - w) * rd[j] + w * rd[j + 1],
                first_span=first_span,
            )

        return ReferenceProblem(rhs, x0, t, system.n_dofs, self._S)


@dataclass(frozen=True, eq=False)
class ReferenceProblem:
    """The coupled equations over one stretch as an initial-value problem.

    Attributes:
        rhs: The state derivative ``rhs(t, x)`` (t from 0 at the state ``x0``).
        x0: The initial state (one state per span, see :meth:`CoupledSystem.reference_derivative`).
        t: Times of the stretch's samples (s), ``t[0] = 0`` the initial state's.
        n_dofs: Vehicle degrees of freedom (the first of the state).
        output_matrix: Vehicle accelerations to the output columns.
    """

    rhs: Callable[[float, FloatArray], FloatArray]
    x0: FloatArray
    t: FloatArray
    n_dofs: int
    output_matrix: FloatArray

    def outputs(self, states: FloatArray) -> FloatArray:
        """The output accelerations (samples, outputs) of the states at ``t[1:]`` (state, sample)."""
        nv = self.n_dofs
        qdd = np.array([self.rhs(t, states[:, i])[nv : 2 * nv] for i, t in enumerate(self.t[1:])])
        return qdd @ self.output_matrix.T


def _plan(first_interval: int, count: int) -> tuple[IntArray, list[int]]:
    """RK4 steps of a block: lengths (1 or 2 intervals) and the single-interval steps' indices.

    Interval j runs from sample j to j + 1 of the stream. Interval 0 is a step of its own and
    pairs start at odd intervals (1-2, 3-4, ...), so that a stream cut into blocks of an even
    number of samples takes the same steps as one block; a block that would cut a pair takes
    a single step there. Indices are relative to the block's first interval.
    """
    lead = 1 if count and first_interval % 2 == 0 else 0
    pairs, tail = divmod(count - lead, _PAIR)
    lengths = np.concatenate([np.ones(lead), np.full(pairs, _PAIR), np.ones(tail)]).astype(np.int64)
    singles = ([0] if lead else []) + ([count - 1] if tail else [])
    return lengths, singles


StreamSimulator = Simulator | CoupledSimulator


def simulator_for(
    preset: Preset,
    excitation: Excitation | None = None,
    *,
    sample_rate: float = 2000.0,
    seed: int | None = 0,
    wheel_loads: bool = False,
) -> StreamSimulator:
    """The streaming simulator a preset asks for: coupled train-beam, or the linear modal one."""
    excitation = default_excitation(preset, seed=seed) if excitation is None else excitation
    if is_coupled(preset):
        return CoupledSimulator(
            preset, excitation, sample_rate=sample_rate, seed=seed, wheel_loads=wheel_loads
        )
    return Simulator(
        build_model(preset), excitation, sample_rate=sample_rate, seed=seed, wheel_loads=wheel_loads
    )


def validate(preset: Preset) -> None:
    """Build what the preset's simulator builds (raises PresetError on an impossible value)."""
    checked_model(preset)
    if is_coupled(preset):
        CoupledSystem.of(preset)


def frozen_modes(preset: Preset, distance: float) -> list[tuple[float, float]]:
    """(frequency Hz, damping ratio) of the vertical plane frozen with the train at ``distance``.

    The time-varying system's coefficients at one position (convective terms dropped): how the
    bogie modes split when the spans join in. The spans bend vertically and the train's lateral
    plane is decoupled from its vertical one on straight track (every element is symmetric
    left to right), so the lateral modes are left out: they are those of the rigid track.
    """
    system = CoupledSystem.of(preset)
    span, phi, _ = system.shapes(np.array([distance]), np.array([0.0]))
    vertical = np.array([d.axis in {'z', 'pitch'} for d in system.model.dofs])
    tyres = system.on_beam
    K_s, C_s = system.K_s[np.ix_(vertical, vertical)], system.C_s[np.ix_(vertical, vertical)]
    D, mass = system.D[np.ix_(tyres, vertical)], system.mass[vertical]
    nv, nm, ns = int(vertical.sum()), system.n_modes, system.n_slots
    nb = ns * nm
    Phi = np.zeros((nb, system.n_tyres))
    for i, k in enumerate(span[0]):
        if nm:
            Phi[(k % ns) * nm : (k % ns + 1) * nm, i] = phi[0, i]
    w2, c2, gain = system.modal_constants()
    n = nv + nb
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    M = np.concatenate([mass, np.full(nb, 1.0 / gain if nb else 1.0)])
    for mat, src, diag in ((K, system.k[tyres], w2), (C, system.c[tyres], c2)):
        mat[:nv, :nv] = (K_s if mat is K else C_s) + D.T @ (src[:, None] * D)
        if nb:
            mat[:nv, nv:] = -(D.T * src) @ Phi.T
            mat[nv:, nv:] = np.diag(np.tile(diag, ns) / gain)
            if system.two_way:
                mat[nv:, :nv] = -(Phi * src) @ D
                mat[nv:, nv:] += (Phi * src) @ Phi.T
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K / M[:, None], -C / M[:, None]]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    order = np.argsort(np.abs(lam))
    return [(float(abs(z) / (2 * math.pi)), float(-z.real / abs(z))) for z in lam[order]]
