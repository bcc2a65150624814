"""The rigid-brace shortcut: integrate the lumped plant, compute the brace wrenches afterwards.

With aligned axes and rigid 6D welds the coupled plant's child and exoskeleton joints move as
one: its motion is the lumped plant's (to 1e-15 rad, a test), so a run may integrate the lumped
legs (ABA, nv = 10) instead of solving the constrained coupled system (nv = 20, six welds)
four times per RK4 step. The brace wrenches the full solver logs at each sample are then
recomputed at the logged samples only, by the same `pinocchio.constraintDynamics` call on the
coupled model at the logged state and torques (one call per logged row instead of four per
step). Both give the full solver's numbers to round-off (tests: motion to 1e-9 rad, wrenches
to 1e-6 of each series' peak, on every parameter set). Misaligned axes and compliant braces
are not covered: there the child's and the device's joints differ and the full solver runs.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..model.parameters import ModelParameters

#: How a coupled run is solved: ``auto`` (the shortcut where it holds), ``full`` (always the
#: constrained coupled plant), ``fast`` (the shortcut, refused where it does not hold).
SOLVERS = ("auto", "full", "fast")


def check_solver(solver: str) -> str:
    """``solver`` if it is one of `SOLVERS`, else a ParameterError naming it."""
    if solver not in SOLVERS:
        raise ParameterError("solver", solver, f"one of {', '.join(SOLVERS)}")
    return solver


def use_shortcut(solver: str, plant: str, braces: str, misalignment: dict | None) -> bool:
    """Whether a run on ``plant`` with ``braces`` may integrate the lumped legs instead.

    Raises:
        ParameterError: ``solver="fast"`` where the shortcut does not hold.
    """
    check_solver(solver)
    aligned = not any((misalignment or {}).values())
    holds = plant == "coupled" and braces == "rigid" and aligned
    if solver == "fast" and not holds:
        raise ParameterError(
            "solver",
            solver,
            "auto or full here: the shortcut needs the coupled plant, rigid braces and aligned "
            "axes",
        )
    return holds and solver != "full"


def brace_wrenches_at(
    params: ModelParameters,
    index: np.ndarray,
    log,
    armature: dict[int, float] | None = None,
) -> np.ndarray:
    """The rigid braces' wrenches at every logged row of a lumped-plant run.

    Args:
        params: The run's parameter set.
        index: The lumped model's column of each (side, joint), SIDES × JOINTS order.
        log: The run's `RunLog` (q, v, tau_exo and the child's q_child, v_child, tau_child, in
            the lumped model's joint order).
        armature: Reflected rotor inertia [kg·m²] per lumped column on the device's joints.

    Returns:
        Array (rows, 2, 3, 6) of (f [N], τ [N·m]) per side and brace, in the child's brace frame,
        as `CoupledPlant.brace_wrenches` reports them.
    """
    from .braces import CoupledPlant
    from .engine import joint_maps

    plant = CoupledPlant(params)
    ex, cx = joint_maps(index, plant)
    for column, value in (armature or {}).items():
        plant.model.armature[ex[column]] += value
    rows = len(log.q)
    out = np.empty((rows, 2, 3, 6))
    q = np.zeros(plant.model.nv)
    v = np.zeros(plant.model.nv)
    tau = np.zeros(plant.model.nv)
    flat = out.reshape(rows, 36)
    for k in range(rows):
        q[ex], q[cx] = log.q[k], log.q_child[k]
        v[ex], v[cx] = log.v[k], log.v_child[k]
        tau[ex], tau[cx] = log.tau_exo[k], log.tau_child[k]
        plant.acceleration(q, v, tau)
        # the stacked weld forces, in BRACE_FRAMES order: what `brace_wrenches` reads per weld
        flat[k] = plant.data.lambda_c
    return out
