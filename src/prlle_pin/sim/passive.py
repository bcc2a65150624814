"""Fixed-step RK4 (the paper's ode4) simulation of the passive scenario; returns `SimulationResult`.

Each RK4 stage evaluates the controller and the plant at the stage's state and time, as the
authors' Simulink model does (the controller is part of the continuous system). Both legs are
integrated together in one Pinocchio model: the legs are independent (block-diagonal M), so one
RNEA and one ABA call serve both legs, identical to one call per leg.
"""

from __future__ import annotations

import numbers
from dataclasses import asdict, dataclass

import numpy as np

from .._version import __version__
from ..errors import ParameterError
from ..model.anthropometry import Subject
from ..model.parameters import ModelParameters, as_parameters
from ..naming import SIDES
from .control import ComputedTorqueController
from .drives import device_metadata, reflected_inertia, used_device
from .engine import (
    RunLog,
    assemble_result,
    check_settings,
    desired_grid,
    divergence_handler,
    joint_maps,
)
from .fastpath import brace_wrenches_at, use_closed_loop, use_shortcut
from .gait import as_gait
from .integrate import rk4, rk4_closed_loop
from .plant import LumpedPlant, make_plant
from .result import SimulationResult


@dataclass(frozen=True)
class Disturbance:
    """The paper's band-limited white-noise torque on one leg (Simulink's block, reproducible).

    A zero-order-held Gaussian sequence of standard deviation ``std`` [N·m] (noise power
    0.001 at sample time 0.1 s gives std √(0.001/0.1) = 0.1), switched on for start < t < stop
    and scaled per joint.

    Attributes:
        start: Switch-on time [s].
        stop: Switch-off time [s].
        sample_time: Hold time of each noise sample [s].
        std: Standard deviation of the unit signal [N·m].
        scale: Per-joint factors (hip frontal, hip transverse, hip sagittal, knee, ankle).
        side: The disturbed leg.
        seed: Seed of the noise generator.
    """

    start: float = 15.0
    stop: float = 20.0
    sample_time: float = 0.1
    std: float = 0.1
    scale: tuple[float, ...] = (0.1, 1.0, 8.0, 8.0, 0.1)
    side: str = "right"
    seed: int = 23341

    def __post_init__(self) -> None:
        seed_ok = isinstance(self.seed, numbers.Integral) and not isinstance(self.seed, bool)
        if not (seed_ok and 0 <= self.seed < 2**32):
            raise ParameterError("seed", self.seed, f"an integer in [0, {2**32 - 1}]")
        if not (0.0 <= self.start < self.stop):
            raise ParameterError("disturbance", (self.start, self.stop), "0 ≤ start < stop [s]")
        if not self.sample_time > 0.0:
            raise ParameterError("sample_time", self.sample_time, "a positive time [s]")

    def torque(self, t: np.ndarray) -> np.ndarray:
        """Disturbance torques (len(t), 5) [N·m] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        index = np.floor(t / self.sample_time + 1e-9).astype(int)
        noise = np.random.default_rng(self.seed).normal(0.0, self.std, int(index.max()) + 1)
        gate = (t > self.start) & (t < self.stop)
        return (noise[index] * gate)[:, None] * np.asarray(self.scale)[None, :]


def simulate_passive(
    params: ModelParameters | str | Subject,
    *,
    gait=None,
    plant: str = "lumped",
    duration: float = 30.0,
    dt: float = 0.01,
    kp: float | np.ndarray = 25.0,
    kd: float | np.ndarray | None = None,
    disturbance: Disturbance | None = None,
    solver: str = "auto",
    progress: bool = False,
    walking="auto",
) -> SimulationResult:
    """The passive-user scenario: the exoskeleton supplies every torque, the child none.

    Args:
        params: Parameter set of plant and controller, or its source (a set's name or a
            `Subject`, see `parameter_set`).
        gait: A `GaitTrajectory` (default: the paper's gait).
        plant: ``"lumped"`` (the lumped model itself, the paper's Simulink model) or
            ``"coupled"`` (child and exoskeleton trees joined by rigid braces, the paper's
            Simscape detailed model); the controller always uses the lumped model.
        duration: Simulated time [s].
        dt: RK4 step [s].
        kp: Proportional gain(s) of the computed torque controller [1/s²].
        kd: Derivative gain(s) [1/s]; default 2√kp.
        disturbance: Optional torque disturbance (see `Disturbance`).
        solver: ``"auto"`` (the coupled plant's run integrates the lumped legs and computes
            the brace wrenches at the logged samples afterwards, see `fastpath`: the same
            numbers to round-off), ``"full"`` (the constrained coupled plant) or ``"fast"``.
        progress: Show a progress bar.
        walking: The walking loads (`sim.walking_loads.WalkingLoads`: ground force, pelvis
            orientation and acceleration, in the plant and in the controller's reference);
            ``"auto"`` (default) turns them on for a normative gait only; None: none.

    Returns:
        One row per step from t = 0 to ``duration``, q(0) = 0, q̇(0) = 0.

    Raises:
        ParameterError: Unknown plant, non-positive dt or duration.
        SimulationDivergedError: The state blew up (time, leg and joint named).
    """
    params = as_parameters(params)
    gait = as_gait(gait, params)
    dt, duration = check_settings(plant, dt, duration, kp=kp, kd=kd, period=gait.period)
    if disturbance is not None and not disturbance.start < duration:
        raise ParameterError(
            "disturbance",
            f"{disturbance.start:g}–{disturbance.stop:g} s",
            f"a window that starts before the run ends (duration {duration:g} s)",
        )
    sim = LumpedPlant(params)
    # the device's rotors (N²J_m at its actuated joints; none for the paper's device) are part of
    # the plant and known to its controller
    arm = reflected_inertia(params, sim.index, sim.model.nv)
    if np.any(arm):
        sim.model.armature = sim.model.armature + arm
    ctc = ComputedTorqueController(sim.model, kp, kd)
    n = int(round(duration / dt))
    nv = sim.model.nv
    idx = sim.index
    qd, vd, ad = desired_grid(gait, idx, n, dt, nv)
    dist = np.zeros_like(qd)
    if disturbance is not None:
        side_index = SIDES.index(disturbance.side)
        grid = np.arange(2 * n + 1) * (dt / 2.0)
        dist[:, idx[5 * side_index : 5 * side_index + 5]] = disturbance.torque(grid)

    log = RunLog(n, nv)
    shortcut = use_shortcut(solver, plant, "rigid", None)
    target = sim if plant == "lumped" or shortcut else make_plant(params, plant, "rigid")
    # exoskeleton joint j of the lumped model order lives at ex[j] of the plant's model
    ex, cx = joint_maps(idx, target)
    if np.any(arm) and target is not sim:
        armature = np.array(target.model.armature)
        armature[ex] += arm
        target.model.armature = armature
    tau_full = np.zeros(target.model.nv)

    def record(k, x, xv, _s, a, tau):
        log.q[k], log.v[k], log.a[k], log.tau_exo[k] = x[ex], xv[ex], a[ex], tau
        if target.coupled:
            log.q_child[k], log.v_child[k] = x[cx], xv[cx]
            log.wrenches[k] = target.brace_wrenches()
        elif shortcut:
            log.q_child[k], log.v_child[k] = x[cx], xv[cx]

    from .walking_loads import FootLoad, LoadGrid, ankle_ids, ground_series, resolve_walking

    loads = resolve_walking(walking, params, gait)
    if loads is not None:
        plant_feet = FootLoad(
            target.model, ankle_ids(target.model, "exo" if target.coupled else "lumped")
        )
        ctc_feet = FootLoad(ctc.model, ankle_ids(ctc.model, "lumped"))
        grid = LoadGrid(loads, n, dt)
        models = {id(m): m for m in (target.model, ctc.model)}.values()

    def torque(x, xv, j):
        """The controller's τ [N·m] at half-step j (less the ground's Jᵀf), with the noise."""
        if loads is None:
            return ctc(x[ex], xv[ex], qd[j], vd[j], ad[j]) + dist[j]
        for m in models:
            m.gravity.linear = grid.gravity[j]
        tau = ctc(x[ex], xv[ex], qd[j], vd[j], ad[j]) - ctc_feet.generalized_at(x[ex], grid, j)
        return tau + dist[j]

    def f(x, xv, _s, j):
        tau = torque(x, xv, j)
        tau_full[ex] = tau
        force = tau_full if loads is None else tau_full + plant_feet.generalized_at(x, grid, j)
        return target.acceleration(x, xv, force), None, tau

    q0 = np.zeros(target.model.nv)
    diverged = divergence_handler(target.index, target.child_index)
    bar = {"progress": progress, "desc": f"passive/{plant}"}
    closed = use_closed_loop(solver, not target.coupled, True) and disturbance is None
    if closed:
        # computed torque on the plant's own model, no disturbance: the plant's acceleration is
        # the commanded one (`fastpath.use_closed_loop`); the torques are computed per logged row
        qs, vs, acc = rk4_closed_loop(ctc.kp, ctc.kd, (qd, vd, ad), n, dt, diverged, **bar)
        for k in range(n + 1):
            record(k, qs[k], vs[k], None, acc[k], torque(qs[k], vs[k], 2 * k))
    else:
        rk4(f, q0, q0.copy(), None, n, dt, record, diverged, **bar)
    log.tau_ref[:] = log.tau_exo
    if shortcut:
        armature = {int(c): float(arm[c]) for c in np.flatnonzero(arm)} or None
        rows_gravity = None if loads is None else grid.gravity[::2]
        log.wrenches[:] = brace_wrenches_at(params, idx, log, armature, rows_gravity)
    extra = None
    if loads is not None:
        for m in models:
            m.gravity.linear = np.array([0.0, 0.0, -params.gravity])
        extra = ground_series(loads, sim.model, log.q, dt)
    metadata = {
        "scenario": "passive",
        "parameter_set": params.name,
        "subject": asdict(params.subject) if params.subject else None,
        "plant": plant,
        "solver": "lumped legs + brace wrenches at the logged samples" if shortcut else "plant",
        "motion": "closed loop" if closed else "plant",
        "kp": ctc.kp.tolist(),
        "kd": ctc.kd.tolist(),
        "dt": dt,
        "duration": duration,
        "integrator": "rk4",
        "disturbance": asdict(disturbance) if disturbance else None,
        "seed": disturbance.seed if disturbance else None,
        "gait": getattr(gait, "description", "paper"),
        "gait_period_s": float(gait.period) if hasattr(gait, "period") else None,
        "device": device_metadata(used_device(params)),
        "package_version": __version__,
        "notes": list(params.notes),
    }
    if loads is not None:
        metadata["walking"] = loads.description()
    return assemble_result(
        sim, log, (qd, vd, ad), metadata, target.coupled or shortcut, extra=extra
    )
