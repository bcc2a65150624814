"""Build a run, then integrate it: what every scenario needs, assembled once (`build_run`).

`simulate_passive` and `simulate_active` differ only in how the joint torques are split between
the device and the child. Everything else lives here, in one `RunSetup`:

- the timing (duration and metrics window, defaulted from the gait: the paper's gait 30 s with
  the window after the first cycle, a normative gait twelve strides with the last ten; see
  `sim.timing.run_timing`), the step and the desired trajectory on RK4's half-step grid;
- the plant (lumped legs, the rigid-brace shortcut, or the coupled plant), the controllers'
  internal model (the lumped legs), both with the device's rotors (N²J_m at its actuated
  joints) as armature;
- the walking loads: the ground force on the plant's and the internal model's feet and the
  moving pelvis's effective gravity, written into the run's own models (built for this run,
  never shared with another) at each stage;
- the log, and what turns it into a `SimulationResult`: the shortcut's brace wrenches, the
  ground columns and the metadata every scenario records.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
import pinocchio as pin

from .._version import __version__
from ..model.parameters import ModelParameters
from .drives import device_metadata, reflected_inertia
from .engine import RunLog, assemble_result, desired_grid, divergence_handler, joint_maps
from .fastpath import brace_wrenches_at
from .pelvis_root import PelvisRoot, RootedDynamics
from .plant import LumpedPlant, Plant
from .result import SimulationResult


@dataclass
class RunSetup:
    """Everything a scenario integrates, built by `build_run`.

    Attributes:
        params: The parameter set.
        gait: The `GaitTrajectory`.
        plant: ``"lumped"`` or ``"coupled"`` (what the user asked for).
        dt: RK4 step [s].
        n: Number of steps.
        duration: Simulated time [s].
        window_start: Start of the metrics window [s].
        notes: Warnings of a metrics window the user chose (recorded in the metadata).
        lumped: The lumped legs (joint order of every logged array).
        target: The plant RK4 integrates (``lumped`` itself, or a coupled plant).
        shortcut: Rigid aligned braces solved as the lumped legs (`fastpath.use_shortcut`).
        internal: The controllers' model: the lumped legs with the device's rotors.
        arm: Reflected rotor inertia N²J_m [kg·m²] per lumped column.
        ex: ``x[ex]`` is the device's (or lumped legs') state in the lumped order.
        cx: ``x[cx]`` is the child's state in the lumped order.
        desired: q_d, q̇_d, q̈_d on the half-step grid (2n+1 rows, lumped order).
        loads: The run's `WalkingLoads`, or None.
        log: The per-step log the scenario fills.
    """

    params: ModelParameters
    gait: object
    plant: str
    dt: float
    n: int
    duration: float
    window_start: float
    notes: tuple[str, ...]
    lumped: LumpedPlant
    target: Plant
    shortcut: bool
    internal: pin.Model
    arm: np.ndarray
    ex: np.ndarray
    cx: np.ndarray
    desired: tuple[np.ndarray, np.ndarray, np.ndarray]
    loads: object = None
    log: RunLog = field(init=False)
    _walking: tuple = field(init=False, default=())

    root: PelvisRoot | None = field(init=False, default=None)
    _rooted: tuple = field(init=False, default=())
    #: What integrated the run, for the metadata: ``"rk4"`` or the implicit step's description.
    integrator: object = field(init=False, default="rk4")

    def __post_init__(self) -> None:
        self.log = RunLog(self.n, self.lumped.model.nv)
        if self.loads is None:
            return
        from .walking_loads import FootLoad, LoadGrid, ankle_ids

        model = self.target.model
        plant_feet = FootLoad(model, ankle_ids(model, "exo" if self.target.coupled else "lumped"))
        ctc_feet = FootLoad(self.internal, ankle_ids(self.internal, "lumped"))
        self._walking = (LoadGrid(self.loads, self.n, self.dt), plant_feet, ctc_feet)
        if self.loads.pelvis is not None:
            # the pelvis turns: rooted twins carry gravity and every term of its motion; the
            # fixed-base plant integrates them as a generalised force (`sim.pelvis_root`)
            self.root = PelvisRoot(self.loads, self.n, self.dt)
            self._rooted = (
                RootedDynamics(self.internal, self.root),
                RootedDynamics(model, self.root),
            )
            model.gravity.linear = np.zeros(3)

    @property
    def coupled(self):
        """The coupled plant RK4 integrates, or None (lumped legs or the shortcut)."""
        return self.target if self.target.coupled else None

    @property
    def braced(self) -> bool:
        """Whether the run has braces (the coupled plant or its shortcut)."""
        return self.target.coupled or self.shortcut

    @property
    def grid(self):
        """The loads on the half-step grid (`walking_loads.LoadGrid`), or None."""
        return self._walking[0] if self._walking else None

    def walking_parts(self) -> tuple:
        """(`LoadGrid`, the plant's `FootLoad`, the internal model's) of a walking run; else ()."""
        return self._walking

    def rooted_parts(self) -> tuple:
        """The internal model's and the plant's `RootedDynamics`, the pelvis turning; else ()."""
        return self._rooted

    def set_gravity(self, j: int) -> None:
        """Write half-step j's effective gravity [m/s²] into the run's own models.

        With the pelvis turning, the rooted twins carry gravity instead (nothing to write).
        """
        if self._walking and self.root is None:
            gravity = self._walking[0].gravity[j]
            self.target.model.gravity.linear = gravity
            self.internal.gravity.linear = gravity

    def ctc(self, controller, q: np.ndarray, v: np.ndarray, j: int) -> np.ndarray:
        """A controller's computed torque [N·m] at lumped (q, q̇), half-step j's desired state.

        On the internal model, with the pelvis's prescribed motion when it turns.
        """
        qd, vd, ad = self.desired
        if self.root is None:
            return controller(q, v, qd[j], vd[j], ad[j])
        return self._rooted[0].rnea(q, v, controller.command(q, v, qd[j], vd[j], ad[j]), j)

    def correction(self, q: np.ndarray, v: np.ndarray, j: int) -> np.ndarray | None:
        """The pelvis's motion on the plant as a generalised force Δh [N·m]; None: none.

        The plant is given τ − Δh (`sim.pelvis_root.RootedDynamics.correction`).
        """
        if self.root is None:
            return None
        return self._rooted[1].correction(q, v, j)

    def motion_key(self) -> tuple:
        """What the loads change in a run's motion, for a memo key."""
        grid = self.grid
        if grid is None:
            return ()
        key = (grid.gravity, tuple(grid.force.items()), tuple(grid.cop.items()))
        return key if self.root is None else key + self.root.key()

    def ctc_foot(self, q: np.ndarray, j: int) -> np.ndarray | None:
        """The ground's Jᵀf [N·m] on the internal model at lumped q, half-step j; None: none."""
        if not self._walking:
            return None
        grid, _plant_feet, ctc_feet = self._walking
        return ctc_feet.generalized_at(q, grid, j)

    def ctc_foot_rows(self, q: np.ndarray, js) -> np.ndarray | None:
        """`ctc_foot` at many rows: lumped q (rows, nv) at half-steps ``js``; None: none."""
        if not self._walking:
            return None
        grid, _plant_feet, ctc_feet = self._walking
        return ctc_feet.generalized_rows(q, grid, js)

    def plant_foot(self, q: np.ndarray, j: int) -> np.ndarray | None:
        """The ground's Jᵀf [N·m] on the plant's model at the plant's q; None: none."""
        if not self._walking:
            return None
        grid, plant_feet, _ctc_feet = self._walking
        return plant_feet.generalized_at(q, grid, j)

    def diverged(self):
        """The divergence handler naming the plant's joint (`engine.divergence_handler`)."""
        return divergence_handler(self.target.index, self.target.child_index)

    def finish(self, metadata: dict, device, stiffness=None) -> SimulationResult:
        """The run's `SimulationResult`: brace wrenches, ground columns and shared metadata.

        Args:
            metadata: The scenario's own metadata keys (placed first).
            device: The `Device` the run used (overrides applied), recorded and attached.
            stiffness: (36,) the cuffs' stiffness that weighs the shortcut's rigid split
                (`braces.rigid_split`); None: the device's cuffs.
        """
        log = self.log
        if self.shortcut:
            armature = {int(c): float(self.arm[c]) for c in np.flatnonzero(self.arm)} or None
            rows_gravity = None if self.grid is None else self.grid.gravity[::2]
            root = None if self.root is None else self.root.rows()
            log.wrenches[:] = brace_wrenches_at(
                self.params, self.lumped.index, log, armature, rows_gravity, root, stiffness
            )
        extra = None
        if self.loads is not None:
            extra = walking_columns(self.loads, self.params, self.lumped.model, log.q, self.dt)
        meta = {**metadata, **self.metadata(device)}
        result = assemble_result(self.lumped, log, self.desired, meta, self.braced, extra=extra)
        result.device = device
        result.loads = self.loads
        return result

    def metadata(self, device) -> dict:
        """The metadata keys every scenario records."""
        params, gait = self.params, self.gait
        meta = {
            "parameter_set": params.name,
            "subject": asdict(params.subject) if params.subject else None,
            "plant": self.plant,
            "solver": (
                "lumped legs + brace wrenches at the logged samples" if self.shortcut else "plant"
            ),
            "dt": self.dt,
            "duration": self.duration,
            "window_start_s": self.window_start,
            "warnings": list(self.notes),
            "integrator": self.integrator,
            "gait": getattr(gait, "description", "paper"),
            "gait_period_s": float(gait.period) if hasattr(gait, "period") else None,
            "device": device_metadata(device),
            "package_version": __version__,
            "notes": list(params.notes),
        }
        if self.loads is not None:
            meta["walking"] = self.loads.description()
        return meta


