"""A compliant walking run's torques of one evaluation in one compiled call (numba).

On a coupled plant with ideal drives walking a normative gait with its pelvis turning, each
evaluation of the run's right-hand side (`active_loop.ActiveLoop.f`) takes two computed
torques on the controllers' rooted internal model, the ground's Jᵀf on that model at the
device's and the child's angles and on the plant, the moving pelvis's Δh on the plant, and the
assist split: about a dozen Pinocchio calls and thirty numpy calls, each a microsecond or so of
overhead around very little arithmetic. `CompiledTerms` does all of it in one call of
`walking_terms`, from the same models (`tree_kernel`: the kinematics and recursive
Newton–Euler of Pinocchio's, checked against it) and the base motions Pinocchio gives
(`pelvis_root.RootedDynamics.base_motion`). `tests/test_cuff_kernel.py` runs a walking run
both ways and compares every logged column.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .implicit_kernels import split_ideal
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
def walking_terms(q, v, j, index, desired, gains, split, model, plant, bases, feet, out, force):
    """τ_exo, τ_child, τ_ref and the plant's generalised force but the cuffs, at half-step j.

    Args:
        q: The plant's joint angles [rad].
        v: Its rates [rad/s].
        j: The half-step.
        index: (2, n) the device's and the child's joints in the plant's order.
        desired: (3, 2n+1, n) the desired q [rad], q̇ [rad/s], q̈ [rad/s²].
        gains: (5, n) rows: the device's K_p, K_d, the child's K_p, K_d, and the rotors'
            feed-forward coefficient (1 − C) N²J_m [kg·m²].
        split: `split_ideal`'s gains (C, passive spring, damper, motor).
        model: The controllers' internal model (`_model_tables`).
        plant: The plant's.
        bases: (4, 2n+1, 6) the base twists and accelerations of the internal model's and the
            plant's rooted twins (`RootedDynamics.base_motion`).
        feet: (internal bodies, points, forces, plant bodies, points, forces) of the ground
            (`walking_loads.FootLoad`'s packed grid).
        out: (3, n) written: τ_exo, τ_child, τ_ref [N·m].
        force: (nv,) written: the plant's generalised force but the cuffs' [N·m].
    """
    ex, cx = index[0], index[1]
    n = ex.shape[0]
    qe, ve, qc, vc = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        qe[i], ve[i], qc[i], vc[i] = q[ex[i]], v[ex[i]], q[cx[i]], v[cx[i]]
    tau_ctc, child, command = np.empty(n), np.empty(n), np.empty(n)
    _ctc(qe, ve, j, desired, gains[0], gains[1], model, bases[0, j], bases[1, j], tau_ctc, command)
    feed = gains[4] * command
    _ctc(qc, vc, j, desired, gains[2], gains[3], model, bases[0, j], bases[1, j], child, command)
    joints = (model[0], model[1], model[2], model[3])
    foot_e, foot_c = np.empty(n), np.empty(n)
    point_forces(qe, *joints, feet[0], feet[1][j], feet[2][j], foot_e)
    point_forces(qc, *joints, feet[0], feet[1][j], feet[2][j], foot_c)
    # the plant: the ground's Jᵀf less Δh, the root's bias less the fixed model's own
    plant_joints = (plant[0], plant[1], plant[2], plant[3])
    point_forces(q, *plant_joints, feet[3], feet[4][j], feet[5][j], force)
    zero = np.zeros(q.shape[0])
    rooted, fixed = np.empty(q.shape[0]), np.empty(q.shape[0])
    rnea_moving_base(q, v, zero, bases[2, j], bases[3, j], plant_joints, plant[4], plant[5], rooted)
    rnea_moving_base(q, v, zero, np.zeros(6), np.zeros(6), plant_joints, plant[4], plant[5], fixed)
    for i in range(q.shape[0]):
        force[i] -= rooted[i] - fixed[i]
    split_ideal(tau_ctc, child, foot_e, foot_c, feed, qe, ve, split, ex, cx, out, force)


class CompiledTerms:
    """`walking_terms` bound to one run (an `ActiveLoop` on a coupled plant, ideal drives).

    Args:
        loop: The `active_loop.ActiveLoop`; its run walks with the pelvis turning.
        split: `split_ideal`'s gains.
    """

    def __init__(self, loop, split: np.ndarray) -> None:
        run = loop.run
        grid, plant_feet, ctc_feet = run._walking
        internal_root, plant_root = run._rooted
        self.index = np.array([run.ex, run.cx], dtype=np.int64)
        self.desired = np.ascontiguousarray(np.array(run.desired, dtype=float))
        dev, child = loop.device_ctc, loop.child_ctc
        feed = np.zeros(len(run.ex)) if loop.feed is None else loop.feed
        self.gains = np.array([dev.kp, dev.kd, child.kp, child.kd, feed], dtype=float)
        self.split = split
        self.model = _model_tables(run.internal)
        self.plant = _model_tables(run.target.model)
        self.bases = np.array([*internal_root.base_motion(), *plant_root.base_motion()])
        self.feet = (*ctc_feet.packed(grid), *plant_feet.packed(grid))
        self.out, self.force = np.empty((3, len(run.ex))), np.empty(run.target.model.nv)

    def __call__(self, q: np.ndarray, v: np.ndarray, j: int) -> tuple[np.ndarray, np.ndarray]:
        """(τ_exo, τ_child, τ_ref) (3, n) [N·m] and the plant's force but the cuffs' [N·m].

        Fresh arrays each call (the caller keeps them).
        """
        out, force = np.empty_like(self.out), np.empty_like(self.force)
        walking_terms(
            q, v, j, self.index, self.desired, self.gains, self.split, self.model,
            self.plant, self.bases, self.feet, out, force,
        )  # fmt: skip
        return out, force
