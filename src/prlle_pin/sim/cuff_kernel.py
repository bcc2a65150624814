"""The six cuffs' wrenches of one evaluation in one compiled call (numba).

The implicit step evaluates the cuffs a few thousand times a run, and in Python each evaluation
cost about 43 µs, almost all of it the per-call cost of some 110 small Pinocchio and numpy calls
(the brace frames' placements and twists, log₃ and J_log₃, the springs). Here one call does it
all in about 3 µs: the forward kinematics of the coupled model's revolute joints (placements
and local twists, Featherstone's recursion as Pinocchio's ``forwardKinematics``), the twelve
brace frames, and the springs of `sim.cuffs.cuff_wrenches` (its docstring has the formulas),
the soles switching on their force (`cuffs.sole_presses`). `tests/test_cuff_kernel.py` checks
the kinematics against Pinocchio and the wrenches against the vectorised form.

With E the device's brace frame seen from the child's C (R, p = ᶜM_e) and the relative twist
of E in E, ν = v_e − ᵉX_c v_c: ṗ = R ν_lin and φ̇ = J_log₃ ν_ang; Q = −K (p, φ) − D (ṗ, φ̇); the
wrench on E (in E) is (Rᵀ Q_p, J_log₃ᵀ Q_φ) and the child's (in C) is minus its transform.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import pinocchio as pin


class KinematicTables:
    """The coupled model's revolute joints and brace frames as arrays for the kernel.

    Args:
        model: A model of one-degree-of-freedom revolute joints (RX, RY, RZ), configuration
            and velocity of joint i at index i − 1.
        frames: Frame ids, child then device per cuff.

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
def _log3(r, out):
    """log₃ of a rotation (Pinocchio's ``log3``): the rotation vector [rad]; returns θ."""
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    cos_t = min(1.0, max(-1.0, 0.5 * (trace - 1.0)))
    out[0] = r[2, 1] - r[1, 2]
    out[1] = r[0, 2] - r[2, 0]
    out[2] = r[1, 0] - r[0, 1]
    # θ from both its sine and cosine: exact near 0 (where arccos loses half the digits)
    sin_t = 0.5 * np.sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2])
    theta = np.arctan2(sin_t, cos_t)
    if theta < 1e-4:
        out *= 0.5 * (1.0 + theta * theta / 6.0)
    elif theta < np.pi - 1e-2:
        out *= 0.5 * theta / np.sin(theta)
    else:  # near π: the axis from the diagonal, its sign from the skew part
        for k in range(3):
            sign = 1.0 if out[k] >= 0.0 else -1.0
            value = (r[k, k] - cos_t) / (1.0 - cos_t)
            out[k] = sign * theta * np.sqrt(max(value, 0.0))
    return theta


@nb.njit(cache=True, inline="always")
def _jlog3(theta, w, out):
    """J_log₃ at the rotation vector ``w`` of angle ``theta`` (Pinocchio's ``Jlog3``)."""
    t2 = theta * theta
    if theta < 1e-2:  # Taylor: the closed form cancels (to about 1e-12 here)
        alpha = 1.0 - t2 / 12.0 - t2 * t2 / 720.0
        beta = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    else:
        half = np.sin(0.5 * theta)
        ratio = np.sin(theta) / (2.0 * half * half)  # sin θ / (1 − cos θ)
        alpha = 0.5 * theta * ratio
        beta = 1.0 / (theta * theta) - 0.5 * ratio / theta
    for a in range(3):
        for b in range(3):
            out[a, b] = beta * w[a] * w[b]
        out[a, a] += alpha
    out[0, 1] -= 0.5 * w[2]
    out[0, 2] += 0.5 * w[1]
    out[1, 0] += 0.5 * w[2]
    out[1, 2] -= 0.5 * w[0]
    out[2, 0] -= 0.5 * w[1]
    out[2, 1] += 0.5 * w[0]


@nb.njit(cache=True, inline="always")
def _frame(rot, pos, twist, f_joint, f_rot, f_pos, r_out, p_out, v_out, work):
    """A frame's world placement and its twist in its own axes (Pinocchio's LOCAL)."""
    tmp, tmp2 = work[0], work[1]
    _mm(rot[f_joint], f_rot, r_out)
    _mv(rot[f_joint], f_pos, tmp)
    _add(pos[f_joint], tmp, p_out)
    _cross(f_pos, twist[f_joint, 3:], tmp)
    _sub(twist[f_joint, :3], tmp, tmp2)
    _mtv(f_rot, tmp2, v_out[:3])
    _mtv(f_rot, twist[f_joint, 3:], v_out[3:])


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


