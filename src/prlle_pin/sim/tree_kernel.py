"""Compiled kinematics of a tree of revolute joints (numba), for the inner loops.

The compliant step and the walking loads evaluate the kinematics of the same models thousands
of times a run, and each Pinocchio call from Python costs about a microsecond of binding
overhead however small the model. These kernels do the same forward recursion as Pinocchio's
``forwardKinematics`` (placements ``oMi`` and local twists ``v``) and the generalised force
Jᵀw of wrenches and point forces, compiled, for models of one-degree-of-freedom revolute joints
(the project's URDFs: `KinematicTables` refuses anything else). `tests/test_cuff_kernel.py`
checks them against Pinocchio.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import pinocchio as pin


class KinematicTables:
    """A model's revolute joints (and some of its frames) as arrays for the kernels.

    Args:
        model: A model of one-degree-of-freedom revolute joints (RX, RY, RZ), configuration
            and velocity of joint i at index i − 1.
        frames: Frame ids (the brace frames: child then device per cuff), or none.

    Raises:
        ValueError: Another kind of joint.
    """

    AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}

    def __init__(self, model: pin.Model, frames) -> None:
        nj = model.njoints
        self.parents = np.zeros(nj, dtype=np.int64)
        self.axes = np.zeros((nj, 3))
        self.rotations = np.zeros((nj, 3, 3))
        self.translations = np.zeros((nj, 3))
        for i in range(1, nj):
            name = model.joints[i].shortname()
            if name not in self.AXES or model.idx_qs[i] != i - 1 or model.idx_vs[i] != i - 1:
                raise ValueError(f"joint {model.names[i]} ({name}): the kernel needs RX/RY/RZ")
            placement = model.jointPlacements[i]
            self.parents[i] = model.parents[i]
            self.axes[i, self.AXES[name]] = 1.0
            self.rotations[i] = placement.rotation
            self.translations[i] = placement.translation
        self.frame_joints = np.array([model.frames[f].parentJoint for f in frames], np.int64)
        self.frame_rotations = np.array([model.frames[f].placement.rotation for f in frames])
        self.frame_translations = np.array([model.frames[f].placement.translation for f in frames])

    def joints(self) -> tuple:
        """The joint arrays in `kinematics`' order."""
        return self.parents, self.axes, self.rotations, self.translations

    def frames(self) -> tuple:
        """The frame arrays in `cuff_step`'s order."""
        return self.frame_joints, self.frame_rotations, self.frame_translations


@nb.njit(cache=True, inline="always")
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@nb.njit(cache=True, inline="always")
def _mv(a, x, out):
    """Out = a x (3 × 3 by 3)."""
    for r in range(3):
        out[r] = a[r, 0] * x[0] + a[r, 1] * x[1] + a[r, 2] * x[2]


@nb.njit(cache=True, inline="always")
def _mtv(a, x, out):
    """Out = aᵀ x."""
    for r in range(3):
        out[r] = a[0, r] * x[0] + a[1, r] * x[1] + a[2, r] * x[2]


@nb.njit(cache=True, inline="always")
def _sub(a, b, out):
    """Out = a − b (3)."""
    for r in range(3):
        out[r] = a[r] - b[r]


@nb.njit(cache=True, inline="always")
def _add(a, b, out):
    """Out = a + b (3)."""
    for r in range(3):
        out[r] = a[r] + b[r]


@nb.njit(cache=True, inline="always")
def _mm(a, b, out):
    """Out = a b (3 × 3)."""
    for r in range(3):
        for c in range(3):
            out[r, c] = a[r, 0] * b[0, c] + a[r, 1] * b[1, c] + a[r, 2] * b[2, c]


@nb.njit(cache=True, inline="always")
def _mtm(a, b, out):
    """Out = aᵀ b (3 × 3)."""
    for r in range(3):
        for c in range(3):
            out[r, c] = a[0, r] * b[0, c] + a[1, r] * b[1, c] + a[2, r] * b[2, c]


@nb.njit(cache=True, inline="always")
def _axis_rotation(axis, angle, out):
    """Rodrigues: the rotation by ``angle`` [rad] about the unit ``axis``."""
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    x, y, z = axis[0], axis[1], axis[2]
    out[0, 0], out[0, 1], out[0, 2] = c + t * x * x, t * x * y - s * z, t * x * z + s * y
    out[1, 0], out[1, 1], out[1, 2] = t * x * y + s * z, c + t * y * y, t * y * z - s * x
    out[2, 0], out[2, 1], out[2, 2] = t * x * z - s * y, t * y * z + s * x, c + t * z * z


