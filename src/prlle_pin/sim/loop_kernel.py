"""A compliant run's torques of one evaluation in one compiled call (numba).

On a coupled plant (compliant cuffs) each evaluation of the run's right-hand side
(`active_loop.ActiveLoop.f`) takes two computed torques on the controllers' internal model, on
a walking gait the ground's Jᵀf on that model at the device's and the child's angles and on the
plant and the moving pelvis's Δh, the assist split and the torque PIDs: about a dozen Pinocchio
calls and thirty numpy calls, each a microsecond or so of overhead around very little
arithmetic. `CompiledTerms` does all of it in one call of `loop_terms`, from the same models
(`tree_kernel`: Pinocchio's kinematics and recursive Newton–Euler, checked against it) and the
base motions Pinocchio's conventions give (`pelvis_root.RootedDynamics.base_motion`), for the
two cases that need speed: a normative gait with the pelvis turning and the ground on, and a
gait without walking loads (the paper's). `tests/test_cuff_kernel.py` runs both ways and
compares every logged column.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import pinocchio as pin

from .cuff_kernel import cuff_step
from .implicit_kernels import pid_derivative
from .tree_kernel import KinematicTables, inertia_table, point_forces, rnea_moving_base


def _model_tables(model) -> tuple:
    """A model's joint tables, inertias and armature for the kernels."""
    parents, axes, rotations, translations = KinematicTables(model, []).joints()
    armature = np.ascontiguousarray(np.asarray(model.armature, dtype=float))
    return parents, axes, rotations, translations, inertia_table(model), armature


@nb.njit(cache=True)
def _ctc(q, v, j, desired, kp, kd, model, base_v, base_a, out, command):
    """A computed torque on the rooted model: RNEA at q̈_cmd = q̈_d + K_d ė + K_p e."""
    for i in range(q.shape[0]):
        command[i] = (
            desired[2, j, i] + kd[i] * (desired[1, j, i] - v[i]) + kp[i] * (desired[0, j, i] - q[i])
        )
    joints = (model[0], model[1], model[2], model[3])
    rnea_moving_base(q, v, command, base_v, base_a, joints, model[4], model[5], out)


@nb.njit(cache=True)
def _split(terms, feed, qe, ve, s, split, drive, ex, cx, out, force, sdot):
    """`active_loop.ActiveLoop.split` into ``out`` and the plant's ``force`` (added to).

    τ_ref = C (τ_CTC − Jᵀf_e) + feed at the motors (zero elsewhere); τ_exo = τ_ref at the
    motors (ideal drives) or the torque loops' delivered torque (PIDs: ``drive`` holds the
    motors and their gains, `implicit_kernels.pid_derivative` their ṡ), −k q_e − d q̇_e at the
    passive joints; τ_child = τ_child,CTC − Jᵀf_c − τ_exo.
    """
    tau_ctc, child, foot_e, foot_c = terms[0], terms[1], terms[2], terms[3]
    n = ex.shape[0]
    for i in range(n):
        motor = split[3, i] != 0.0
        ref = split[0, i] * (tau_ctc[i] - foot_e[i]) + feed[i] if motor else 0.0
        out[2, i] = ref
        out[0, i] = ref if motor else -split[1, i] * qe[i] - split[2, i] * ve[i]
    motors, gains = drive
    if motors.shape[0] > 0:
        limit = gains[4]
        for k in range(motors.shape[0]):
            out[0, motors[k]] = min(max(s[k], -limit[k]), limit[k])
        refs = np.empty(motors.shape[0])
        for k in range(motors.shape[0]):
            refs[k] = out[2, motors[k]]
        pid_derivative(s, refs, gains, sdot)
    for i in range(n):
        out[1, i] = child[i] - foot_c[i] - out[0, i]
        force[ex[i]] += out[0, i]
        force[cx[i]] += out[1, i]


