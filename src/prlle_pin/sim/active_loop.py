"""The active scenario's torque split: the device delivers C·τ_CTC, the child supplies the rest.

`simulate_active` builds the run (`setup.build_run`) and hands it to an `ActiveLoop`, which
holds the device's drives (`Drives`), the two computed-torque controllers and the passive
joints' springs, and fills the run's log, integrating the plant or, on one chain with ideal
drives, its closed loop (`fastpath.use_closed_loop`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ParameterError
from ..model.parameters import ModelParameters
from ..naming import JOINTS, SIDES
from .actuator import ActuatorBank, ActuatorModel, DriveLimits, TorquePID
from .control import ComputedTorqueController
from .drives import (
    actuator_models,
    drive_specs,
    motor_mask,
    passive_springs,
    reflected_inertia,
)
from .fastpath import MOTIONS
from .implicit import generalized_alpha
from .integrate import rk4, rk4_closed_loop
from .linearize import LoopLinearization
from .loop_kernel import CompiledTerms
from .plant import LumpedPlant
from .setup import RunSetup

#: Whether coupled runs take `loop_kernel` where it applies (tests compare both ways).
COMPILED_TERMS = True

#: The actuator models of the active scenario.
ACTUATORS = ("ideal", "pid", "saturating")


@dataclass
class Drives:
    """The device's drives in a run, in the lumped model's velocity order.

    Attributes:
        motor: True at the actuated joints.
        models: The `ActuatorModel` of each motor.
        arm: Reflected rotor inertia N²J_m [kg·m²] per column.
        bank: The motors' torque loops (`ActuatorBank`), None with ideal drives.
        limits: The saturating drives' limits (`DriveLimits`), None unless ``saturating``.
    """

    motor: np.ndarray
    models: list
    arm: np.ndarray
    bank: ActuatorBank | None
    limits: DriveLimits | None = None

    @classmethod
    def of(
        cls,
        params: ModelParameters,
        actuator: str,
        actuator_model: ActuatorModel | None = None,
        pid: TorquePID | None = None,
        time_constant: float | None = None,
    ) -> Drives:
        """The drives of ``params``' device, or ``actuator_model`` on every motor.

        Args:
            params: The parameter set (its device's joints and actuators).
            actuator: ``"ideal"``, ``"pid"`` or ``"saturating"``.
            actuator_model: One drive for every motor; None: each joint's own.
            pid: The torque PID (default `TorquePID.imc` of each drive).
            time_constant: Overrides every drive's torque-loop lag [s].
        """
        lumped = LumpedPlant(params)
        nv, idx = lumped.model.nv, lumped.index
        motor = motor_mask(params, idx, nv)
        n_motor = int(motor.sum())
        if time_constant is not None and actuator_model is not None:
            raise ParameterError(
                "time_constant", time_constant, "None when actuator_model is given"
            )
        if actuator_model is not None:
            models = [actuator_model] * n_motor
            arm = np.where(motor, actuator_model.reflected_inertia, 0.0)
        else:
            models = actuator_models(params, idx, nv, time_constant)
            arm = reflected_inertia(params, idx, nv)
        bank = None
        if actuator == "pid":
            shared = models[0] if len(set(models)) == 1 else None
            if pid is not None:
                pids = pid
            elif shared is not None:
                pids = TorquePID.imc(shared)
            else:
                pids = [TorquePID.imc(m) for m in models]
            bank = ActuatorBank(n_motor, models if shared is None else shared, pids)
        limits = DriveLimits(drive_specs(params, idx)) if actuator == "saturating" else None
        return cls(motor, models, arm, bank, limits)

    @property
    def shared(self) -> ActuatorModel | None:
        """The one drive every motor has, or None."""
        return self.models[0] if len(set(self.models)) == 1 else None

    def metadata(self) -> dict:
        """``actuator_model`` and ``pid`` of ``metadata.json``."""
        shared = self.shared
        return {
            "actuator_model": asdict(shared) if shared else [asdict(m) for m in self.models],
            "pid": asdict(self.bank.pid) if self.bank else None,
        }


class ActiveLoop:
    """The device's and the child's computed torques on a built run, and its integration.

    Args:
        run: The run (`setup.build_run`).
        assist: C in [0, 1].
        drives: The device's `Drives`.
        kp: The device's proportional gain(s) [1/s²]; ``kd`` its derivative gain(s) [1/s].
        child_kp: The child's gain(s) [1/s²] (default ``kp``); ``child_kd`` [1/s].
        drive_compensation: The device also feeds forward its own rotors, N²J_m q̈_cmd.
    """

    def __init__(
        self,
        run: RunSetup,
        assist: float,
        drives: Drives,
        kp,
        kd,
        child_kp,
        child_kd,
        drive_compensation: bool = True,
    ):
        self.run, self.assist, self.drives = run, assist, drives
        self.drive_compensation = bool(drive_compensation)
        # the device's own drive: τ_ref = C τ_CTC (rotors included) + (1 − C) N²J_m q̈_cmd
        arm = drives.arm
        self.feed = (1.0 - assist) * arm if drive_compensation and np.any(arm) else None
        # the controllers' internal model: the lumped legs and the device's own rotors (a
        # drive's reflected inertia N²J_m is known to its designer; zero for the paper's device)
        self.device_ctc = ComputedTorqueController(run.internal, kp, kd)
        self.child_ctc = (
            self.device_ctc
            if child_kp is None and child_kd is None
            else ComputedTorqueController(
                run.internal, kp if child_kp is None else child_kp, child_kd
            )
        )
        nv = run.lumped.model.nv
        self.spring, self.damper = passive_springs(run.params, run.lumped.index, nv)
        # on one chain (lumped plant or the shortcut) the child's state is the device's, so with
        # the same gains the child's computed torque is the device's: computed once
        self.one_chain = run.coupled is None and np.array_equal(run.cx, run.ex)
        self.one_call = self.one_chain and self.child_ctc is self.device_ctc
        self._tau_full = np.zeros(run.target.model.nv)
        self._compiled = None  # `loop_kernel.CompiledTerms`, where it applies (`_use_compiled`)

    @property
    def _transverse(self) -> np.ndarray:
        idx = self.run.lumped.index
        return idx[[5 * s + JOINTS.index("hip_transverse") for s in range(len(SIDES))]]

    def hold_transverse(self, stiffness: float | None, damping: float | None) -> None:
        """Override the passive hip transverse joints' spring [N·m/rad] and damper [N·m·s/rad]."""
        for name, value, values in (
            ("transverse_stiffness", stiffness, self.spring),
            ("transverse_damping", damping, self.damper),
        ):
            if value is None:
                continue
            if not (np.isfinite(value) and value >= 0.0):
                raise ParameterError(name, value, "a non-negative number")
            values[self._transverse] = value

    def transverse_spring(self) -> list[float]:
        """The hip transverse spring [N·m/rad] and damper [N·m·s/rad], for the metadata."""
        t = self._transverse[0]
        return [float(self.spring[t]), float(self.damper[t])]

    def terms(self, q, v, j):
        """The assist-free torques [N·m] at half-step j.

        τ_CTC, the child's computed torque, and the ground's Jᵀf on the device's model, the
        child's model and the plant.
        """
        run = self.run
        run.set_gravity(j)
        ex, cx = run.ex, run.cx
        qe, ve = q[ex], v[ex]
        tau_ctc = run.ctc(self.device_ctc, qe, ve, j)
        foot_e = run.ctc_foot(qe, j)
        zero = None
        if foot_e is None:
            zero = np.zeros(len(ex))
            foot_e = zero
        if self.one_chain:  # every Jᵀf is the same vector (same kinematics, same q)
            child = tau_ctc if self.one_call else run.ctc(self.child_ctc, qe, ve, j)
            return tau_ctc, child, foot_e, foot_e, foot_e
        qc = q[cx]
        child = run.ctc(self.child_ctc, qc, v[cx], j)
        if zero is not None:
            return tau_ctc, child, zero, zero, np.zeros(run.target.model.nv)
        return tau_ctc, child, foot_e, run.ctc_foot(qc, j), run.plant_foot(q, j)

    def split(self, tau_ctc, child, foot_e, foot_c, qe, ve, s, j):
        """τ_exo, τ_child, τ_ref [N·m] (rows or one vector) and the drives' state derivative.

        The device's reference is its share of the real load, τ_ref = C (τ_CTC − Jᵀf), plus its
        rotors' feed-forward (``feed``: (1 − C) N²J_m times the acceleration its computed
        torque commands; τ_CTC already holds C N²J_m q̈_cmd); the child supplies what the
        device does not: τ_child = τ_child,CTC − Jᵀf − τ_exo. ``j``: the half-step(s) of the
        desired grid.
        """
        motor, bank, limits = self.drives.motor, self.drives.bank, self.drives.limits
        tau_ref = self.assist * (tau_ctc - foot_e)
        if self.feed is not None:
            qd, vd, ad = self.run.desired
            tau_ref += self.feed * self.device_ctc.command(qe, ve, qd[j], vd[j], ad[j])
        tau_ref[..., ~motor] = 0.0
        tau_exo = -self.spring * qe - self.damper * ve
        if limits is not None:
            tau_exo[..., motor] = limits.clip(tau_ref[..., motor], ve[..., motor])
            sdot = None
        elif bank is None:
            tau_exo[..., motor] = tau_ref[..., motor]
            sdot = None
        else:
            tau_exo[..., motor] = bank.torque(s)
            sdot = bank.derivative(s, tau_ref[..., motor])
        return tau_exo, child - foot_c - tau_exo, tau_ref, sdot

    def f(self, q, v, s, j):
        """RK4's right-hand side: q̈ [rad/s²], the drives' ṡ and the torques at half-step j."""
        run = self.run
        if self._compiled is not None:  # a coupled plant: one compiled call (`loop_kernel`)
            return self._compiled(q, v, s, j)
        tau_ctc, child, foot_e, foot_c, extern = self.terms(q, v, j)
        ex, cx = run.ex, run.cx
        tau_exo, tau_child, tau_ref, sdot = self.split(
            tau_ctc, child, foot_e, foot_c, q[ex], v[ex], s, j
        )
        coupled = run.coupled
        if coupled is None:
            force = tau_exo + tau_child + extern
        else:
            self._tau_full[ex] = tau_exo
            self._tau_full[cx] = tau_child
            force = self._tau_full + extern
        correction = run.correction(q, v, j)
        if correction is not None:
            force = force - correction
        a = run.target.acceleration(q, v, force)
        return a, sdot, (tau_exo, tau_child, tau_ref)

    def _use_compiled(self) -> None:
        """Route `f` through `loop_kernel` where it applies, else `terms` and `split`.

        It takes a coupled plant with ideal drives or torque PIDs (saturating drives stay on
        `split`), on a walking gait with the pelvis turning and the ground on, or on a gait
        without walking loads.
        """
        drives, run = self.drives, self.run
        self._compiled = None
        walking = run.walking_parts()
        if walking:
            fits = run.root is not None and bool(walking[0].force)
        else:
            fits = run.root is None
        if not (COMPILED_TERMS and fits) or run.coupled is None or drives.limits is not None:
            return
        assist = np.full(len(run.ex), float(self.assist))
        motor = np.asarray(drives.motor, dtype=float)
        gains = np.array([assist, self.spring, self.damper, motor], dtype=float)
        self._compiled = CompiledTerms(self, gains)

    def record(self, k, q, v, _s, a, out):
        """Log step k."""
        run, log = self.run, self.run.log
        ex, cx = run.ex, run.cx
        log.q[k], log.v[k], log.a[k] = q[ex], v[ex], a[ex]
        log.tau_exo[k], log.tau_child[k], log.tau_ref[k] = out
        if run.coupled is not None:
            log.q_child[k], log.v_child[k] = q[cx], v[cx]
            log.wrenches[k] = run.coupled.brace_wrenches()
            if hasattr(run.coupled, "brace_state"):  # compliant cuffs
                log.deflection[k], log.dissipation[k] = run.coupled.brace_state()
        elif run.shortcut:
            log.q_child[k], log.v_child[k] = q[cx], v[cx]

    def integrate(self, closed: bool, progress: bool, desc: str) -> None:
        """Fill the run's log: RK4 of the plant, or of its closed loop (``closed``).

        Compliant cuffs stiffer than RK4's stability allows at the run's step are integrated
        by the implicit step (`implicit.generalized_alpha`), not bound by the cuffs.

        Args:
            closed: Integrate the closed loop (`fastpath.use_closed_loop`).
            progress: Show a progress bar labelled ``desc``.
            desc: The progress bar's label.
        """
        run = self.run
        bar = {"progress": progress, "desc": desc}
        if closed:
            self._closed_loop(bar)
            return
        self._use_compiled()
        q0 = np.zeros(run.target.model.nv)
        bank = self.drives.bank
        s0 = None if bank is None else np.zeros(bank.state_size)
        coupled = run.coupled
        if hasattr(coupled, "joint_stiffness") and implicit_needed(coupled, run.dt):
            rows = _RawRows(run.n, len(q0), coupled)
            stepping = generalized_alpha(
                self.f,
                coupled,
                q0,
                q0.copy(),
                s0,
                run.n,
                run.dt,
                rows.record,
                run.diverged(),
                linear=LoopLinearization(self),
                reference=self._reference(),
                **bar,
            )
            rows.unpack(run)
            run.integrator = stepping.describe()
            return
        rk4(self.f, q0, q0.copy(), s0, run.n, run.dt, self.record, run.diverged(), **bar)

    def _reference(self):
        """``reference(j)``: the desired q̈ [rad/s²] at half-step j in the plant's order."""
        run = self.run
        ad = run.desired[2]
        full = np.zeros((len(ad), run.target.model.nv))
        full[:, run.ex] = ad
        full[:, run.cx] = ad
        return full.__getitem__

    def _closed_loop(self, bar: dict) -> None:
        """One chain, ideal drives, the plant's own model in the child's controller.

        The plant's acceleration is the child's commanded one, so RK4 integrates that, and the
        torques and ground forces are computed once per logged row, not at four stages; the
        motion and the assist-free torques are shared by every assist level of the same run.
        """
        run, log = self.run, self.run.log
        qd, vd, ad = run.desired
        n, dt = run.n, run.dt
        kp_c, kd_c = self.child_ctc.kp, self.child_ctc.kd
        gains = (kp_c, kd_c, self.device_ctc.kp, self.device_ctc.kd)
        key = ("closed", n, dt, *gains[:2], qd, vd, ad, *gains[2:], run.arm, *run.motion_key())
        rows = MOTIONS.get(key, run.params)
        if rows is None:
            qs, vs, acc = rk4_closed_loop(kp_c, kd_c, run.desired, n, dt, run.diverged(), **bar)
            rows = MOTIONS.put(key, run.params, (qs, vs, acc, *self._row_terms(qs, vs)))
        qs, vs, acc, tau_ctc, child, foot = rows
        qe, ve = qs[:, run.ex], vs[:, run.ex]
        out = self.split(tau_ctc, child, foot, foot, qe, ve, None, slice(None, None, 2))[:3]
        # the logged q̈ is the one integrated (the plant's ABA gives it to round-off, a test)
        log.q[:], log.v[:], log.a[:] = qe, ve, acc[:, run.ex]
        log.tau_exo[:], log.tau_child[:], log.tau_ref[:] = out
        if run.shortcut:
            log.q_child[:], log.v_child[:] = qe, ve

    def _row_terms(self, qs: np.ndarray, vs: np.ndarray) -> tuple[np.ndarray, ...]:
        """`terms` at every logged row of a closed-loop motion (one chain: one Jᵀf for all).

        Returns:
            τ_CTC, the child's computed torque and the ground's Jᵀf [N·m], (rows, 10) each.
        """
        run = self.run
        ex = run.ex
        tau_ctc, child = np.empty((2, len(qs), len(ex)))
        for k in range(len(qs)):
            run.set_gravity(2 * k)
            qe, ve = qs[k, ex], vs[k, ex]
            tau_ctc[k] = run.ctc(self.device_ctc, qe, ve, 2 * k)
            child[k] = tau_ctc[k] if self.one_call else run.ctc(self.child_ctc, qe, ve, 2 * k)
        foot = run.ctc_foot_rows(qs[:, ex], slice(None, None, 2))
        return tau_ctc, child, np.zeros_like(tau_ctc) if foot is None else foot


class _RawRows:
    """A compliant run's rows kept whole while it steps, split into the run's log after.

    Per row one copy of the plant's state, its q̈, the three torques and the cuffs' state
    (`CompliantCoupledPlant.cuff_snapshot`); the columns of the log are taken once at the end.
    """

    def __init__(self, n: int, nv: int, plant) -> None:
        self.plant = plant
        self.q, self.v, self.a = (np.zeros((n + 1, nv)) for _ in range(3))
        self.out = None
        self.cuffs = np.zeros((n + 1, *plant.cuff_snapshot().shape))

    def record(self, k, q, v, _s, a, out):
        """Keep step k."""
        self.q[k], self.v[k], self.a[k] = q, v, a
        if self.out is None:
            self.out = np.zeros((len(self.q), 3, len(out[0])))
        self.out[k] = out
        self.cuffs[k] = self.plant.cuff_snapshot()

    def unpack(self, run) -> None:
        """Fill ``run.log`` (`ActiveLoop.record`'s columns) from the kept rows."""
        log, ex, cx = run.log, run.ex, run.cx
        log.q[:], log.v[:], log.a[:] = self.q[:, ex], self.v[:, ex], self.a[:, ex]
        log.tau_exo[:], log.tau_child[:], log.tau_ref[:] = np.moveaxis(self.out, 1, 0)
        log.q_child[:], log.v_child[:] = self.q[:, cx], self.v[:, cx]
        log.wrenches[:], log.deflection[:], log.dissipation[:] = self.plant.cuff_log(self.cuffs)


def implicit_needed(plant, dt: float) -> bool:
    """Whether compliant cuffs need the implicit step at ``dt`` [s].

    RK4 is kept where it is stable at ``dt`` (the stiffest cuff mode at the neutral pose,
    `CompliantCoupledPlant.max_stable_dt`): fourth order, four evaluations a step against the
    implicit step's two to four and its Newton matrix. Stiffer cuffs, which would force a
    shorter RK4 step, get the implicit one at ``dt``.
    """
    return plant.max_stable_dt() < dt
