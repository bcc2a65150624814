"""The active loop's torques linearised for the implicit step's Newton matrix.

The implicit step (`sim.implicit`) solves for each step's accelerations by Newton. Its matrix
needs the derivatives of everything f depends on, not only the cuffs' springs: the two
computed-torque controllers feed back ∂τ/∂q̇ = −M_int K_d (with the step's γ′h about 6 % of M at
10 ms, the term that held the Newton contraction at about 0.1 per iteration when it was
missing), ∂τ/∂q = −M_int K_p, the passive joints' springs and dampers, and the torque PIDs'
states, which the delivered torque follows and whose reference follows the device's
computed torque. Here (lumped order of the controllers' internal model, `RunSetup.ex` and
``cx`` placing it in the plant's):

- τ_exo = C τ_CTC(q_e, q̇_e) on the motors with ideal or saturating drives (the PID: its state),
  −k q_e − d q̇_e on the passive joints;
- τ_child = τ_CTC(q_c, q̇_c) − τ_exo;
- τ_ref = C τ_CTC(q_e, q̇_e) + (1 − C) N²J_m q̈_cmd, the PID's input.

What is left out only slows Newton, never changes its answer (f is evaluated in full at every
iterate): the cuffs' geometric stiffness under load (the wrenches turning with the frames and
the Jacobians moving under them: a few kN·m/rad in stance against K_q's 3·10⁵, so free walking
converges at about 0.06 an iteration), the ground's Jᵀf through J(q), the moving pelvis's
velocity terms, gravity's ∂G/∂q and the Coriolis terms' derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .implicit_kernels import loop_feedback


@dataclass
class Linear:
    """f's derivatives at one state, in the plant's velocity order.

    Attributes:
        mass: M(q) of the plant.
        stiffness: −∂τ/∂q of every torque on the plant, cuffs included (nv, nv).
        damping: −∂τ/∂q̇ (nv, nv).
        drive_input: ∂τ/∂s of the drives' states s (nv, ns), or None without them.
        drive_state: ∂ṡ/∂s (ns, ns), or None.
        drive_q: ∂ṡ/∂q (ns, nv), or None.
        drive_v: ∂ṡ/∂q̇ (ns, nv), or None.
        drive_weight: (ns,) what a unit error of each drive state makes of the torque the
            drive delivers or commands [N·m per unit], for Newton's stop; or None.
    """

    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    drive_input: np.ndarray | None = None
    drive_state: np.ndarray | None = None
    drive_q: np.ndarray | None = None
    drive_v: np.ndarray | None = None
    drive_weight: np.ndarray | None = None


def _drive_derivatives(bank) -> tuple[np.ndarray, np.ndarray]:
    """∂ṡ/∂s and ∂ṡ/∂τ_ref of the torque loops at rest (linear outside saturation)."""
    ns, n = bank.state_size, bank.n
    s0, ref0 = np.zeros(ns), np.zeros(n)
    base = bank.derivative(s0, ref0)
    eps = 1e-6
    by_state = np.empty((ns, ns))
    for i in range(ns):
        step = s0.copy()
        step[i] = eps
        by_state[:, i] = (bank.derivative(step, ref0) - base) / eps
    by_ref = np.empty((ns, n))
    for i in range(n):
        step = ref0.copy()
        step[i] = eps
        by_ref[:, i] = (bank.derivative(s0, step) - base) / eps
    return by_state, by_ref


class LoopLinearization:
    """`Linear` of an `ActiveLoop` on a compliant coupled plant, at any q.

    Args:
        loop: The `sim.active_loop.ActiveLoop` (its run's target has ``joint_stiffness``).
    """

    def __init__(self, loop) -> None:
        run = self.run = loop.run
        self.loop = loop
        self.plant = run.target
        self.ex, self.cx = run.ex, run.cx
        self.motor = np.flatnonzero(loop.drives.motor)
        self._data = run.internal.createData()
        self._data_c = run.internal.createData()
        n = len(self.ex)
        feed = np.zeros(n) if loop.feed is None else np.broadcast_to(loop.feed, (n,))
        follows = np.zeros(n)
        if loop.drives.bank is None:  # ideal or saturating drives: τ_exo = τ_ref at the motors
            follows[self.motor] = 1.0
        self._terms = np.array([feed, loop.spring, loop.damper, follows], dtype=float)
        dev, child = loop.device_ctc, loop.child_ctc
        assist = np.full(n, float(loop.assist))
        self._gains = np.array([assist, dev.kp, dev.kd, child.kp, child.kd], dtype=float)
        bank = loop.drives.bank
        self.drive = None
        if bank is not None:
            self.drive = _drive_derivatives(bank)
            nv, ns = run.target.model.nv, bank.state_size
            drive_input = np.zeros((nv, ns))
            for i, m in enumerate(self.motor):  # τ_exo = s[:n] at the motors, −τ_exo on the child
                drive_input[self.ex[m], i] = 1.0
                drive_input[self.cx[m], i] = -1.0
            self.drive_input = drive_input
            # τ itself, ∫e through K_i, the derivative filter through K_d ω_c (`ActuatorBank`)
            _, ki, kd, cutoff = bank.gains[:4]
            self.drive_weight = np.concatenate([np.ones(bank.n), ki, np.abs(kd * cutoff)])

    def __call__(self, q: np.ndarray) -> Linear:
        """The derivatives of f at the plant's q [rad]."""
        loop, ex, cx = self.loop, self.ex, self.cx
        mass, stiffness, damping = self.plant.joint_stiffness(q)
        internal = self.run.internal
        upper_e = pin.crba(internal, self._data, q[ex])  # upper triangles, read as symmetric
        upper_c = pin.crba(internal, self._data_c, q[cx])
        total = np.array([stiffness, damping])
        ref_q, ref_v = np.empty((2, len(ex), len(ex)))
        loop_feedback(total, ex, cx, upper_e, upper_c, self._terms, self._gains, ref_q, ref_v)
        stiffness, damping = total
        bank = loop.drives.bank
        motor = self.motor
        if bank is None:
            return Linear(mass, stiffness, damping)
        by_state, by_ref = self.drive
        nv = len(q)
        drive_q, drive_v = np.zeros((len(by_state), nv)), np.zeros((len(by_state), nv))
        drive_q[:, ex] = by_ref @ ref_q[motor]
        drive_v[:, ex] = by_ref @ ref_v[motor]
        return Linear(
            mass,
            stiffness,
            damping,
            self.drive_input,
            by_state,
            drive_q,
            drive_v,
            self.drive_weight,
        )
