"""The six cuffs' wrenches of one evaluation in one compiled call (numba).

The implicit step evaluates the cuffs a few thousand times a run, and in Python each evaluation
cost about 43 µs, almost all of it the per-call cost of some 110 small Pinocchio and numpy calls
(the brace frames' placements and twists, log₃ and J_log₃, the springs). Here one call does it
all in about 5 µs: the forward kinematics of the coupled model's revolute joints (placements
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

from .tree_kernel import (
    KinematicTables,
    _add,
    _add_torques,
    _cross,
    _mm,
    _mtm,
    _mtv,
    _mv,
    _sub,
    kinematics,
)

__all__ = ["KinematicTables", "cuff_step", "kinematics"]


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
    for i in range(n):  # the child's wrench on its frame C, the device's on E
        c, e = 2 * i, 2 * i + 1
        child_load, device_load = out_state[2, i], device[i]
        _add_torques(rot, pos, parents, axes, f_joint[c], world[0][c], world[1][c], child_load,
                     out_tau, work)  # fmt: skip
        _add_torques(rot, pos, parents, axes, f_joint[e], world[0][e], world[1][e], device_load,
                     out_tau, work)  # fmt: skip
    return code


@nb.njit(cache=True)
def cuff_stiffness(q, joints, frames, stiffness, damping, out_k, out_d):
    """The cuffs' K_q = Σ J_relᵀ K J_rel and D_q = Σ J_relᵀ D J_rel [N·m/rad, N·m·s/rad].

    J_rel = Ad(ᵒM_c⁻¹)(J_e − J_c), the world Jacobians of each cuff's device frame E and child
    frame C moved into C: a joint k of axis a_k at p_k under E (+) or C (−) gives the column
    ±(R_cᵀ (a_k × (p_c − p_k)), R_cᵀ a_k).

    Args:
        q: Joint angles [rad].
        joints: `KinematicTables.joints`.
        frames: `KinematicTables.frames` of the brace frames, child then device per cuff.
        stiffness: (n, 6) the acting springs' diagonals [N/m, N·m/rad].
        damping: (n, 6) the acting dampers' [N·s/m, N·m·s/rad].
        out_k: (nv, nv) written.
        out_d: (nv, nv) written.
    """
    parents, axes = joints[0], joints[1]
    f_joint, f_rot, f_pos = frames
    nj, n = parents.shape[0], f_joint.shape[0] // 2
    nv = nj - 1
    rot, pos, twist = np.empty((nj, 3, 3)), np.empty((nj, 3)), np.empty((nj, 6))
    kinematics(q, np.zeros(nv), parents, axes, joints[2], joints[3], rot, pos, twist)
    jac = np.zeros((6, nv))
    r_c, p_c, tmp = np.empty((3, 3)), np.empty(3), np.empty(3)
    axis, arm, moment = np.empty(3), np.empty(3), np.empty(3)
    out_k[:] = 0.0
    out_d[:] = 0.0
    for i in range(n):
        c, e = 2 * i, 2 * i + 1
        _mm(rot[f_joint[c]], f_rot[c], r_c)
        _mv(rot[f_joint[c]], f_pos[c], tmp)
        _add(pos[f_joint[c]], tmp, p_c)
        jac[:] = 0.0
        for f, sign in ((e, 1.0), (c, -1.0)):
            joint = f_joint[f]
            while joint > 0:
                _mv(rot[joint], axes[joint], axis)
                _sub(p_c, pos[joint], arm)
                _cross(axis, arm, moment)
                _mtv(r_c, moment, tmp)
                for r in range(3):
                    jac[r, joint - 1] += sign * tmp[r]
                _mtv(r_c, axis, tmp)
                for r in range(3):
                    jac[3 + r, joint - 1] += sign * tmp[r]
                joint = parents[joint]
        for a in range(nv):
            for b in range(nv):
                sk, sd = 0.0, 0.0
                for r in range(6):
                    product = jac[r, a] * jac[r, b]
                    sk += stiffness[i, r] * product
                    sd += damping[i, r] * product
                out_k[a, b] += sk
                out_d[a, b] += sd