def walking_columns(loads, params, lumped_model: pin.Model, q_log: np.ndarray, dt: float):
    """A walking run's ground force [N], and its CoP, heel and toe [m] in the walking frame.

    The ground force is in the world's axes (`walking_loads.ground_series`); every position is
    in the walking frame of `sim.feet` (moving forward at the stride's mean speed, the floor at
    z = 0).
    """
    from ..naming import COP_AXES, SIDES, cop_column
    from .feet import FEET, FootPoints
    from .walking_loads import ground_series

    extra = ground_series(loads, lumped_model, q_log, dt)
    cop = None
    if loads.ground:
        t = np.arange(q_log.shape[0]) * dt
        cop = {}
        for s in SIDES:
            where = np.array(loads.reactions[s].cop_in_foot(t), dtype=float)
            where[~np.isfinite(extra[cop_column(s, COP_AXES[0])])] = np.nan
            cop[s] = where
    placements = np.array([m.homogeneous for m in lumped_model.jointPlacements])
    key = (q_log, dt, placements, None if cop is None else tuple(cop.values()))
    feet = FEET.get(key, loads)
    if feet is None:  # the assist levels of one motion share it
        feet = FEET.put(key, loads, FootPoints(lumped_model, loads, params).columns(q_log, dt, cop))
    extra.update({name: column.copy() for name, column in feet.items()})
    return extra


