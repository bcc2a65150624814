"""Fixed-step RK4 (the paper's ode4) simulation of the passive scenario; returns `SimulationResult`.

Each RK4 stage evaluates the controller and the plant at the stage's state and time, as the
authors' Simulink model does (the controller is part of the continuous system). Both legs are
integrated together in one Pinocchio model: the legs are independent (block-diagonal M), so one
RNEA and one ABA call serve both legs, identical to one call per leg.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pinocchio as pin

from . import __version__
from .anthropometry import Subject
from .control import ComputedTorqueController
from .device import JOINTS, SIDES
from .dh import foot_position_closed_form
from .errors import ParameterError, PrlleError
from .integrate import MAX_SPEED, rk4
from .parameters import ModelParameters, as_parameters
from .result import BRACE_NAMES, SimulationResult
from .urdf import build_urdf, load_pinocchio, tree_prefix

PLANTS = ("lumped", "coupled")


class SimulationDivergedError(PrlleError):
    """The state left the physical range; the message names the time, leg and joint."""

    def __init__(self, t: float, side: str, joint: str, value: float) -> None:
        self.t, self.side, self.joint, self.value = t, side, joint, value
        super().__init__(
            f"simulation diverged at t = {t:.3f} s: {side} {joint} speed {value:.3g} rad/s "
            f"(limit {MAX_SPEED:g})"
        )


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

    def torque(self, t: np.ndarray) -> np.ndarray:
        """Disturbance torques (len(t), 5) [N·m] at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        index = np.floor(t / self.sample_time + 1e-9).astype(int)
        noise = np.random.default_rng(self.seed).normal(0.0, self.std, int(index.max()) + 1)
        gate = (t > self.start) & (t < self.stop)
        return (noise[index] * gate)[:, None] * np.asarray(self.scale)[None, :]


def _check_positive(name: str, value: float) -> float:
    try:
        ok = float(value) > 0.0 and np.isfinite(float(value))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ParameterError(name, value, "a positive number of seconds")
    return float(value)


class LumpedPlant:
    """Both lumped legs in one fixed-base Pinocchio model (10 joints).

    Attributes:
        model: The `pinocchio.Model`.
        index: For each (side, joint) in SIDES × JOINTS order, its index in q and v.
    """

    def __init__(self, params: ModelParameters) -> None:
        self.params = params
        self.model = load_pinocchio(build_urdf(params, "lumped"))
        self.model.gravity.linear = np.array([0.0, 0.0, -params.gravity])
        self.data = self.model.createData()
        self.index = np.array(
            [
                self.model.idx_vs[self.model.getJointId(tree_prefix(side, "lumped") + joint)]
                for side in SIDES
                for joint in JOINTS
            ]
        )

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ [rad/s²] by ABA."""
        return pin.aba(self.model, self.data, q, v, tau)


def check_settings(plant: str, dt: float, duration: float) -> tuple[float, float]:
    """Validate the plant name, dt [s] and duration [s] (ParameterError naming the field)."""
    if plant not in PLANTS:
        raise ParameterError("plant", plant, f"one of {', '.join(PLANTS)}")
    return _check_positive("dt", dt), _check_positive("duration", duration)


def desired_grid(gait, index: np.ndarray, n: int, dt: float, nv: int) -> tuple[np.ndarray, ...]:
    """q_d, q̇_d, q̈_d on the half-step grid t = j dt/2, j = 0…2n, in a model's joint order.

    Args:
        gait: A `GaitTrajectory`.
        index: Each (side, joint)'s column, SIDES × JOINTS order.
        n: Number of steps.
        dt: Step [s].
        nv: Number of columns.
    """
    grid = np.arange(2 * n + 1) * (dt / 2.0)
    qd, vd, ad = (np.zeros((len(grid), nv)) for _ in range(3))
    for s, side in enumerate(SIDES):
        q_s, v_s, a_s = gait.desired(grid, side)
        cols = index[5 * s : 5 * s + 5]
        qd[:, cols], vd[:, cols], ad[:, cols] = q_s, v_s, a_s
    return qd, vd, ad


class RunLog:
    """Preallocated per-step arrays of a run, columns in the lumped model's joint order.

    Attributes:
        q, v, a: Exoskeleton joint state and acceleration (n+1, 10).
        tau_exo, tau_child, tau_ref: Torques [N·m] (n+1, 10).
        q_child, v_child: The child's joints on the coupled plant.
        wrenches: Brace wrenches (n+1, 2, 3, 6), NaN without braces.
    """

    def __init__(self, n: int, nv: int = 10) -> None:
        self.q, self.v, self.a = (np.zeros((n + 1, nv)) for _ in range(3))
        self.tau_exo, self.tau_child, self.tau_ref = (np.zeros((n + 1, nv)) for _ in range(3))
        self.q_child, self.v_child = np.zeros((n + 1, nv)), np.zeros((n + 1, nv))
        self.wrenches = np.full((n + 1, len(SIDES), 3, 6), np.nan)


def divergence_handler(*orders: np.ndarray):
    """A callback for `integrate.rk4` that names the side and joint of the fastest speed.

    Args:
        orders: Index arrays (SIDES × JOINTS order) of the plant's joint trees, searched in turn.
    """

    def diverged(t: float, speed: np.ndarray) -> None:
        worst = int(np.argmax(np.where(np.isfinite(speed), speed, np.inf)))
        for order in orders:
            hits = np.where(order == worst)[0]
            if len(hits):
                slot = int(hits[0])
                raise SimulationDivergedError(t, SIDES[slot // 5], JOINTS[slot % 5], speed[worst])
        raise SimulationDivergedError(t, "?", f"v[{worst}]", speed[worst])

    return diverged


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
    progress: bool = False,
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
        progress: Show a progress bar.

    Returns:
        One row per step from t = 0 to ``duration``, q(0) = 0, q̇(0) = 0.

    Raises:
        ParameterError: Unknown plant, non-positive dt or duration.
        SimulationDivergedError: The state blew up (time, leg and joint named).
    """
    dt, duration = check_settings(plant, dt, duration)
    params = as_parameters(params)
    if gait is None:
        from .gait import GaitTrajectory

        gait = GaitTrajectory.paper()
    sim = LumpedPlant(params)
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
    coupled = None
    if plant == "coupled":
        from .braces import CoupledPlant

        coupled = CoupledPlant(params)
        # exoskeleton joint j of the lumped model order lives at ex[j] of the coupled model
        ex = np.empty(nv, dtype=int)
        ex[idx] = coupled.index
        child_ix = np.empty(nv, dtype=int)
        child_ix[idx] = coupled.child_index
        tau_full = np.zeros(coupled.model.nv)

        def f(x, xv, _s, j):
            tau = ctc(x[ex], xv[ex], qd[j], vd[j], ad[j]) + dist[j]
            tau_full[ex] = tau
            return coupled.acceleration(x, xv, tau_full), None, tau

        def record(k, x, xv, _s, a, tau):
            log.q[k], log.v[k], log.a[k], log.tau_exo[k] = x[ex], xv[ex], a[ex], tau
            log.q_child[k], log.v_child[k] = x[child_ix], xv[child_ix]
            log.wrenches[k] = coupled.brace_wrenches()

        q0 = np.zeros(coupled.model.nv)
        diverged = divergence_handler(coupled.index, coupled.child_index)
    else:

        def f(x, xv, _s, j):
            tau = ctc(x, xv, qd[j], vd[j], ad[j]) + dist[j]
            return sim.acceleration(x, xv, tau), None, tau

        def record(k, x, xv, _s, a, tau):
            log.q[k], log.v[k], log.a[k], log.tau_exo[k] = x, xv, a, tau

        q0 = np.zeros(nv)
        diverged = divergence_handler(idx)
    rk4(f, q0, q0.copy(), None, n, dt, record, diverged, progress=progress, desc=f"passive/{plant}")
    log.tau_ref[:] = log.tau_exo
    metadata = {
        "scenario": "passive",
        "parameter_set": params.name,
        "subject": asdict(params.subject) if params.subject else None,
        "plant": plant,
        "kp": ctc.kp.tolist(),
        "kd": ctc.kd.tolist(),
        "dt": dt,
        "duration": duration,
        "integrator": "rk4",
        "disturbance": asdict(disturbance) if disturbance else None,
        "seed": disturbance.seed if disturbance else None,
        "gait": getattr(gait, "description", "paper"),
        "package_version": __version__,
        "notes": list(params.notes),
    }
    return assemble_result(sim, log, (qd, vd, ad), metadata, coupled is not None)


