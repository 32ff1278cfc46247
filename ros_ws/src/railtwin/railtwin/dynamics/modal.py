"""First-order (state-space) form, its diagonalisation, and the modal analysis of a model.

State ``x = [q; q']`` (2n), input ``w = [u; u']`` (2 n_contacts):
``x' = A x + B w`` with ``A = [[0, I], [-M^-1 K, -M^-1 C]]`` and ``B = [[0, 0], [M^-1 Kw, M^-1 Cw]]``.

Diagonalisation ``A = V diag(lambda) V^-1``. Eigenvalues of a real system come in conjugate
pairs; only one of each pair is kept (``Im lambda > 0``), with weight 2, and real eigenvalues
with weight 1, so that ``x = sum_k weight_k Re(V_k eta_k)`` with the modal coordinates
``eta = V^-1 x`` of the kept modes.

Mode classification (the ``ModeKind`` vocabulary): the kinetic energy of a mode shape phi is
split over the DOF groups, ``T_g = sum_{j in g} M_jj |phi_j|^2``; the kind is the group with the
largest share, except that a mode whose energy lies mostly in the wheelsets and the track
(> 50 %) is ``p2`` when wheelset and track move in phase (the unsprung mass bouncing on the track
stiffness), and ``track`` when they move in antiphase (the rail mass vibrating between the
contact and the fasteners). Beam spans add ``beam_bending`` modes (closed form, one-way coupling).

Each mode reports its undamped natural frequency ``f_n = |lambda| / (2 pi)``, its damped
frequency ``f_d = Im(lambda) / (2 pi) = f_n sqrt(1 - zeta^2)`` (the free oscillation) and its
damping ratio ``zeta = -Re(lambda) / |lambda|``; an overdamped pair (two real eigenvalues)
appears as two modes of damping ratio 1 and damped frequency 0. Crossing speeds are computed
with ``f_n``, and the detectors say so. For a base-excited mode the acceleration peak lies
above ``f_n`` (by about ``zeta^2`` for small damping; 15 % at zeta 0.28 with a wheel input
growing as omega^2), so a heavily damped twin peaks later than its crossing speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import numpy as np
import numpy.typing as npt

from railtwin.dynamics.model import DOF_GROUPS, DofGroup, FloatArray, Model
from railtwin.errors import RailtwinError

#: A mode is named after the DOF group that carries most of its energy (kinetic, at the mode
#: shape), or ``p2`` (wheelsets and track in phase) and ``beam_bending``.
ModeKind = Literal[DofGroup, 'p2', 'beam_bending']
MODE_KINDS: tuple[ModeKind, ...] = get_args(ModeKind)
ComplexArray = npt.NDArray[np.complexfloating[Any, Any]]

_WORDS: dict[str, str] = {
    'carbody_bounce': 'car-body bounce',
    'carbody_pitch': 'car-body pitch',
    'bogie_bounce': 'bogie bounce',
    'bogie_pitch': 'bogie pitch',
    'wheelset_bounce': 'wheelset bounce',
    'p2': 'P2 (unsprung mass on the track)',
    'absorber': 'absorber',
    'track': 'track (rail mass against the contact)',
    'beam_bending': 'beam bending',
    'carbody_lateral': 'car-body sway',
    'carbody_roll': 'car-body roll',
    'carbody_yaw': 'car-body yaw',
    'bogie_lateral': 'bogie lateral',
    'bogie_roll': 'bogie roll',
    'bogie_yaw': 'bogie yaw',
    'suspender': 'U-type suspender',
}
_P2_SHARE = 0.5
_SHOWN = 0.3


@dataclass(frozen=True)
class Mode:
    """One natural mode.

    Attributes:
        frequency_hz: Undamped natural frequency |lambda| / (2 pi) (Hz).
        damping_ratio: -Re(lambda) / |lambda| (1).
        damped_frequency_hz: Damped natural frequency Im(lambda) / (2 pi) (Hz); 0 when
            overdamped.
        kind: Classification (``ModeKind``).
        label: Description in words, with the bodies that move.
        shape: Real-normalised mode shape: DOF name -> amplitude (largest = 1).
        at_sensors: That shape seen by the vertical sensors the model has outputs at: location
            -> the output row applied to ``shape`` (what ``railtwin.analysis.ods`` compares the
            measured deflection shape with); empty for a beam mode.
        at_lateral: The same for the lateral (y) sensors (displacement, the tilt left out).
    """

    frequency_hz: float
    damping_ratio: float
    kind: ModeKind
    label: str
    shape: dict[str, float]
    damped_frequency_hz: float = 0.0
    at_sensors: dict[str, float] = field(default_factory=dict)
    at_lateral: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class ModalForm:
    """The diagonalised first-order system.

    Attributes:
        lam: Kept eigenvalues (m,) (1/s).
        weight: 2 for a conjugate pair, 1 for a real eigenvalue (m,).
        V: Right eigenvectors of the kept modes (2n, m).
        W: Rows of V^-1 of the kept modes (m, 2n).
        A: State matrix (2n, 2n).
        B: Input matrix (2n, n_in).
    """

    lam: ComplexArray
    weight: FloatArray
    V: ComplexArray
    W: ComplexArray
    A: FloatArray
    B: FloatArray

    def reconstruct(self, eta: ComplexArray) -> FloatArray:
        """Physical state x from modal coordinates (last axis: samples, or a single vector)."""
        scaled = self.V * self.weight
        return np.real(scaled @ eta)

    def project(self, x: FloatArray) -> ComplexArray:
        """Modal coordinates of a physical state."""
        return self.W @ x


def diagonalise(A: FloatArray, B: FloatArray) -> ModalForm:
    """Diagonalise ``x' = A x + B w`` keeping one eigenvalue of every conjugate pair."""
    lam_all, vec_all = np.linalg.eig(A)
    if np.linalg.cond(vec_all) > 1e10:  # noqa: PLR2004  # defective or nearly so
        msg = 'model: the state matrix cannot be diagonalised (repeated modes); lump identical bodies'
        raise RailtwinError(msg)
    inv = np.linalg.inv(vec_all)
    scale = np.maximum(np.abs(lam_all), 1.0)
    real = np.abs(lam_all.imag) <= 1e-9 * scale
    keep = real | (lam_all.imag > 0)
    weight = np.where(real[keep], 1.0, 2.0)
    lam = np.where(real[keep], lam_all[keep].real + 0j, lam_all[keep])
    return ModalForm(lam=lam, weight=weight, V=vec_all[:, keep], W=inv[keep, :], A=A, B=B)


