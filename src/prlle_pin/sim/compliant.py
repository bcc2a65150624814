"""Compliant braces: a spring–damper cuff between each child segment and its exoskeleton brace.

Each cuff (`sim.cuffs`: stiff and soft in different directions of the child's brace frame, the
foot standing on the device's plate through a stiff sole) stores U = ½ pᵀK_t p + ½ φᵀK_r φ for
the displacement p and rotation φ of the device's brace frame seen from the child's, and
dissipates through its dampers; its wrenches act on both trees as external forces in ABA, so
misaligned joints strain the cuffs instead of locking them, and with D = 0 the energy of the
coupled system is conserved (a test). The cuffs' values are the device's (`model.cuffs`:
defaults from published soft-tissue measurements scaled to the child's segment, sources in
``data/cuff_tissue.csv``); `BraceCompliance` gives today's single values to every cuff at once.
The rigid-brace result is the limit of this model as every stiffness grows together (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ParameterError
from ..model.device_parts import BRACE_DEFAULTS
from ..model.parameters import ModelParameters
from ..model.urdf import BRACE_FRAMES
from ..naming import BRACE_NAMES, SIDES
from .braces import coupled_model
from .cuff_kernel import cuff_stiffness
from .cuff_loop import CuffLoop
from .cuffs import (
    FOOT_ROWS,
    SOLE_AXIS,
    SOLE_SIGNS,
    CuffSet,
    cross,
    cuff_set,
    cuff_wrenches,
    mul,
    tmul,
    unilateral_sole,
)
from .misalignment import misalign, parse_misalignment

#: Largest |λ| dt of RK4's stability region on the real and imaginary axes, with a margin.
RK4_STABLE = 2.5


@dataclass(frozen=True)
class BraceCompliance:
    """One stiffness and damping for every cuff and direction of a kind (today's single values).

    Each value given sets it for every cuff (translational: normal, shear and the foot's sole;
    rotational: torsion and bending), over the device's cuffs; None leaves the device's value.
    The defaults are the toolkit's former single values, which make the foot's sole a 5 kN/m
    spring under the stance load (a collapsed gait, see docs/braces.md).

    Attributes:
        translational_stiffness: [N/m].
        rotational_stiffness: [N·m/rad].
        translational_damping: [N·s/m].
        rotational_damping: [N·m·s/rad].
    """

    translational_stiffness: float | None = BRACE_DEFAULTS["translational_stiffness"]
    rotational_stiffness: float | None = BRACE_DEFAULTS["rotational_stiffness"]
    translational_damping: float | None = BRACE_DEFAULTS["translational_damping"]
    rotational_damping: float | None = BRACE_DEFAULTS["rotational_damping"]

    def __post_init__(self) -> None:
        for name in ("translational_stiffness", "rotational_stiffness"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0.0):
                raise ParameterError(name, value, "a positive number")
        for name in ("translational_damping", "rotational_damping"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value >= 0.0):
                raise ParameterError(name, value, "a non-negative number")

    def scaled(self, factor: float) -> BraceCompliance:
        """Every stiffness times ``factor``, damping times √factor (same damping ratio)."""
        root = float(np.sqrt(factor))

        def times(value, by):
            return None if value is None else value * by

        return BraceCompliance(
            times(self.translational_stiffness, factor),
            times(self.rotational_stiffness, factor),
            times(self.translational_damping, root),
            times(self.rotational_damping, root),
        )


class CompliantCoupledPlant:
    """Child and exoskeleton trees of both legs joined by compliant cuffs (20 joints).

    Args:
        params: Parameter set.
        compliance: None (the device's cuffs), a `sim.cuffs.CuffSet`, or a `BraceCompliance`
            giving every cuff the same translational and rotational values.
        misalignment: {joint: offset [m]} or ``"knee=0.02,…"`` (see `misalignment.py`).

    Attributes:
        model: The coupled `pinocchio.Model` (misaligned if asked).
        index: Exoskeleton joint indices in SIDES × JOINTS order.
        child_index: Child joint indices in the same order.
        cuffs: The `CuffSet`.
    """

    coupled = True

    def __init__(
        self,
        params: ModelParameters,
        compliance: BraceCompliance | CuffSet | None = None,
        misalignment=None,
    ) -> None:
        self.params = params
        self.cuffs = cuff_set(params, compliance)
        self.misalignment = parse_misalignment(misalignment)
        model, self.index, self.child_index = coupled_model(params)
        self.model = misalign(model, self.misalignment) if self.misalignment else model
        self.data = self.model.createData()
        m = self.model
        self._frames = [(m.getFrameId(child), m.getFrameId(exo)) for child, exo in BRACE_FRAMES]
        ids = [f for pair in self._frames for f in pair]  # c0, e0, c1, e1, …
        self._joints = [m.frames[f].parentJoint for f in ids]
        rot = np.array([m.frames[f].placement.rotation for f in ids])
        trans = np.array([m.frames[f].placement.translation for f in ids])
        self._place = (rot, trans)
        self._k = self.cuffs.stiffness.reshape(-1, 6)
        self._d = self.cuffs.damping.reshape(-1, 6)
        self._jacobian_data = m.createData()
        self._loop = CuffLoop(m, self._frames, self._k, self._d)
        self._lower = np.tril_indices(m.nv, -1)
        self._acting: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def _frame_state(self, q: np.ndarray, v: np.ndarray | None):
        """World poses and local velocities of the 12 brace frames (kinematics already run)."""
        d = self.data
        rot_p, trans_p = self._place
        oms = [d.oMi[j] for j in self._joints]
        r_i = np.array([o.rotation for o in oms])
        p_i = np.array([o.translation for o in oms])
        r_f = r_i @ rot_p
        p_f = p_i + mul(r_i, trans_p)
        if v is None:
            zero = np.zeros((len(oms) // 2, 3))
            return r_f, p_f, (zero, zero, zero, zero)
        motions = [d.v[j] for j in self._joints]
        lin = np.array([mo.linear for mo in motions])
        ang = np.array([mo.angular for mo in motions])
        # the frame's velocity in its own axes: ω_f = R_pᵀ ω, v_f = R_pᵀ (v + ω × t_p)
        w_f = tmul(rot_p, ang)
        v_f = tmul(rot_p, lin + cross(ang, trans_p))
        return r_f, p_f, (v_f[0::2], w_f[0::2], v_f[1::2], w_f[1::2])

    def vectorised_wrenches(self, q: np.ndarray, v: np.ndarray) -> dict[str, np.ndarray]:
        """The same wrenches by `cuffs.cuff_wrenches` (all six cuffs in numpy), for checks."""
        pin.forwardKinematics(self.model, self.data, q, v)
        r_f, p_f, twists = self._frame_state(q, v)
        poses = (r_f[0::2], p_f[0::2], r_f[1::2], p_f[1::2])
        return cuff_wrenches(poses, twists, self._k, self._d)

    def spring_energy(self, q: np.ndarray) -> float:
        """The energy stored in every cuff at ``q`` [J]."""
        pin.forwardKinematics(self.model, self.data, q)
        r_f, p_f, twists = self._frame_state(q, None)
        poses = (r_f[0::2], p_f[0::2], r_f[1::2], p_f[1::2])
        return float(np.sum(cuff_wrenches(poses, twists, self._k, self._d)["energy"]))

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ [rad/s²] by ABA for torques τ [N·m] and the cuffs' wrenches (their Σ Jᵀ w)."""
        return pin.aba(self.model, self.data, q, v, tau + self._loop.update(q, v))

    def brace_wrenches(self) -> np.ndarray:
        """Array (2, 3, 6): per side and brace, the last wrench on the child (f [N], τ [N·m]).

        Expressed in the child's brace frame (x along the segment, y normal to it in the
        sagittal plane), the same convention as the rigid `CoupledPlant`.
        """
        if not self._loop.ready():
            return np.full((len(SIDES), len(BRACE_NAMES), 6), np.nan)
        return self.cuff_log(self._loop.state()[None])[0][0].copy()

    def brace_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The last call's cuff deflection |p| [m] and dissipated power [W], each (2, 3)."""
        shape = (len(SIDES), len(BRACE_NAMES))
        if not self._loop.ready():
            nan = np.full(shape, np.nan)
            return nan, nan.copy()
        _, deflection, power = self.cuff_log(self._loop.state()[None])
        return deflection[0], power[0]

    @property
    def cuff_loop(self) -> CuffLoop:
        """The cuffs' evaluator (`cuff_loop.CuffLoop`), for a caller that runs its kernel."""
        return self._loop

    def cuff_snapshot(self) -> np.ndarray:
        """The last evaluation's cuff state (4, 6, 6): y, ẏ, the child's wrench, damping.

        A view, overwritten by the next evaluation: copy it to keep it (`cuff_log` reads rows).
        """
        return self._loop.state()

    @staticmethod
    def cuff_log(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`brace_wrenches` and `brace_state` of many `cuff_snapshot` rows (k, 4, 6, 6) at once.

        Returns:
            The child's wrenches (k, 2, 3, 6) [N, N·m], deflections |p| (k, 2, 3) [m] and the
            dampers' power (k, 2, 3) [W].
        """
        shape = (len(rows), len(SIDES), len(BRACE_NAMES))
        wrenches = rows[:, 2].reshape(*shape, 6)
        deflection = np.linalg.norm(rows[:, 0, :, :3], axis=-1).reshape(shape)
        power = np.sum(rows[:, 3] * rows[:, 1] ** 2, axis=-1).reshape(shape)
        return wrenches, deflection, power

    def brace_errors(self, q: np.ndarray) -> np.ndarray:
        """Pose error of every brace [max |log6| component, m and rad], shape (6,)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return np.array(
            [
                float(np.max(np.abs(pin.log6(self.data.oMf[c].actInv(self.data.oMf[e])).vector)))
                for c, e in self._frames
            ]
        )

    def joint_stiffness(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """M(q), and the cuffs' K_q = Σ J_relᵀ K J_rel and D_q = Σ J_relᵀ D J_rel at ``q``.

        J_rel maps q̇ to the relative twist of each device brace frame seen from the child's
        (in the latter's axes to first order); the matrices are the cuffs' linearisation in
        joint space, used by the implicit step's Newton iterations and the RK4 step limit.
        """
        m = self.model
        d = self._jacobian_data
        mass = pin.crba(m, d, q).copy()
        lower = self._lower
        mass[lower] = mass.T[lower]  # crba fills the upper triangle
        # the springs acting here: each sole, or its instep strap where the sole's force would
        # pull (`cuffs.sole_presses`), as the last evaluation found them (at this q in the
        # implicit step); without one, from the displacement p in C alone
        if self._loop.ready():
            key = self._loop.pressing
            pressing = np.array(key)
        else:
            pin.framesForwardKinematics(m, d, q)
            omf = d.oMf
            offsets = [omf[c].actInv(omf[e]).translation for c, e in self._frames]
            pressing = SOLE_SIGNS * np.array(offsets)[FOOT_ROWS, SOLE_AXIS] >= 0.0
            key = tuple(bool(p) for p in pressing)
        self.linearised_at = key
        springs = self._acting.get(key)
        if springs is None:  # four combinations at most
            springs = self._acting[key] = (
                unilateral_sole(self._k, pressing),
                unilateral_sole(self._d, pressing),
            )
        kq, dq = np.empty_like(mass), np.empty_like(mass)
        # J_rel = Ad(ᶜM_e) J_e − J_c (local) = Ad(ᵒM_c⁻¹)(J_e − J_c) in the world, compiled
        # (`cuff_kernel.cuff_stiffness`; `tests/test_cuffs.py` checks it by frame Jacobians)
        cuff_stiffness(q, *self._loop.tables(), *springs, kq, dq)
        return mass, kq, dq

    def contact_state(self) -> tuple:
        """Which feet pressed on their soles at the last wrench evaluation (right, left)."""
        return self._loop.pressing if self._loop.ready() else ()

    def max_stable_dt(self, q: np.ndarray | None = None) -> float:
        """Largest RK4 step [s] that the brace springs allow, from the stiffest mode at ``q``.

        The braces add K_q and D_q (`joint_stiffness`) to the joint-space dynamics; the
        fastest rate is the largest of √eig(M⁻¹K_q) and eig(M⁻¹D_q).
        """
        q = pin.neutral(self.model) if q is None else q
        mass, kq, dq = self.joint_stiffness(q)
        inv = np.linalg.inv(mass)
        omega = np.sqrt(np.max(np.abs(np.linalg.eigvals(inv @ kq))))
        rate = np.max(np.abs(np.linalg.eigvals(inv @ dq)))
        return RK4_STABLE / max(omega, rate)