@nb.njit(cache=True)
def kinematics(q, v, parents, axes, rotations, translations, rot, pos, twist):
    """World placements and local twists of every joint (Pinocchio's ``oMi`` and ``v``).

    Args:
        q: Joint angles [rad].
        v: Joint rates [rad/s].
        parents: Each joint's parent (`KinematicTables.joints`, as the next three).
        axes: Each joint's unit axis in its own frame.
        rotations: Each joint's placement in its parent: rotation.
        translations: And translation [m].
        rot: (njoints, 3, 3) written: ᵒR_i.
        pos: (njoints, 3) written: ᵒp_i [m].
        twist: (njoints, 6) written: the joint's twist in its own frame (v [m/s], ω [rad/s]).
    """
    rot[0] = np.eye(3)
    pos[0] = 0.0
    twist[0] = 0.0
    local, turn = np.empty((3, 3)), np.empty((3, 3))
    tmp, tmp2 = np.empty(3), np.empty(3)
    for i in range(1, parents.shape[0]):
        parent = parents[i]
        _axis_rotation(axes[i], q[i - 1], turn)
        _mm(rotations[i], turn, local)  # ᵖR_i; ᵖp_i is the placement's translation
        _mm(rot[parent], local, rot[i])
        _mv(rot[parent], translations[i], tmp)
        _add(pos[parent], tmp, pos[i])
        # v_i = ⁱX_p v_p + S q̇: ω_i = Rᵀ ω_p, v_i = Rᵀ (v_p − p × ω_p)
        _cross(translations[i], twist[parent, 3:], tmp)
        _sub(twist[parent, :3], tmp, tmp2)
        _mtv(local, tmp2, twist[i, :3])
        _mtv(local, twist[parent, 3:], twist[i, 3:])
        for k in range(3):
            twist[i, 3 + k] += axes[i, k] * v[i - 1]


@nb.njit(cache=True, inline="always")
def _add_torques(rot, pos, parents, axes, joint, r_f, p_f, wrench, tau, work):
    """τ += Jᵀ w: a wrench on a frame (in its axes, about its origin) on every joint under it.

    With the frame at p_f and its wrench in the world (F, M): τ_k += a_kᵀ (M + (p_f − p_k) × F)
    for each joint k from the frame's parent joint to the root (a_k its world axis).
    """
    force, moment, axis, arm, tmp = work[0], work[1], work[2], work[3], work[4]
    _mv(r_f, wrench[:3], force)
    _mv(r_f, wrench[3:], moment)
    while joint > 0:
        _mv(rot[joint], axes[joint], axis)
        _sub(p_f, pos[joint], arm)
        _cross(arm, force, tmp)
        tau[joint - 1] += (
            axis[0] * (moment[0] + tmp[0])
            + axis[1] * (moment[1] + tmp[1])
            + axis[2] * (moment[2] + tmp[2])
        )
        joint = parents[joint]


@nb.njit(cache=True)
def point_forces(q, parents, axes, rotations, translations, bodies, points, forces, out):
    """Σ Jᵀf [N·m] of point forces on bodies: f in the world's axes, at points in the bodies'.

    Args:
        q: Joint angles [rad].
        parents: `KinematicTables.joints`, as the next three.
        axes: Each joint's unit axis.
        rotations: Each joint's placement rotation.
        translations: Each joint's placement translation [m].
        bodies: (k,) the joint each force pushes (0: none).
        points: (k, 3) where, in that joint's frame [m].
        forces: (k, 3) the forces, in the world's axes [N].
        out: (nv,) written.
    """
    nj = parents.shape[0]
    rot, pos, twist = np.empty((nj, 3, 3)), np.empty((nj, 3)), np.empty((nj, 6))
    kinematics(q, np.zeros(nj - 1), parents, axes, rotations, translations, rot, pos, twist)
    out[:] = 0.0
    work, world, at, wrench = np.empty((5, 3)), np.eye(3), np.empty(3), np.zeros(6)
    for i in range(bodies.shape[0]):
        joint = bodies[i]
        if joint <= 0:
            continue
        _mv(rot[joint], points[i], at)
        _add(pos[joint], at, at)
        wrench[:3] = forces[i]  # in the world's axes, about its point of application
        _add_torques(rot, pos, parents, axes, joint, world, at, wrench, out, work)


def inertia_table(model: pin.Model) -> np.ndarray:
    """(njoints, 13) each body's mass [kg], centre of mass (3) [m] and inertia about it (9)."""
    table = np.zeros((model.njoints, 13))
    for i, inertia in enumerate(model.inertias):
        table[i, 0] = inertia.mass
        table[i, 1:4] = inertia.lever
        table[i, 4:13] = inertia.inertia.reshape(-1)
    return table