def state_space(model: Model) -> tuple[FloatArray, FloatArray]:
    """State and input matrices (A, B) of a model, for ``w = [u; u']``."""
    n, nc = len(model.dofs), len(model.contacts)
    minv = np.linalg.inv(model.M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -minv @ model.K
    A[n:, n:] = -minv @ model.C
    B = np.zeros((2 * n, 2 * nc))
    B[n:, :nc] = minv @ model.Kw
    B[n:, nc:] = minv @ model.Cw
    return A, B


def modal_form(model: Model) -> ModalForm:
    """The diagonalised state-space form of a model."""
    A, B = state_space(model)
    return diagonalise(A, B)


def modal_analysis(model: Model) -> list[Mode]:
    """Natural modes of the model (and of its beam spans), sorted by frequency."""
    form = modal_form(model)
    n = len(model.dofs)
    modes = [_mode(model, lam, form.V[:n, k]) for k, lam in enumerate(form.lam)]
    if model.beam is not None:
        beam = model.beam
        for i, freq in enumerate(beam.frequencies(), start=1):
            modes.append(
                Mode(
                    frequency_hz=freq,
                    damping_ratio=beam.damping_ratio,
                    kind='beam_bending',
                    label=f'beam bending mode {i} of a {beam.span:g} m span (one-way coupled)',
                    shape={f'beam.mode{i}': 1.0},
                    damped_frequency_hz=freq * math.sqrt(max(0.0, 1.0 - beam.damping_ratio**2)),
                )
            )
    return sorted(modes, key=lambda m: m.frequency_hz)


def mode_of(model: Model, lam: complex, phi: ComplexArray) -> Mode:
    """The classified mode of one eigenvalue and its shape over the DOFs (``phi``: n entries)."""
    return _mode(model, lam, phi)


def _mode(model: Model, lam: complex, phi: ComplexArray) -> Mode:
    inertia = np.diag(model.M)
    energy = inertia * np.abs(phi) ** 2
    groups: dict[str, float] = {}
    for dof, e in zip(model.dofs, energy, strict=True):
        groups[dof.group] = groups.get(dof.group, 0.0) + float(e)
    total = sum(groups.values()) or 1.0
    kind: ModeKind = max(DOF_GROUPS, key=lambda g: groups.get(g, -1.0))
    if 'track' in groups and (groups.get('wheelset_bounce', 0.0) + groups['track']) / total > _P2_SHARE:
        kind = 'p2' if _in_phase(model, phi, energy) else 'track'
    # Rotate so that the most energetic component is real and positive, then normalise.
    j = int(np.argmax(energy))
    rotated = phi * np.exp(-1j * np.angle(phi[j]))
    real = np.real(rotated)
    real = real / (np.max(np.abs(real)) or 1.0)
    shape = {d.name: round(float(v), 4) + 0.0 for d, v in zip(model.dofs, real, strict=True)}  # no -0.0
    seen = {
        axis: {
            o.location: round(float(model.vector(o.point) @ real), 4) + 0.0
            for o in model.outputs
            if o.axis == axis
        }
        for axis in ('z', 'y')
    }
    omega = abs(lam)
    zeta = -lam.real / omega if omega > 0 else 1.0
    return Mode(
        frequency_hz=omega / (2.0 * math.pi),
        damping_ratio=float(zeta) + 0.0,
        kind=kind,
        label=_label(model, kind, shape),
        shape=shape,
        damped_frequency_hz=abs(float(lam.imag)) / (2.0 * math.pi),
        at_sensors=seen['z'],
        at_lateral=seen['y'],
    )


def _in_phase(model: Model, phi: ComplexArray, energy: FloatArray) -> bool:
    """True when the most energetic wheelset moves in phase with the track under it."""
    names = model.dof_names
    wheelsets = [i for i, d in enumerate(model.dofs) if d.group == 'wheelset_bounce']
    if not wheelsets:
        return False
    w = max(wheelsets, key=lambda i: energy[i])
    track = names.index(names[w].replace('wheelset', 'track'))
    return float(np.real(phi[w] * np.conj(phi[track]))) > 0.0


def _label(model: Model, kind: ModeKind, shape: dict[str, float]) -> str:
    group = {'p2': 'wheelset_bounce', 'track': 'track'}.get(kind, kind)
    parts = [
        f'{d.body} {"+" if shape[d.name] >= 0 else "-"}'
        for d in model.dofs
        if d.group == group and abs(shape[d.name]) >= _SHOWN
    ]
    return f'{_WORDS[kind]}: {", ".join(parts)}' if parts else _WORDS[kind]
