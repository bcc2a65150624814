"""The moving pelvis in a simulated run: prescribed root joints turning about its centre.

A run's plants and controllers are fixed-base models in the pelvis frame. On a normative gait the
pelvis turns (tilt, obliquity, rotation, `sim.pelvis.PelvisMotion`) and accelerates with the whole
body (a_b = ΣF/m + g). Each model gets a rooted twin (`rooted_model`): the same bodies and joints
behind a spherical Z–Y–X root joint at the pelvis's centre, the joint `sim.walking`'s validation
turns about, whose q, q̇, q̈ are prescribed from the data and whose torque is not used; the base's
linear acceleration is the rooted model's gravity g − a_b in the world frame.

The legs' equations of motion with the root prescribed are M_ll q̈ + b_R(q, q̇; root) = τ, where
b_R = RNEA_R(q, q̇, [q̈_root, 0]) holds gravity, the ground-free bias and every term of the
pelvis's angular velocity and acceleration. A fixed-base plant (lumped legs, rigid welds or
compliant braces, any of `sim.plant`) integrates that exactly when it is given zero gravity and
the generalised force τ − Δh with Δh = b_R − RNEA_0(q, q̇, 0) (its own bias without gravity);
the controllers' computed torque is RNEA_R(q, q̇, [q̈_root, q̈_cmd]). The welds' Jacobians of the
leg joints do not depend on the root (both sides of a weld move with it), so the braces' split is
unchanged in form.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._frozen import Memo

#: Rooted twins of fixed models, by the fixed model's value (each call returns a copy).
_ROOTED = Memo(8)


def rooted_model(model: pin.Model, frame: str = "pelvis") -> pin.Model:
    """``model`` behind a spherical Z–Y–X root joint at ``frame`` (the pelvis's centre).

    Joint k of ``model`` is joint k + 1 of the result and its velocity index is 3 more; with
    the root at rest (q = 0) every placement is the fixed model's. Armature is copied.

    Args:
        model: A fixed-base model whose ``frame`` is fixed to the universe.
        frame: The frame the root turns about.
    """
    fid = model.getFrameId(frame)
    centre = model.frames[fid].placement.translation.copy()
    key = (
        np.array([m.homogeneous for m in model.jointPlacements]),
        np.array([i.toDynamicParameters() for i in model.inertias]),
        np.asarray(model.armature),
        centre,
    )
    cached = _ROOTED.get(key, None)
    if cached is None:
        root = pin.Model()
        jid = root.addJoint(0, pin.JointModelSphericalZYX(), pin.SE3(np.eye(3), centre), "root")
        root.addJointFrame(jid, -1)
        root.appendBodyToJoint(jid, pin.Inertia.Zero(), pin.SE3.Identity())
        root_frame = root.getFrameId("root")
        shift = pin.SE3(np.eye(3), -centre)
        legs = pin.Model(model)
        # appendModel checks lower ≤ upper velocity limits, which a parsed model may not meet
        # (Pinocchio 4 leaves the lower ones at +max); no simulation here uses them
        for m in (root, legs):
            m.lowerVelocityLimit = -np.abs(np.asarray(m.upperVelocityLimit))
        cached = pin.appendModel(root, legs, root_frame, shift)
        armature = np.zeros(cached.nv)
        armature[3:] = np.asarray(model.armature)
        cached.armature = armature
        _ROOTED.put(key, None, cached)
    return pin.Model(cached)


def _carried_motion(q, v, a, gravity, centre) -> tuple[np.ndarray, np.ndarray]:
    """The motion of a frame at −``centre`` from a Z–Y–X spherical joint's origin, per row.

    The joint (Pinocchio's ``JointModelSphericalZYX``, R = R_z(q₀) R_y(q₁) R_x(q₂)) turns about
    its origin: its body rate is ω = S(q) q̇ and its spatial acceleration (0, ω̇) with
    ω̇ = S q̈ + Ṡ q̇; carried to the frame, twist (c × ω, ω) and acceleration (c × ω̇, ω̇); −Rᵀg
    is added to the latter's linear part. `tests/test_cuff_kernel.py` checks it against
    Pinocchio's forward kinematics.

    Args:
        q: (rows, 3) the joint's angles [rad].
        v: (rows, 3) rates [rad/s].
        a: (rows, 3) accelerations [rad/s²].
        gravity: (rows, 3) g in the world [m/s²].
        centre: The joint's origin in the frame [m].

    Returns:
        The twist and the acceleration, each (rows, 6) (linear, angular).
    """
    sz, sy, sx = np.sin(q.T)
    cz, cy, cx = np.cos(q.T)
    dz, dy, dx = v.T
    ddz, ddy, ddx = a.T
    omega = np.stack([dx - dz * sy, dy * cx + dz * cy * sx, -dy * sx + dz * cy * cx], axis=1)
    omega_dot = np.stack(
        [
            ddx - ddz * sy - dz * cy * dy,
            ddy * cx - dy * sx * dx + ddz * cy * sx - dz * sy * dy * sx + dz * cy * cx * dx,
            -ddy * sx - dy * cx * dx + ddz * cy * cx - dz * sy * dy * cx - dz * cy * sx * dx,
        ],
        axis=1,
    )
    # R = R_z R_y R_x; Rᵀ g row by row
    rot = np.empty((len(q), 3, 3))
    rot[:, 0] = np.stack([cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx], axis=1)
    rot[:, 1] = np.stack([sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx], axis=1)
    rot[:, 2] = np.stack([-sy, cy * sx, cy * cx], axis=1)
    twist = np.concatenate([np.cross(centre, omega), omega], axis=1)
    accel = np.concatenate([np.cross(centre, omega_dot), omega_dot], axis=1)
    accel[:, :3] -= np.einsum("nji,nj->ni", rot, gravity)
    return twist, accel


class PelvisRoot:
    """The pelvis's prescribed root motion on RK4's half-step grid t = j·dt/2.

    Args:
        loads: The run's `WalkingLoads` (its pelvis orientation must be on).
        n: Number of steps.
        dt: Step [s].

    Attributes:
        q, v, a: (2n+1, 3) the root joint's Z–Y–X angles [rad], rates [rad/s], accelerations.
        gravity: (2n+1, 3) the rooted models' gravity g − a_b in the world frame [m/s²].
    """

    def __init__(self, loads, n: int, dt: float) -> None:
        t = np.arange(2 * n + 1) * (dt / 2.0)
        self.q, self.v, self.a = loads.pelvis.euler(t)
        g = np.tile(loads.g, (t.shape[0], 1))
        if loads.pelvis_acceleration:
            world = [r.force(t) for r in loads.reactions.values()]
            g = -sum(world) / loads.mass
        self.gravity = g

    def base_motion(self, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The motion of the frame the root carries about ``centre`` [m], at every half-step.

        Its twist and spatial acceleration (−g folded in), each (2n+1, 6), in its own axes
        (`_carried_motion`; for `RootedDynamics.base_motion`), kept per centre.
        """
        key = tuple(np.round(centre, 12))
        cache = self.__dict__.setdefault("_bases", {})
        if key not in cache:
            cache[key] = _carried_motion(self.q, self.v, self.a, self.gravity, centre)
        return cache[key]

    def rows(self) -> PelvisRoot:
        """The same motion at the logged rows only (every second half-step)."""
        out = object.__new__(PelvisRoot)
        out.q, out.v, out.a, out.gravity = self.q[::2], self.v[::2], self.a[::2], self.gravity[::2]
        return out

    def key(self) -> tuple:
        """What a memo of a run's motion must match (`fastpath.MOTIONS`)."""
        return (self.q, self.v, self.a, self.gravity)


class RootedDynamics:
    """A fixed-base model's rooted twin, evaluated at the prescribed root of half-step j.

    Args:
        model: The fixed-base model (its armature included).
        root: The run's `PelvisRoot`.
    """

    def __init__(self, model: pin.Model, root: PelvisRoot) -> None:
        self.root = root
        self.model = rooted_model(model)
        self.data = self.model.createData()
        self.free = pin.Model(model)  # the fixed model without gravity: its own bias C q̇
        self.free.gravity.linear = np.zeros(3)
        self.free_data = self.free.createData()
        nq, nv = self.model.nq, self.model.nv
        self._q, self._v, self._a = np.zeros(nq), np.zeros(nv), np.zeros(nv)

    def _state(self, q, v, a, j: int):
        root = self.root
        self.model.gravity.linear = root.gravity[j]
        self._q[:3], self._q[3:] = root.q[j], q
        self._v[:3], self._v[3:] = root.v[j], v
        self._a[:3], self._a[3:] = root.a[j], a
        return self._q, self._v, self._a

    def base_motion(self) -> tuple[np.ndarray, np.ndarray]:
        """The legs' base (the fixed model's world, carried by the root) at every half-step.

        Returns:
            Its twist (2n+1, 6) and its spatial acceleration with −g folded in (2n+1, 6), in its
            own frame (linear, angular), for `tree_kernel.rnea_moving_base` on the fixed model.
        """
        centre = self.model.jointPlacements[1].translation.copy()
        return self.root.base_motion(centre)

    def rnea(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, j: int) -> np.ndarray:
        """The legs' torques [N·m] for q̈ = ``a`` with the root's motion at half-step j."""
        tau = pin.rnea(self.model, self.data, *self._state(q, v, a, j))
        return tau[3:]

    def correction(self, q: np.ndarray, v: np.ndarray, j: int) -> np.ndarray:
        """Δh [N·m]: the root's bias less the fixed model's own (no gravity) at half-step j."""
        zero = np.zeros_like(v)
        free = pin.rnea(self.free, self.free_data, q, v, zero)
        return self.rnea(q, v, zero, j) - free