@nb.njit(cache=True, inline="always")
def _relative(rot, pos, twist, f_joint, f_rot, f_pos, i, r, p, nu, world, work):
    """Cuff ``i``'s ᶜM_e (R, p) and the relative twist ν = v_e − ᵉX_c v_c in E.

    ``world``: (rotations (2n, 3, 3), positions (2n, 3)) written: the two frames' placements.
    ``work``: (16, 3) scratch.
    """
    r_c, r_e = world[0][2 * i], world[0][2 * i + 1]
    p_c, p_e = world[1][2 * i], world[1][2 * i + 1]
    tmp, tmp2 = work[8], work[9]
    v_c, v_e = work[12:14].reshape(6), work[14:16].reshape(6)
    c, e = 2 * i, 2 * i + 1
    _frame(rot, pos, twist, f_joint[c], f_rot[c], f_pos[c], r_c, p_c, v_c, work[10:12])
    _frame(rot, pos, twist, f_joint[e], f_rot[e], f_pos[e], r_e, p_e, v_e, work[10:12])
    _mtm(r_c, r_e, r)
    _sub(p_e, p_c, tmp)
    _mtv(r_c, tmp, p)
    # ᵉX_c v_c: ω = Rᵀ ω_c, v = Rᵀ (v_c − p × ω_c)
    _cross(p, v_c[3:], tmp)
    _sub(v_c[:3], tmp, tmp2)
    _mtv(r, tmp2, tmp)
    _sub(v_e[:3], tmp, nu[:3])
    _mtv(r, v_c[3:], tmp)
    _sub(v_e[3:], tmp, nu[3:])


@nb.njit(cache=True)
def cuff_step(q, v, joints, frames, springs, soles, out_tau, out_state, pressing):
    """Every cuff's wrench at (q, q̇), written into the output arrays.

    Args:
        q: The coupled model's joint angles [rad].
        v: Its joint rates [rad/s].
        joints: `KinematicTables.joints`.
        frames: `KinematicTables.frames` of the brace frames, child then device per cuff.
        springs: (2, n, 6) the cuffs' stiffness [N/m, N·m/rad] and damping diagonals
            [N·s/m, N·m·s/rad].
        soles: (m, 4) per unilateral sole: its cuff row, sign, sole axis and strap axis
            (`cuffs.sole_presses`); no rows: every spring bilateral.
        out_tau: (nv,) written: the cuffs' generalised force Σ Jᵀ w [N·m] on both trees.
        out_state: (4, n, 6) written: y = (p, φ), ẏ, the child's wrench in C (f [N], τ [N·m])
            and the damping acting [N·s/m, N·m·s/rad].
        pressing: (m,) written: 1 where the sole presses.

    Returns:
        The soles' contact as bits: Σ 2ˢ over the soles s that press.
    """
    f_joint, f_rot, f_pos = frames
    n = f_joint.shape[0] // 2
    nj = joints[0].shape[0]
    rot, pos, twist = np.empty((nj, 3, 3)), np.empty((nj, 3)), np.empty((nj, 6))
    kinematics(q, v, joints[0], joints[1], joints[2], joints[3], rot, pos, twist)
    nu, work = np.empty(6), np.empty((16, 3))
    rots, jlogs, offsets = np.empty((n, 3, 3)), np.empty((n, 3, 3)), np.empty((n, 3))
    world = (np.empty((2 * n, 3, 3)), np.empty((2 * n, 3)))
    y, y_dot = out_state[0], out_state[1]
    for i in range(n):
        _relative(rot, pos, twist, f_joint, f_rot, f_pos, i, rots[i], offsets[i], nu, world, work)
        theta = _log3(rots[i], y[i, 3:])
        _jlog3(theta, y[i, 3:], jlogs[i])
        y[i, :3] = offsets[i]
        _mv(rots[i], nu[:3], y_dot[i, :3])
        _mv(jlogs[i], nu[3:], y_dot[i, 3:])
    stiffness = springs[0].copy()
    damping = springs[1].copy()
    for s in range(soles.shape[0]):  # the sole where its own force pushes, else the strap
        row, sign = int(soles[s, 0]), soles[s, 1]
        sole, strap = int(soles[s, 2]), int(soles[s, 3])
        force = stiffness[row, sole] * y[row, sole] + damping[row, sole] * y_dot[row, sole]
        pressing[s] = 1 if sign * force >= 0.0 else 0
        if pressing[s] == 0:
            stiffness[row, sole] = stiffness[row, strap]
            damping[row, sole] = damping[row, strap]
    out_state[3] = damping
    code = 0
    for s in range(soles.shape[0]):
        code += pressing[s] << s
    force, wrench, child, tmp = np.empty(6), np.empty(6), np.empty(6), np.empty(3)
    device = np.empty((n, 6))
    for i in range(n):
        for k in range(6):
            force[k] = -stiffness[i, k] * y[i, k] - damping[i, k] * y_dot[i, k]
        _mtv(rots[i], force[:3], wrench[:3])  # on E, in E
        _mtv(jlogs[i], force[3:], wrench[3:])
        # the child's, in C: −ᶜX_e* w: f = −R f_E, τ = −R τ_E + p × f
        _mv(rots[i], wrench[:3], child[:3])
        _mv(rots[i], wrench[3:], child[3:])
        child *= -1.0
        _cross(offsets[i], child[:3], tmp)
        child[3:] += tmp
        out_state[2, i] = child
        device[i] = wrench
    out_tau[:] = 0.0
    parents, axes = joints[0], joints[1]
    for i in range(n):
        for f in (2 * i, 2 * i + 1):
            load = out_state[2, i] if f == 2 * i else device[i]
            _add_torques(
                rot, pos, parents, axes, f_joint[f], world[0][f], world[1][f], load, out_tau, work
            )
    return code