def assemble_result(
    sim: LumpedPlant,
    log: RunLog,
    desired: tuple[np.ndarray, np.ndarray, np.ndarray],
    metadata: dict,
    coupled: bool,
    dt: float | None = None,
) -> SimulationResult:
    """The `SimulationResult` of a run from its log and half-step desired grid."""
    n = len(log.q) - 1
    t = np.arange(n + 1) * float(metadata["dt"] if dt is None else dt)
    qd, vd, ad = desired
    idx = sim.index
    arrays: dict[str, np.ndarray] = {}
    for s, side in enumerate(SIDES):
        for jn, joint in enumerate(JOINTS):
            c = idx[5 * s + jn]
            key = f"{side}.{joint}."
            arrays[key + "q"], arrays[key + "v"], arrays[key + "a"] = (
                log.q[:, c],
                log.v[:, c],
                log.a[:, c],
            )
            arrays[key + "q_desired"] = qd[::2, c]
            arrays[key + "v_desired"] = vd[::2, c]
            arrays[key + "a_desired"] = ad[::2, c]
            arrays[key + "tau_exo"] = log.tau_exo[:, c]
            arrays[key + "tau_child"] = log.tau_child[:, c]
            arrays[key + "tau_ref"] = log.tau_ref[:, c]
            arrays[key + "power"] = log.tau_exo[:, c] * log.v[:, c]
            if coupled:
                arrays[key + "q_child"] = log.q_child[:, c]
                arrays[key + "v_child"] = log.v_child[:, c]
        for b, brace in enumerate(BRACE_NAMES):
            w = log.wrenches[:, s, b]
            for i, comp in enumerate(("fx", "fy", "fz", "tx", "ty", "tz")):
                arrays[f"{side}.{brace}_brace.{comp}"] = w[:, i]
            arrays[f"{side}.{brace}_brace.force_perp"] = w[:, 1]
        foot = _foot_points(sim, log.q, side)
        for axis, values in zip("xyz", foot.T, strict=True):
            arrays[f"{side}.foot.{axis}"] = values
    return SimulationResult.from_arrays(t, arrays, metadata, child_joints=coupled)


def _foot_points(sim: LumpedPlant, log_q: np.ndarray, side: str) -> np.ndarray:
    """Foot point in D–H frame 0 for every logged row, by the vectorised Eqs. (3)–(5)."""
    s = SIDES.index(side)
    q = log_q[:, sim.index[5 * s : 5 * s + 5]]
    leg = sim.params.leg(side)
    return foot_position_closed_form(q, leg.lengths, side, d1=leg.dh[0].d)
