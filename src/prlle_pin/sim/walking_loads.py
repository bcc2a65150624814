"""Walking loads on a simulated run: ground force at the CoP, pelvis orientation, base acceleration.

`WalkingLoads` supplies, at any time, what a run on a normative gait adds to the paper's
scenario: each foot's ground force (the data's, scaled by the weight of the child plus the
device, which stands on its own foot plate, with a medio-lateral force from the centre of mass's
sway, `sim.frontal`) at the modelled centre of pressure (default the measured progression along
and across the foot, `sim.ground`), as generalised
forces Jᵀf on the plant (on the device's foot plate in the coupled plant, so the foot brace
carries the child's share) and in the computed torque reference (τ_CTC = M q̈ + h − Jᵀf on the
lumped model); and the pelvis's measured orientation and whole-body acceleration as the
effective gravity R(t)ᵀ(g − a_b) in the pelvis frame.

With the pelvis's orientation on, every model of the run turns with it through a prescribed
root joint at the pelvis's centre (`sim.pelvis_root`), so its angular velocity and acceleration
are in every load, as in the validation's inverse dynamics (`sim.walking`); the effective gravity
above is then used only where no root is (the orientation switched off). Left out, as
everywhere: the trunk's and arms' own motion. Every part can be switched off; with all
three off the loads are exactly zero and gravity exactly g, so a run is the paper's run.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._frozen import FrozenMap
from ..errors import ParameterError
from ..model.anthropometry import Subject
from ..model.device import Device
from ..model.parameters import ModelParameters
from ..naming import SIDES
from .fastpath import GROUND
from .frontal import SPLITS, check_split
from .ground import DEFAULT_COP_MODEL, FootGeometry, check_cop_model, foot_reactions
from .pelvis import PelvisMotion
from .tree_kernel import KinematicTables, point_forces

#: Vertical force (fraction of body weight) above which a foot's CoP is logged (the data's mean
#: vertical force stays near 0.0006 BW through swing, not exactly zero).
COP_MIN_LOAD = 0.01


class WalkingLoads:
    """Ground force, pelvis orientation and base acceleration of a run on a normative gait.

    Args:
        params: The parameter set (its subject's mass and foot; for a published set, the
            nominal boy10's, the paper's child).
        gait: A normative `GaitTrajectory` (its speed class and stride time are used).
        ground: Apply the ground forces.
        pelvis_orientation: Turn gravity and the ground forces with the measured pelvis.
        pelvis_acceleration: Accelerate the base with the whole body (a = ΣF/m + g).
        cop_model: One of `sim.ground.COP_MODELS` (default ``"measured"``).
        frontal: Add the medio-lateral ground force (`sim.frontal`; with ``ground``).
        frontal_split: How that force is shared between the feet in double support
            (`sim.frontal.SPLITS`; default the children's measured per-foot curve).
        with_device: Whether the device's mass walks too (its weight on the ground force).
    """

    #: The double-support split of the modelled medio-lateral force (None: measured loads).
    frontal_split: str | None = None

    def __init__(
        self,
        params: ModelParameters,
        gait,
        *,
        ground: bool = True,
        pelvis_orientation: bool = True,
        pelvis_acceleration: bool = True,
        cop_model: str = DEFAULT_COP_MODEL,
        with_device: bool = True,
        frontal: bool = True,
        frontal_split: str = SPLITS[0],
    ) -> None:
        speed = getattr(gait, "normative_speed", None)
        if speed is None and (ground or pelvis_orientation or pelvis_acceleration):
            raise ParameterError(
                "gait", getattr(gait, "description", gait), "a normative gait for walking loads"
            )
        self.ground = bool(ground)
        self.pelvis_orientation = bool(pelvis_orientation)
        self.pelvis_acceleration = bool(pelvis_acceleration) and self.ground
        self.cop_model = check_cop_model(cop_model)
        self.frontal = bool(frontal) and self.ground
        self.frontal_split = check_split(frontal_split)
        self.child = params.subject if params.subject is not None else Subject.preset("boy10")
        device = params.device if params.device is not None else Device.paper()
        self.mass = self.child.mass + (device.total_mass if with_device else 0.0)
        self.g = np.array([0.0, 0.0, -params.gravity])
        self.period = float(gait.period)
        self.foot = FootGeometry.of(self.child)
        self.reactions = {}
        if speed is not None:
            weight = self.mass * params.gravity
            self.reactions = foot_reactions(
                speed,
                weight,
                self.period,
                self.foot,
                cop_model=cop_model,
                com_height=params.hip_height if self.frontal else None,
                frontal_split=self.frontal_split,
            )
        self.pelvis = PelvisMotion(speed, self.period) if self.pelvis_orientation else None

    @property
    def active(self) -> bool:
        """Whether any load is on (False: the run is the paper's scenario exactly)."""
        return self.ground or self.pelvis_orientation or self.pelvis_acceleration

    def description(self) -> dict:
        """The settings, for a run's metadata."""
        return {
            "ground": self.ground,
            "pelvis_orientation": self.pelvis_orientation,
            "pelvis_acceleration": self.pelvis_acceleration,
            "cop_model": self.cop_model if self.ground else None,
            "frontal": self.frontal,
            "frontal_split": self.frontal_split if self.frontal else None,
            "walking_mass_kg": self.mass,
            "speed": self.reactions["right"].speed if self.reactions else None,
        }

    def rotation(self, t: float) -> np.ndarray:
        """The pelvis's rotation in the world at time t [s] (identity when switched off)."""
        return self.pelvis.rotation(t) if self.pelvis is not None else np.eye(3)

    def rotations(self, t: np.ndarray) -> np.ndarray:
        """The pelvis's rotations (N, 3, 3) at times t [s] (identities when switched off)."""
        t = np.asarray(t, dtype=float)
        if self.pelvis is None:
            return np.tile(np.eye(3), (t.shape[0], 1, 1))
        z, y, x = self.pelvis.euler(t)[0].T
        cz, sz, cy, sy, cx, sx = np.cos(z), np.sin(z), np.cos(y), np.sin(y), np.cos(x), np.sin(x)
        r = np.empty((t.shape[0], 3, 3))
        r[:, 0, 0], r[:, 0, 1], r[:, 0, 2] = cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx
        r[:, 1, 0], r[:, 1, 1], r[:, 1, 2] = sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx
        r[:, 2, 0], r[:, 2, 1], r[:, 2, 2] = -sy, cy * sx, cy * cx
        return r

    def world_forces(self, t: float) -> dict[str, np.ndarray]:
        """Each foot's ground force (3,) [N] in the world frame (empty when switched off)."""
        if not self.ground:
            return {}
        return {s: g.force(np.array([t]))[0] for s, g in self.reactions.items()}

    def gravity(self, t: float) -> np.ndarray:
        """The effective gravity R(t)ᵀ(g − a_b) [m/s²] in the pelvis (model) frame."""
        g = self.g
        if self.pelvis_acceleration:
            total = sum(self.world_forces(t).values())
            g = -np.asarray(total, dtype=float) / self.mass
        if self.pelvis is not None:
            return self.rotation(t).T @ g
        return g


class LoadGrid:
    """The loads on RK4's half-step grid t = j·dt/2 (j = 0…2n), precomputed for speed.

    Attributes:
        gravity: (2n+1, 3) effective gravity in the pelvis frame [m/s²].
        force: ``side ->`` (2n+1, 3) ground force in the pelvis frame [N].
        cop: ``side ->`` (2n+1, 3) CoP along the foot, depth below the ankle, lateral [m].
    """

    def __init__(self, loads: WalkingLoads, n: int, dt: float) -> None:
        t = np.arange(2 * n + 1) * (dt / 2.0)
        rot = loads.rotations(t)  # (2n+1, 3, 3)
        world = {s: g.force(t) for s, g in loads.reactions.items()} if loads.ground else {}
        g = np.tile(loads.g, (t.shape[0], 1))
        if loads.pelvis_acceleration:
            g = -sum(world.values()) / loads.mass
        self.gravity = np.einsum("nji,nj->ni", rot, g)
        self.force = {s: np.einsum("nji,nj->ni", rot, f) for s, f in world.items()}
        self.cop = {s: loads.reactions[s].cop_in_foot(t) for s in world}


class FootLoad:
    """Applies the ground forces to one Pinocchio model's feet as generalised forces Jᵀf.

    Args:
        model: The model (a fixed base in the pelvis frame).
        ankles: ``side ->`` the joint id of the foot body the ground pushes.
    """

    def __init__(self, model: pin.Model, ankles: dict[str, int]) -> None:
        # a copy with one frame per foot, moved to the centre of pressure at each call
        self.model = pin.Model(model)
        self.ankles = dict(ankles)
        self._cop = {
            s: self.model.addFrame(
                pin.Frame(f"{s}_ground_cop", j, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME)
            )
            for s, j in self.ankles.items()
        }
        self.data = self.model.createData()
        pin.forwardKinematics(self.model, self.data, pin.neutral(self.model))
        self._axis = {}
        self._down = {}
        self._lateral = {}
        for s, j in self.ankles.items():
            r = self.data.oMi[j].rotation
            self._axis[s] = r.T @ np.array([1.0, 0.0, 0.0])
            self._down[s] = r.T @ np.array([0.0, 0.0, -1.0])
            self._lateral[s] = r.T @ np.array([0.0, -1.0 if s == "right" else 1.0, 0.0])
        self._grid: tuple = (None, {}, {})
        try:  # the compiled Jᵀf (`tree_kernel.point_forces`) for the project's revolute trees
            self._tables = KinematicTables(self.model, []).joints()
        except ValueError:
            self._tables = None
        self._packed: tuple = (None, None)

    def point(self, side: str, along: float, depth: float, lateral: float = 0.0) -> np.ndarray:
        """A foot point in the ankle's body frame: ahead, below and lateral of the ankle [m]."""
        return along * self._axis[side] + depth * self._down[side] + lateral * self._lateral[side]

    def _points(self, grid: LoadGrid) -> tuple[dict, dict]:
        """Each loaded foot's CoP in its ankle's body frame, and where it is loaded, on ``grid``."""
        if self._grid[0] is not grid:
            points, loaded = {}, {}
            for s, forces in grid.force.items():
                loaded[s] = np.any(forces != 0.0, axis=1)
                cop = np.where(loaded[s][:, None], grid.cop[s], 0.0)
                points[s] = (
                    cop[:, :1] * self._axis[s]
                    + cop[:, 1:2] * self._down[s]
                    + cop[:, 2:3] * self._lateral[s]
                )
            self._grid = (grid, points, loaded)
        return self._grid[1], self._grid[2]

    def packed(self, grid: LoadGrid) -> tuple:
        """(ankles, CoP per half-step in each ankle's frame, force per half-step) as arrays.

        For `tree_kernel.point_forces` (the rows of half-step j: ``points[j]``, ``forces[j]``).
        """
        if self._packed[0] is not grid:
            points, _loaded = self._points(grid)
            sides = [s for s in grid.force if s in self.ankles]
            bodies = np.array([self.ankles[s] for s in sides], dtype=np.int64)
            at = np.ascontiguousarray(np.stack([points[s] for s in sides], axis=1))
            force = np.ascontiguousarray(np.stack([grid.force[s] for s in sides], axis=1))
            self._packed = (grid, (bodies, at, force))
        return self._packed[1]

    def generalized_at(self, q: np.ndarray, grid: LoadGrid, j: int) -> np.ndarray:
        """Σ Jᵀf [N·m] of the ground forces at half-step j of a `LoadGrid`, configuration q.

        Each force acts at its centre of pressure, a frame on the foot moved there: Jᵀf with J
        the point's linear Jacobian in the world-aligned axes the forces are given in; compiled
        for the project's revolute trees (`tree_kernel.point_forces`), Pinocchio's frame
        Jacobians otherwise (`pinocchio_generalized_at`, which also checks the former).
        """
        if self._tables is None or not grid.force:
            return self.pinocchio_generalized_at(q, grid, j)
        bodies, at, force = self.packed(grid)
        out = np.empty(self.model.nv)
        point_forces(q, *self._tables, bodies, at[j], force[j], out)
        return out

    def pinocchio_generalized_at(self, q: np.ndarray, grid: LoadGrid, j: int) -> np.ndarray:
        """`generalized_at` by Pinocchio's frame Jacobians."""
        out = np.zeros(self.model.nv)
        if not grid.force:
            return out
        points, loaded = self._points(grid)
        model, data, frames = self.model, self.data, self.model.frames
        pin.computeJointJacobians(model, data, q)  # and the placements
        for s, forces in grid.force.items():
            if not loaded[s][j]:
                continue
            fid = self._cop[s]
            frames[fid].placement.translation = points[s][j]
            jac = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            out += forces[j] @ jac[:3]
        return out

    def generalized_rows(self, q: np.ndarray, grid: LoadGrid, js) -> np.ndarray:
        """`generalized_at` for many rows at once: q (rows, nv) at half-steps ``js``.

        The kinematics are taken row by row (one Jacobian pass each), the forces' moments and
        Jᵀf for every row at once.
        """
        rows = q.shape[0]
        out = np.zeros((rows, self.model.nv))
        sides = [s for s in grid.force if s in self.ankles]
        if not sides:
            return out
        rot = {s: np.empty((rows, 3, 3)) for s in sides}
        jac = {s: np.empty((rows, 6, self.model.nv)) for s in sides}
        model, data, local = self.model, self.data, pin.ReferenceFrame.LOCAL
        for k in range(rows):
            pin.computeJointJacobians(model, data, q[k])
            for s in sides:
                jid = self.ankles[s]
                rot[s][k] = data.oMi[jid].rotation
                jac[s][k] = pin.getJointJacobian(model, data, jid, local)
        points, _loaded = self._points(grid)
        for s in sides:
            f, p = grid.force[s][js], points[s][js]
            fl = np.einsum("nji,nj->ni", rot[s], f)  # Rᵀf, in the ankle's body frame
            wrench = np.concatenate([fl, np.cross(p, fl)], axis=1)
            out += np.einsum("nij,ni->nj", jac[s], wrench)
        return out


def resolve_walking(walking, params: ModelParameters, gait) -> WalkingLoads | None:
    """The loads of a run.

    ``"auto"`` gives a normative gait its default `WalkingLoads` (all on) and any other gait
    none; None or False gives none; a `WalkingLoads` is used as given.
    """
    if walking is None or walking is False:
        return None
    if isinstance(walking, str):
        if walking != "auto":
            raise ParameterError("walking", walking, "'auto', None or a WalkingLoads")
        if getattr(gait, "normative_speed", None) is None:
            return None
        return WalkingLoads(params, gait)
    if not isinstance(walking, WalkingLoads):
        raise ParameterError("walking", walking, "'auto', None or a WalkingLoads")
    return walking


def ankle_ids(model: pin.Model, tree: str) -> dict[str, int]:
    """``side ->`` the ankle joint id of one tree (``exo``, ``child``, ``lumped``) of a model."""
    from ..model.urdf import tree_prefix

    return {s: model.getJointId(tree_prefix(s, tree) + "ankle") for s in SIDES}


def _frozen(columns: dict[str, np.ndarray]) -> FrozenMap:
    """The columns, read-only."""
    for column in columns.values():
        column.flags.writeable = False
    return FrozenMap(columns)


def ground_series(
    loads: WalkingLoads, lumped_model: pin.Model, q_log: np.ndarray, dt: float
) -> dict[str, np.ndarray]:
    """The ``{side}.grf.*`` columns [N] of a run (world axes) and its ``{side}.cop.*`` mask.

    The CoP columns hold 0 where the foot is loaded and NaN where it is not; `sim.feet` places
    the loaded ones in the walking frame (`sim.setup.walking_columns`).

    Args:
        loads: The run's loads.
        lumped_model: The lumped model whose q order ``q_log`` has.
        q_log: Logged joint angles (n+1, nv) [rad].
        dt: Step [s].
    """
    placements = np.array([m.homogeneous for m in lumped_model.jointPlacements])
    key = (q_log, dt, placements)
    series = GROUND.get(key, loads)
    if series is None:
        series = GROUND.put(key, loads, _ground_series(loads, lumped_model, q_log, dt))
    return {name: column.copy() for name, column in series.items()}


def _ground_series(
    loads: WalkingLoads, lumped_model: pin.Model, q_log: np.ndarray, dt: float
) -> FrozenMap:
    """`ground_series`, computed."""
    from ..naming import COP_AXES, GRF_COMPONENTS, cop_column, grf_column

    n = q_log.shape[0]
    out = {}
    for s in SIDES:
        for c in GRF_COMPONENTS:
            out[grf_column(s, c)] = np.zeros(n)
        for a in COP_AXES:
            out[cop_column(s, a)] = np.full(n, np.nan)
    if not loads.ground:
        return _frozen(out)
    # the forces at once; the CoP is placed in the walking frame by `sim.feet` (here: 0 where
    # the foot is loaded, NaN where it is not)
    t = np.arange(n) * dt
    for s in SIDES:
        f = loads.reactions[s].force(t)  # (n, 3) [N], world frame
        for i, c in enumerate(GRF_COMPONENTS):
            out[grf_column(s, c)] = np.asarray(f[:, i], dtype=float).copy()
        loaded = f[:, 2] > COP_MIN_LOAD * loads.mass * -loads.g[2]
        for a in COP_AXES:
            out[cop_column(s, a)][loaded] = 0.0
    return _frozen(out)
