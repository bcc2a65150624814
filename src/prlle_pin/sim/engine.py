"""The run loop shared by every scenario: step settings, desired grid, per-step log, result.

`integrate.rk4` advances the state; this module prepares what it needs (the desired
trajectory on RK4's half-step grid, a divergence handler that names the joint) and turns the
per-step log into a `SimulationResult` with the columns `naming` defines.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError, SimulationDivergedError
from ..model.dh import foot_position_closed_form
from ..naming import BRACE_NAMES, JOINTS, SIDES, WRENCH_COMPONENTS, brace_column, foot_column
from ..naming import joint_column as col
from .integrate import MAX_SPEED
from .plant import PLANTS, LumpedPlant
from .result import SimulationResult


def _check_positive(name: str, value: float) -> float:
    try:
        ok = float(value) > 0.0 and np.isfinite(float(value))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ParameterError(name, value, "a positive number of seconds")
    return float(value)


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


def joint_maps(index: np.ndarray, plant) -> tuple[np.ndarray, np.ndarray]:
    """Where each lumped-model joint (columns ``index``) lives in ``plant``'s q and v.

    Returns:
        ``ex`` and ``cx``: ``x[ex]`` is the exoskeleton's state in the lumped model's joint
        order, ``x[cx]`` the child's (the same on the lumped plant).
    """
    ex = np.empty(len(index), dtype=int)
    ex[index] = plant.index
    cx = np.empty(len(index), dtype=int)
    cx[index] = plant.child_index
    return ex, cx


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
                raise SimulationDivergedError(
                    t, SIDES[slot // 5], JOINTS[slot % 5], speed[worst], MAX_SPEED
                )
        raise SimulationDivergedError(t, "?", f"v[{worst}]", speed[worst], MAX_SPEED)

    return diverged


def assemble_result(
    sim: LumpedPlant,
    log: RunLog,
    desired: tuple[np.ndarray, np.ndarray, np.ndarray],
    metadata: dict,
    coupled: bool,
    dt: float | None = None,
    extra: dict[str, np.ndarray] | None = None,
) -> SimulationResult:
    """The `SimulationResult` of a run from its log and half-step desired grid.

    ``extra`` adds columns (a walking run's ground columns).
    """
    n = len(log.q) - 1
    t = np.arange(n + 1) * float(metadata["dt"] if dt is None else dt)
    qd, vd, ad = desired
    idx = sim.index
    arrays: dict[str, np.ndarray] = {}
    for s, side in enumerate(SIDES):
        for jn, joint in enumerate(JOINTS):
            c = idx[5 * s + jn]
            per_joint = {
                "q": log.q[:, c],
                "v": log.v[:, c],
                "a": log.a[:, c],
                "q_desired": qd[::2, c],
                "v_desired": vd[::2, c],
                "a_desired": ad[::2, c],
                "tau_exo": log.tau_exo[:, c],
                "tau_child": log.tau_child[:, c],
                "tau_ref": log.tau_ref[:, c],
                "power": log.tau_exo[:, c] * log.v[:, c],
            }
            if coupled:
                per_joint["q_child"] = log.q_child[:, c]
                per_joint["v_child"] = log.v_child[:, c]
            arrays.update({col(side, joint, k): x for k, x in per_joint.items()})
        for b, brace in enumerate(BRACE_NAMES):
            w = log.wrenches[:, s, b]
            for i, comp in enumerate(WRENCH_COMPONENTS):
                arrays[brace_column(side, brace, comp)] = w[:, i]
            arrays[brace_column(side, brace, "force_perp")] = w[:, 1]
        foot = _foot_points(sim, log.q, side)
        for axis, values in zip("xyz", foot.T, strict=True):
            arrays[foot_column(side, axis)] = values
    if extra:
        arrays.update(extra)
    return SimulationResult.from_arrays(t, arrays, metadata, child_joints=coupled)


def _foot_points(sim: LumpedPlant, log_q: np.ndarray, side: str) -> np.ndarray:
    """Foot point in D–H frame 0 for every logged row, by the vectorised Eqs. (3)–(5)."""
    s = SIDES.index(side)
    q = log_q[:, sim.index[5 * s : 5 * s + 5]]
    leg = sim.params.leg(side)
    return foot_position_closed_form(q, leg.lengths, side, d1=leg.dh[0].d)
