"""DHChain on a robot nobody here wrote: the UR5 of example-robot-data against Pinocchio."""

from __future__ import annotations

import site
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from prlle_pin.model.dh import DHChain
from prlle_pin.model.inertia import LinkInertia

URDF_RELATIVE = Path(
    "cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
)

#: Universal Robots' published standard D–H parameters of the UR5 (θ offsets all 0).
UR5_D = (0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823)
UR5_A = (0.0, -0.425, -0.39225, 0.0, 0.0, 0.0)
UR5_ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
UR5_ROWS = tuple((0.0, d, a, alpha) for d, a, alpha in zip(UR5_D, UR5_A, UR5_ALPHA, strict=True))

# Alignment, found once by comparing the URDF's joint frames with the D–H frames at q = 0 and
# at random q, then frozen here (test_alignment_constants_match_urdf_frames re-derives them):
#  * joint map: q_DH = q_URDF, joint by joint (same zero pose, same signs, no offsets);
#  * base: D–H frame 0 is base_link turned by π about z (the URDF's own "base" frame,
#    "ROS base_link to UR 'Base' Coordinates transform"): base_link ← D–H 0 = Rz(π), no shift;
#  * tool: D–H frame 6 is the URDF's "tool0": wrist_3_link ← D–H 6 = Tr(0, 0.0823, 0) Rx(−π/2).
BASE_FROM_DH0 = pin.SE3(pin.utils.rotate("z", np.pi), np.zeros(3))
WRIST3_FROM_DH6 = pin.SE3(pin.utils.rotate("x", -np.pi / 2), np.array([0.0, 0.0823, 0.0]))
#: Gravity: −9.81 m/s² along z of base_link, which is also z of D–H frame 0.
GRAVITY_BASE = np.array([0.0, 0.0, -9.81])

N_STATES = 200
#: The URDF writes π/2 as 1.57079632679 (5e-12 rad short): positions then agree to ~5e-12 m
#: and G to ~1e-10 relative (with π/2 written in full, to 1e-15); hence 1e-9, not 1e-12.
POSITION_TOL = 1e-9
RTOL = 1e-9


def find_ur5_urdf() -> Path | None:
    """The UR5 URDF of the installed example-robot-data, searched in every site-packages."""
    roots = [*site.getsitepackages(), site.getusersitepackages(), *sys.path]
    for root in roots:
        candidate = Path(root) / URDF_RELATIVE
        if candidate.is_file():
            return candidate
    return None


URDF = find_ur5_urdf()
pytestmark = pytest.mark.skipif(
    URDF is None, reason=f"example-robot-data's {URDF_RELATIVE} not found in site-packages"
)


@lru_cache(maxsize=1)
def ur5() -> tuple[pin.Model, pin.Data]:
    model = pin.buildModelFromUrdf(str(URDF))
    model.gravity.linear = GRAVITY_BASE
    return model, model.createData()


def kinematic_chain() -> DHChain:
    return DHChain(UR5_ROWS, [LinkInertia.empty()] * 6, BASE_FROM_DH0.rotation.T @ GRAVITY_BASE)


@lru_cache(maxsize=1)
def dh_links() -> tuple[LinkInertia, ...]:
    """Each Pinocchio body inertia (joint frame j, fixed children merged) in D–H frame j."""
    model, data = ur5()
    frames = kinematic_chain().transforms(np.zeros(6))
    pin.forwardKinematics(model, data, pin.neutral(model))
    links = []
    for j in range(1, 7):
        dh_frame = BASE_FROM_DH0 * pin.SE3(frames[j - 1])
        joint_in_dh = dh_frame.inverse() * data.oMi[j]  # D–H j ← joint frame j
        body = model.inertias[j]
        link = LinkInertia(body.mass, body.lever, body.inertia)
        links.append(link.transformed(joint_in_dh.rotation, joint_in_dh.translation))
    return tuple(links)


@lru_cache(maxsize=1)
def dynamic_chain() -> DHChain:
    return DHChain(UR5_ROWS, dh_links(), BASE_FROM_DH0.rotation.T @ GRAVITY_BASE)


def random_joints(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (N_STATES, 6))