def build_run(
    params: ModelParameters,
    gait,
    *,
    plant: str,
    dt: float,
    timing: tuple[float, float, tuple[str, ...]],
    target_factory,
    shortcut: bool,
    walking,
    arm: np.ndarray | None = None,
    refine_dt=None,
) -> RunSetup:
    """Assemble a run: plant with rotors, internal model, desired grid, loads, log.

    Args:
        params: The parameter set.
        gait: The `GaitTrajectory`.
        plant: ``"lumped"`` or ``"coupled"``.
        dt: RK4 step [s] (already checked).
        timing: The duration [s], the metrics window's start [s] and its warnings, from
            `sim.timing.run_timing`.
        target_factory: Called with no argument, returns the coupled plant to integrate; not
            called on the lumped plant or the shortcut.
        shortcut: Whether the rigid-brace shortcut integrates the lumped legs.
        walking: ``"auto"``, None or a `WalkingLoads` (`walking_loads.resolve_walking`).
        arm: Reflected rotor inertia [kg·m²] per lumped column; default the device's.
        refine_dt: Called with the plant and the step [s], returns the step to use (the
            compliant braces' stability limit); None: ``dt``.
    """
    from .walking_loads import resolve_walking

    duration, window_start, notes = timing
    lumped = LumpedPlant(params)
    nv, idx = lumped.model.nv, lumped.index
    if arm is None:
        arm = reflected_inertia(params, idx, nv)
    internal = pin.Model(lumped.model)
    if np.any(arm):
        internal.armature = internal.armature + arm
    target = lumped if plant == "lumped" or shortcut else target_factory()
    if refine_dt is not None:
        dt = refine_dt(target, dt)
    ex, cx = joint_maps(idx, target)
    if np.any(arm):  # the rotors are part of the plant
        armature = np.array(target.model.armature)
        armature[ex] += arm
        target.model.armature = armature
    n = int(round(duration / dt))
    return RunSetup(
        params=params,
        gait=gait,
        plant=plant,
        dt=dt,
        n=n,
        duration=duration,
        window_start=window_start,
        notes=notes,
        lumped=lumped,
        target=target,
        shortcut=shortcut,
        internal=internal,
        arm=arm,
        ex=ex,
        cx=cx,
        desired=desired_grid(gait, idx, n, dt, nv),
        loads=resolve_walking(walking, params, gait),
    )
