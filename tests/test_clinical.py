"""Clinical joint angles to the device's D–H angles: kinematics on both legs and CSV equivalence."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from prlle_pin import parameter_set
from prlle_pin.model.device import dh_table
from prlle_pin.model.urdf import build_urdf, load_pinocchio, tree_prefix
from prlle_pin.naming import JOINTS, SIDES
from prlle_pin.sim import normative as nd
from prlle_pin.sim.clinical import (
    _hip_rotation,
    angle_by_angle,
    clinical_thigh_rotation,
    clinical_to_dh,
)
from prlle_pin.sim.gait import GaitTrajectory
from prlle_pin.sim.passive import simulate_passive

PARAMS = parameter_set("boy10")
MODEL = load_pinocchio(build_urdf(PARAMS, "lumped"))
DATA = MODEL.createData()
ROWS = {s: PARAMS.leg(s).dh for s in SIDES}
MEDIAL = {"right": 1.0, "left": -1.0}  # world y (left) of a medial move
ANGLE = 0.2  # [rad]


def points(side: str, dh: np.ndarray) -> dict[str, np.ndarray]:
    """World positions of hip (frame 2), knee, ankle and toe of one leg at its D–H angles."""
    q = pin.neutral(MODEL)
    prefix = tree_prefix(side, "lumped")
    for j, joint in enumerate(JOINTS):
        q[MODEL.idx_qs[MODEL.getJointId(prefix + joint)]] = dh[j]
    pin.framesForwardKinematics(MODEL, DATA, q)
    frame = {"hip": "dh2", "knee": "dh3", "ankle": "dh4", "toe": "dh5"}
    return {k: DATA.oMf[MODEL.getFrameId(prefix + f)].translation.copy() for k, f in frame.items()}


def pose(side: str, **clinical: float) -> dict[str, np.ndarray]:
    """The leg's points at clinical angles (names as JOINTS, radians), converted as rotations."""
    c = np.array([[clinical.get(j, 0.0) for j in JOINTS]])
    return points(side, clinical_to_dh(ROWS, side, c)[0])


@pytest.mark.parametrize("side", SIDES)
def test_hip_flexion_moves_the_knee_anterior(side):
    """Clinical hip flexion moves the knee forward (+x) and up, not sideways."""
    d = pose(side, hip_sagittal=ANGLE)["knee"] - pose(side)["knee"]
    assert d[0] > 0.05 and d[2] > 0.0 and abs(d[1]) < 1e-9


@pytest.mark.parametrize("side", SIDES)
def test_hip_adduction_moves_the_knee_medial(side):
    """Clinical hip adduction moves the knee toward the body's midline."""
    d = pose(side, hip_frontal=ANGLE)["knee"] - pose(side)["knee"]
    assert MEDIAL[side] * d[1] > 0.05 and abs(d[0]) < 1e-9


@pytest.mark.parametrize("side", SIDES)
def test_internal_rotation_turns_the_toe_medial(side):
    """Clinical internal rotation turns the foot (ankle to toe) toward the midline."""
    p0, p1 = pose(side), pose(side, hip_transverse=ANGLE)
    foot0, foot1 = p0["toe"] - p0["ankle"], p1["toe"] - p1["ankle"]
    assert MEDIAL[side] * (foot1[1] - foot0[1]) > 0.03
    np.testing.assert_allclose(p1["ankle"][2], p0["ankle"][2], atol=1e-9)  # about the long axis


@pytest.mark.parametrize("side", SIDES)
def test_knee_flexion_moves_the_ankle_posterior_of_the_thigh_line(side):
    """Clinical knee flexion puts the ankle behind the hip–knee line."""
    p = pose(side, knee=ANGLE)
    thigh = p["knee"] - p["hip"]
    behind = (p["ankle"] - p["knee"])[0] - thigh[0] / thigh[2] * (p["ankle"] - p["knee"])[2]
    assert behind < -0.05


@pytest.mark.parametrize("side", SIDES)
def test_dorsiflexion_raises_the_toe(side):
    """Clinical ankle dorsiflexion lifts the toe above the ankle."""
    p = pose(side, ankle=ANGLE)
    assert p["toe"][2] - p["ankle"][2] > 0.03


@pytest.mark.parametrize("side", SIDES)
def test_hip_is_converted_as_a_rotation(side):
    """The device's hip angles reproduce the clinical thigh orientation to 1e-12 for combined angles."""
    rng = np.random.default_rng(3)
    rows = {s: dh_table(s, (0.0,) * 5) for s in SIDES}
    c = rng.uniform(-0.6, 0.6, size=(20, 5))
    q = clinical_to_dh(rows, side, c)
    for ci, qi in zip(c, q, strict=True):
        want = clinical_thigh_rotation(side, ci[2], ci[0], ci[1]) @ _hip_rotation(
            rows[side], np.zeros(3)
        )
        np.testing.assert_allclose(_hip_rotation(rows[side], qi[:3]), want, atol=1e-12)


def test_rotation_differs_from_angle_by_angle_by_a_few_degrees_on_free_speed_data():
    """On the free-speed data the rotation mapping differs from the one-by-one mapping by 1–3°."""
    d = nd.angles("free")
    c = np.radians(
        np.column_stack(
            [
                d["hip_adduction"],
                d["hip_internal_rotation"],
                d["hip_flexion"],
                d["knee_flexion"],
                d["ankle_dorsiflexion"],
            ]
        )
    )
    worst = max(
        np.degrees(np.abs(clinical_to_dh(ROWS, s, c) - angle_by_angle(s, c)).max()) for s in SIDES
    )
    assert 1.0 < worst < 3.0


def test_clinical_csv_of_the_normative_angles_gives_the_normative_run(tmp_path):
    """A clinical CSV of the right leg's normative angles and ``normative:free`` give the same run to 1e-9 rad."""
    gait = GaitTrajectory.normative("free", PARAMS)
    d = nd.angles("free")
    cols = {
        "hip_frontal": "hip_adduction",
        "hip_transverse": "hip_internal_rotation",
        "hip_sagittal": "hip_flexion",
        "knee": "knee_flexion",
        "ankle": "ankle_dorsiflexion",
    }
    t = gait.period * np.arange(50) / 50
    lines = ["t," + ",".join(f"right.{j}" for j in JOINTS)]
    for i, ti in enumerate(t):
        lines.append(
            ",".join([repr(float(ti))] + [repr(float(nd.periodic(d[cols[j]])[i])) for j in JOINTS])
        )
    path = tmp_path / "clinical.csv"
    path.write_text("\n".join(lines) + "\n")
    from_file = GaitTrajectory.from_csv(
        path, units="deg", cycle_duration=gait.period, convention="clinical"
    )
    a = simulate_passive(PARAMS, gait=gait, duration=2.0, dt=0.005)
    b = simulate_passive(PARAMS, gait=from_file, duration=2.0, dt=0.005)
    for side in SIDES:
        np.testing.assert_allclose(a.joints(side, "q"), b.joints(side, "q"), atol=1e-9, rtol=0)