def test_urdf_has_the_six_ur5_joints() -> None:
    """The URDF loads as a fixed-base chain of the six UR5 revolute joints, in order."""
    model, _ = ur5()
    assert model.nq == model.nv == 6
    assert list(model.names)[1:] == [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ]


def test_alignment_constants_match_urdf_frames() -> None:
    """The frozen base and tool transforms are the URDF's own "base" and "tool0" frames."""
    model, _ = ur5()
    base = model.frames[model.getFrameId("base")]
    tool = model.frames[model.getFrameId("tool0")]
    assert model.frames[base.parentFrame].name == "base_link-base_fixed_joint"
    assert tool.parentJoint == model.getJointId("wrist_3_joint")
    assert BASE_FROM_DH0.isApprox(base.placement, 1e-11)
    assert WRIST3_FROM_DH6.isApprox(tool.placement, 1e-11)


def test_end_effector_position_matches_pinocchio() -> None:
    """DHChain's T₀⁶ origin equals Pinocchio's tool point to 1e-9 m at 200 random joint vectors."""
    model, data = ur5()
    chain = kinematic_chain()
    qs = random_joints(6)
    dh = chain.foot_position(qs)
    errors = []
    for q, p_dh in zip(qs, dh, strict=True):
        pin.forwardKinematics(model, data, q)
        tool = BASE_FROM_DH0.inverse() * data.oMi[6] * WRIST3_FROM_DH6
        errors.append(np.max(np.abs(tool.translation - p_dh)))
    assert max(errors) <= POSITION_TOL


def test_every_dh_frame_is_rigid_in_its_urdf_link() -> None:
    """Each D–H frame j keeps a fixed pose in URDF joint frame j at all q (1e-9 m, 1e-9 rad)."""
    model, data = ur5()
    chain = kinematic_chain()
    qs = random_joints(7)[:50]
    frames = chain.transforms(qs)
    reference = None
    for b, q in enumerate(qs):
        pin.forwardKinematics(model, data, q)
        offsets = [
            (BASE_FROM_DH0 * pin.SE3(frames[j][b])).inverse() * data.oMi[j + 1] for j in range(6)
        ]
        if reference is None:
            reference = offsets
            continue
        for now, first in zip(offsets, reference, strict=True):
            assert np.max(np.abs(now.homogeneous - first.homogeneous)) <= 1e-9


def relative_error(value: np.ndarray, reference: np.ndarray) -> float:
    return float(np.max(np.abs(value - reference)) / np.max(np.abs(reference)))


def test_mass_matrix_matches_crba() -> None:
    """With the URDF inertias moved into the D–H frames, M(q) equals CRBA to 1e-9 relative."""
    model, data = ur5()
    chain = dynamic_chain()
    qs = random_joints(8)
    dh = chain.mass_matrix(qs)
    errors = [
        relative_error(m, pin.crba(model, data, q).copy()) for q, m in zip(qs, dh, strict=True)
    ]
    assert max(errors) <= RTOL


def test_gravity_matches_pinocchio() -> None:
    """G(q) with gravity −9.81 z of base_link equals computeGeneralizedGravity to 1e-9 relative."""
    model, data = ur5()
    chain = dynamic_chain()
    qs = random_joints(9)
    dh = chain.gravity(qs)
    errors = [
        relative_error(g, pin.computeGeneralizedGravity(model, data, q).copy())
        for q, g in zip(qs, dh, strict=True)
    ]
    assert max(errors) <= RTOL


def test_coriolis_and_rnea_match_pinocchio() -> None:
    """C(q, q̇) and M q̈ + C q̇ + G equal Pinocchio's Coriolis matrix and RNEA to 1e-9 relative."""
    model, data = ur5()
    chain = dynamic_chain()
    rng = np.random.default_rng(10)
    qs = random_joints(10)
    vs = rng.uniform(-3.0, 3.0, qs.shape)
    accs = rng.uniform(-5.0, 5.0, qs.shape)
    coriolis = chain.coriolis_matrix(qs, vs)
    torques = chain.inverse_dynamics(qs, vs, accs)
    for q, v, a, c, tau in zip(qs, vs, accs, coriolis, torques, strict=True):
        assert relative_error(c, pin.computeCoriolisMatrix(model, data, q, v).copy()) <= RTOL
        assert relative_error(tau, pin.rnea(model, data, q, v, a).copy()) <= RTOL
