"""Clinical joint angles (flexion, adduction, internal rotation, dorsiflexion) to D–H θ angles.

Clinical hip angles are a Cardan sequence of the thigh relative to the pelvis: flexion about the
pelvis's medio-lateral axis, then adduction about the floating antero-posterior axis, then
internal rotation about the thigh's long axis. The device's hip is its own D–H sequence
(hip frontal about z₀, hip transverse, hip sagittal), so the hip is converted as a rotation:
the thigh's orientation from the clinical sequence, then the three D–H angles that give that
orientation (Newton on SO(3), started from the angle-by-angle mapping). Knee flexion and ankle
dorsiflexion are single axes and map with a sign per leg. The signs follow from the D–H table
(Table 2) and are checked by kinematics in the tests: hip flexion moves the knee anterior,
adduction medial, internal rotation turns the toe medial, knee flexion moves the ankle
posterior of the thigh line, dorsiflexion raises the toe.

Pelvis frame: x forward, y left, z up (as `model.urdf.R_PELVIS_DH0`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..errors import ParameterError
from ..model.device import DHRow
from ..model.urdf import R_PELVIS_DH0
from ..naming import JOINTS, SIDES

#: The conventions of a gait CSV's angles.
CONVENTIONS = ("dh", "clinical")
#: Angle-by-angle sign of the clinical angle in each D–H joint angle, per leg (JOINTS order:
#: adduction, internal rotation, flexion, knee flexion, dorsiflexion).
CLINICAL_SIGNS = {
    "right": np.array([-1.0, 1.0, 1.0, -1.0, 1.0]),
    "left": np.array([1.0, -1.0, -1.0, 1.0, -1.0]),
}
_NEWTON_TOL = 1e-13
_NEWTON_ITER = 50


def check_convention(convention: str) -> str:
    """``convention`` if it is ``"dh"`` or ``"clinical"``, else ParameterError."""
    if convention not in CONVENTIONS:
        raise ParameterError("gait_convention", convention, f"one of {', '.join(CONVENTIONS)}")
    return convention


def rot_x(a: float) -> np.ndarray:
    """Rotation by ``a`` [rad] about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Rotation by ``a`` [rad] about y."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Rotation by ``a`` [rad] about z."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def clinical_thigh_rotation(
    side: str, flexion: float, adduction: float, internal_rotation: float
) -> np.ndarray:
    """The thigh's rotation relative to its neutral pose, in the pelvis frame (x fwd, y left, z up).

    Args:
        side: ``"right"`` or ``"left"``.
        flexion: Hip flexion [rad] (knee moves anterior).
        adduction: Hip adduction [rad] (knee moves medial).
        internal_rotation: Hip internal rotation [rad] (toe turns medial).

    Returns:
        R (3, 3): flexion about −y, then adduction about the floating x axis (+x on the right,
        −x on the left), then internal rotation about the thigh's long axis (+z on the right,
        −z on the left).
    """
    m = 1.0 if side == "right" else -1.0
    return rot_y(-flexion) @ rot_x(m * adduction) @ rot_z(m * internal_rotation)


def _hip_rotation(rows: tuple[DHRow, ...], q: np.ndarray) -> np.ndarray:
    """Rotation of D–H frame 3 (thigh) in the pelvis frame at hip angles q (3,) [rad]."""
    r = R_PELVIS_DH0.copy()
    for row, theta in zip(rows[:3], q, strict=True):
        r = r @ row.transform(float(theta))[:3, :3]
    return r


def _log3(r: np.ndarray) -> np.ndarray:
    """The rotation vector of a rotation matrix (its angle below π) [rad]."""
    cos = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos)
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return 0.5 * w
    return angle / (2.0 * np.sin(angle)) * w


def device_hip_angles(
    rows: tuple[DHRow, ...], side: str, target: np.ndarray, guess: np.ndarray
) -> np.ndarray:
    """The device's hip angles (frontal, transverse, sagittal) [rad] giving a thigh rotation.

    Args:
        rows: The leg's D–H rows (the first three are used).
        side: The leg.
        target: The thigh's rotation relative to neutral, in the pelvis frame (3, 3).
        guess: Starting angles (3,) [rad].

    Returns:
        q (3,) [rad] with the thigh's pelvis-frame orientation equal to ``target`` times the
        neutral one (residual below 1e-12 rad).
    """
    del side
    goal = target @ _hip_rotation(rows, np.zeros(3))
    q = np.array(guess, dtype=float)
    eps = 1e-7
    for _ in range(_NEWTON_ITER):
        err = _log3(goal @ _hip_rotation(rows, q).T)  # world-frame error
        if np.linalg.norm(err) < _NEWTON_TOL:
            break
        jac = np.empty((3, 3))
        base = _hip_rotation(rows, q)
        for k in range(3):
            dq = q.copy()
            dq[k] += eps
            jac[:, k] = _log3(_hip_rotation(rows, dq) @ base.T) / eps
        q = q + np.linalg.solve(jac, err)
    return q


def clinical_to_dh(
    rows: Mapping[str, tuple[DHRow, ...]], side: str, clinical: np.ndarray
) -> np.ndarray:
    """Convert clinical angles of one leg to the device's D–H θ angles.

    Args:
        rows: ``side ->`` that leg's D–H rows (e.g. ``{s: params.leg(s).dh}``).
        side: The leg.
        clinical: (N, 5) [rad] in JOINTS column order: adduction, internal rotation, flexion,
            knee flexion, dorsiflexion.

    Returns:
        (N, 5) D–H θ angles [rad], JOINTS order.
    """
    if side not in SIDES:
        raise ParameterError("side", side, f"one of {', '.join(SIDES)}")
    c = np.atleast_2d(np.asarray(clinical, dtype=float))
    if c.shape[1] != len(JOINTS):
        raise ParameterError("clinical", c.shape, f"shape (N, {len(JOINTS)})")
    signs = CLINICAL_SIGNS[side]
    out = c * signs
    leg_rows = rows[side]
    for i, (add, rot, flex, _k, _a) in enumerate(c):
        target = clinical_thigh_rotation(side, flex, add, rot)
        out[i, :3] = device_hip_angles(leg_rows, side, target, out[i, :3])
    return out


def angle_by_angle(side: str, clinical: np.ndarray) -> np.ndarray:
    """The naive mapping, each clinical angle times its sign (for comparison) [rad]."""
    return np.asarray(clinical, dtype=float) * CLINICAL_SIGNS[side]