@nb.njit(cache=True)
def loop_terms(q, v, s, j, index, desired, gains, split, drive, model, plant, bases, feet, cuffs,
               out, force, sdot):  # fmt: skip
    """τ_exo, τ_child, τ_ref, the plant's generalised force and ṡ at half-step j.

    Args:
        q: The plant's joint angles [rad].
        v: Its rates [rad/s].
        s: The torque loops' states (`actuator.ActuatorBank`), empty with ideal drives.
        j: The half-step.
        index: (2, n) the device's and the child's joints in the plant's order.
        desired: (3, 2n+1, n) the desired q [rad], q̇ [rad/s], q̈ [rad/s²].
        gains: (5, n) rows: the device's K_p, K_d, the child's K_p, K_d, and the rotors'
            feed-forward coefficient (1 − C) N²J_m [kg·m²].
        split: (4, n) rows C, the passive spring [N·m/rad] and damper [N·m·s/rad], 1 at a motor.
        drive: (motor columns, the PIDs' (6, m) gains; no motors with ideal drives).
        model: The controllers' internal model (`_model_tables`).
        plant: The plant's.
        bases: (4, rows, 6) the base twists and accelerations (−g folded in) of the internal
            model and the plant; one row for a still base (then the plant has no Δh).
        feet: (internal bodies, points, forces, plant bodies, points, forces) of the ground
            (`walking_loads.FootLoad.packed`); no bodies: no ground.
        cuffs: `cuff_kernel.cuff_step`'s frames, springs, soles and outputs (the plant's
            `cuff_loop.CuffLoop`); no frames: a rigid plant, whose brace forces its own
            dynamics solve.
        out: (3, n) written: τ_exo, τ_child, τ_ref [N·m].
        force: (nv,) written: the plant's generalised force, the cuffs' Σ Jᵀw included [N·m].
        sdot: (3m,) written: the torque loops' state rates.

    Returns:
        `cuff_step`'s contact bits (−1 without cuffs).
    """
    ex, cx = index[0], index[1]
    n, nv = ex.shape[0], q.shape[0]
    qe, ve, qc, vc = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        qe[i], ve[i], qc[i], vc[i] = q[ex[i]], v[ex[i]], q[cx[i]], v[cx[i]]
    b = j if bases.shape[1] > 1 else 0
    terms, command = np.zeros((4, n)), np.empty(n)
    _ctc(qe, ve, j, desired, gains[0], gains[1], model, bases[0, b], bases[1, b], terms[0], command)
    feed = gains[4] * command
    _ctc(qc, vc, j, desired, gains[2], gains[3], model, bases[0, b], bases[1, b], terms[1], command)
    force[:] = 0.0
    if feet[0].shape[0] > 0:
        joints = (model[0], model[1], model[2], model[3])
        point_forces(qe, *joints, feet[0], feet[1][j], feet[2][j], terms[2])
        point_forces(qc, *joints, feet[0], feet[1][j], feet[2][j], terms[3])
        plant_joints = (plant[0], plant[1], plant[2], plant[3])
        point_forces(q, *plant_joints, feet[3], feet[4][j], feet[5][j], force)
    if bases.shape[1] > 1:  # Δh: the root's bias less the fixed model's own
        plant_joints = (plant[0], plant[1], plant[2], plant[3])
        zero, rooted, fixed = np.zeros(nv), np.empty(nv), np.empty(nv)
        rnea_moving_base(q, v, zero, bases[2, j], bases[3, j], plant_joints, plant[4], plant[5],
                         rooted)  # fmt: skip
        rnea_moving_base(q, v, zero, np.zeros(6), np.zeros(6), plant_joints, plant[4], plant[5],
                         fixed)  # fmt: skip
        for i in range(nv):
            force[i] -= rooted[i] - fixed[i]
    _split(terms, feed, qe, ve, s, split, drive, ex, cx, out, force, sdot)
    frames, springs, soles, state, pressing = cuffs
    if frames[0].shape[0] == 0:
        return -1
    plant_joints = (plant[0], plant[1], plant[2], plant[3])
    tau = np.empty(nv)
    code = cuff_step(q, v, plant_joints, frames, springs, soles, tau, state, pressing)
    for i in range(nv):
        force[i] += tau[i]
    return code