@nb.njit(cache=True)
def rnea_moving_base(q, v, a, base_v, base_a, joints, inertias, armature, out):
    """The joint torques [N·m] for q̈ = ``a`` of a revolute tree whose base moves.

    Featherstone's recursive Newton–Euler algorithm, as Pinocchio's ``rnea`` with the tree
    behind a prescribed base: the base's spatial velocity and acceleration in its own frame
    (gravity folded into the latter as −g), every motion (linear, angular) and force (force,
    moment) in the body's frame, the rotors' armature times q̈ added.

    Args:
        q: Joint angles [rad].
        v: Rates [rad/s].
        a: Accelerations [rad/s²].
        base_v: (6,) the base's twist in its frame (v [m/s], ω [rad/s]).
        base_a: (6,) its spatial acceleration, −g included [m/s², rad/s²].
        joints: `KinematicTables.joints`.
        inertias: `inertia_table`.
        armature: (nv,) [kg·m²].
        out: (nv,) written.
    """
    parents, axes, rotations, translations = joints
    nj = parents.shape[0]
    vel, acc, frc = np.empty((nj, 6)), np.empty((nj, 6)), np.empty((nj, 6))
    local, turn = np.empty((nj, 3, 3)), np.empty((3, 3))
    vel[0], acc[0] = base_v, base_a
    work = np.empty((6, 3))
    tmp, tmp2, lin, ang, sq, mom = work[0], work[1], work[2], work[3], work[4], work[5]
    for i in range(1, nj):
        p = parents[i]
        _axis_rotation(axes[i], q[i - 1], turn)
        _mm(rotations[i], turn, local[i])
        r, t = local[i], translations[i]
        # ⁱX_p m = (Rᵀ(m − t × m_w), Rᵀ m_w), for the twist and the acceleration
        _cross(t, vel[p, 3:], tmp)
        _sub(vel[p, :3], tmp, tmp2)
        _mtv(r, tmp2, vel[i, :3])
        _mtv(r, vel[p, 3:], vel[i, 3:])
        _cross(t, acc[p, 3:], tmp)
        _sub(acc[p, :3], tmp, tmp2)
        _mtv(r, tmp2, acc[i, :3])
        _mtv(r, acc[p, 3:], acc[i, 3:])
        for k in range(3):
            sq[k] = axes[i, k] * v[i - 1]
            vel[i, 3 + k] += sq[k]
        # a_i += S q̈ + v_i × S q̇ (S q̇ angular only: (v × Sq̇, ω × Sq̇))
        _cross(vel[i, :3], sq, lin)
        _cross(vel[i, 3:], sq, ang)
        for k in range(3):
            acc[i, k] += lin[k]
            acc[i, 3 + k] += ang[k] + axes[i, k] * a[i - 1]
        # I m = (m (m_v − c × m_ω), I_c m_ω + c × f): f_i = I a_i + v_i ×* (I v_i)
        mass, lever, inertia = inertias[i, 0], inertias[i, 1:4], inertias[i, 4:13]
        _cross(lever, acc[i, 3:], tmp)
        for k in range(3):
            lin[k] = mass * (acc[i, k] - tmp[k])
        _cross(lever, lin, tmp)
        for k in range(3):
            frc[i, k] = lin[k]
            frc[i, 3 + k] = (
                inertia[3 * k] * acc[i, 3]
                + inertia[3 * k + 1] * acc[i, 4]
                + inertia[3 * k + 2] * acc[i, 5]
                + tmp[k]
            )
        _cross(lever, vel[i, 3:], tmp)
        for k in range(3):
            lin[k] = mass * (vel[i, k] - tmp[k])  # the momentum's force part h_f
        _cross(lever, lin, tmp)
        for k in range(3):
            mom[k] = (
                inertia[3 * k] * vel[i, 3]
                + inertia[3 * k + 1] * vel[i, 4]
                + inertia[3 * k + 2] * vel[i, 5]
                + tmp[k]
            )  # its moment h_n
        # v ×* h = (ω × h_f, ω × h_n + v × h_f)
        _cross(vel[i, 3:], lin, ang)
        _cross(vel[i, 3:], mom, tmp)
        _cross(vel[i, :3], lin, tmp2)
        for k in range(3):
            frc[i, k] += ang[k]
            frc[i, 3 + k] += tmp[k] + tmp2[k]
    for i in range(nj - 1, 0, -1):
        out[i - 1] = (
            axes[i, 0] * frc[i, 3] + axes[i, 1] * frc[i, 4] + axes[i, 2] * frc[i, 5]
        ) + armature[i - 1] * a[i - 1]
        p = parents[i]
        if p > 0:  # ᵖX_i* f: (R f, R n + t × R f)
            _mv(local[i], frc[i, :3], lin)
            _mv(local[i], frc[i, 3:], ang)
            _cross(translations[i], lin, tmp)
            for k in range(3):
                frc[p, k] += lin[k]
                frc[p, 3 + k] += ang[k] + tmp[k]