class CompiledTerms:
    """`loop_terms` bound to one run (an `ActiveLoop` on a coupled plant).

    Args:
        loop: The `active_loop.ActiveLoop`; its run walks with the pelvis turning and the
            ground on, or has no walking loads.
        split: `_split`'s gains (C, passive spring and damper, motors).
    """

    def __init__(self, loop, split: np.ndarray) -> None:
        run = loop.run
        self.index = np.array([run.ex, run.cx], dtype=np.int64)
        self.desired = np.ascontiguousarray(np.array(run.desired, dtype=float))
        dev, child = loop.device_ctc, loop.child_ctc
        feed = np.zeros(len(run.ex)) if loop.feed is None else loop.feed
        self.gains = np.array([dev.kp, dev.kd, child.kp, child.kd, feed], dtype=float)
        self.split = split
        self.model = _model_tables(run.internal)
        self.plant = _model_tables(run.target.model)
        bank = loop.drives.bank
        motors = np.flatnonzero(loop.drives.motor).astype(np.int64)
        if bank is None:
            self.drive = (motors[:0], np.zeros((6, 0)))
        else:
            self.drive = (motors, np.ascontiguousarray(bank.gains))
        self.states = 0 if bank is None else bank.state_size
        if run.walking_parts():
            grid, plant_feet, ctc_feet = run.walking_parts()
            internal_root, plant_root = run.rooted_parts()
            self.bases = np.array([*internal_root.base_motion(), *plant_root.base_motion()])
            self.feet = (*ctc_feet.packed(grid), *plant_feet.packed(grid))
        else:  # a still base under gravity; no ground
            still = np.zeros((1, 6))
            weight = still.copy()
            weight[0, :3] = -np.asarray(run.internal.gravity.linear)
            self.bases = np.array([still, weight, still, still])
            none = np.zeros(0, dtype=np.int64)
            self.feet = (none, np.zeros((1, 0, 3)), np.zeros((1, 0, 3)))
            self.feet = self.feet + self.feet
        self.shape = (3, len(run.ex)), run.target.model.nv
        self._no_state = np.zeros(0)
        self.target = run.target
        self.loop = getattr(run.target, "cuff_loop", None)  # compliant cuffs: in the same call
        if self.loop is None:
            none = np.zeros((4, 0, 6))  # the shapes `cuff_step` is compiled for, empty
            frames = (np.zeros(0, dtype=np.int64), np.zeros((0, 3, 3)), np.zeros((0, 3)))
            self.cuffs = (
                frames,
                np.zeros((2, 0, 6)),
                np.zeros((0, 4)),
                none,
                np.zeros(0, np.int64),
            )
        else:
            self.cuffs = self.loop.kernel_arguments()

    def __call__(self, q: np.ndarray, v: np.ndarray, s, j: int) -> tuple:
        """`ActiveLoop.f`: q̈ [rad/s²], the torque loops' ṡ and the torques [N·m].

        ṡ is None with ideal drives; the torques are (τ_exo, τ_child, τ_ref); fresh arrays
        each call.
        """
        out, force = np.empty(self.shape[0]), np.empty(self.shape[1])
        sdot = np.empty(self.states)
        code = loop_terms(
            q, v, self._no_state if s is None else s, j, self.index, self.desired, self.gains,
            self.split, self.drive, self.model, self.plant, self.bases, self.feet, self.cuffs,
            out, force, sdot,
        )  # fmt: skip
        if self.loop is None:
            acc = self.target.acceleration(q, v, force)
        else:
            self.loop.absorb(code)
            acc = pin.aba(self.target.model, self.target.data, q, v, force)
        return acc, (sdot if self.states else None), (out[0], out[1], out[2])
