"""The compiled kernels against what they replace: Pinocchio's kinematics and SO(3) algebra, and
the numpy formulas of the torque loops and the implicit step's Newton correction."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from prlle_pin.sim import cuff_kernel, implicit_kernels
from prlle_pin.sim.actuator import ActuatorBank, ActuatorModel, TorquePID
from prlle_pin.sim.compliant import CompliantCoupledPlant

from .conftest import params_for


@pytest.mark.parametrize("misalignment", [None, {"knee": 0.02, "hip_sagittal": 0.01}])
def test_the_kernel_kinematics_are_pinocchios(misalignment):
    """Every joint's world placement and local twist agree with ``forwardKinematics``."""
    plant = CompliantCoupledPlant(params_for("boy10"), misalignment=misalignment)
    model, data = plant.model, plant.data
    tables = cuff_kernel.KinematicTables(model, [])
    nj = model.njoints
    rot, pos, twist = np.empty((nj, 3, 3)), np.empty((nj, 3)), np.empty((nj, 6))
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, v = rng.uniform(-1.5, 1.5, model.nq), rng.uniform(-5.0, 5.0, model.nv)
        pin.forwardKinematics(model, data, q, v)
        cuff_kernel.kinematics(q, v, *tables.joints(), rot, pos, twist)
        for i in range(nj):
            np.testing.assert_allclose(rot[i], data.oMi[i].rotation, atol=1e-13)
            np.testing.assert_allclose(pos[i], data.oMi[i].translation, atol=1e-13)
            np.testing.assert_allclose(twist[i], data.v[i].vector, atol=1e-12)


def test_the_kernel_refuses_a_joint_it_does_not_know():
    model = pin.Model()
    model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "slider")
    with pytest.raises(ValueError, match="slider"):
        cuff_kernel.KinematicTables(model, [])


@pytest.mark.parametrize("angle", [0.0, 1e-6, 3e-4, 0.2, 1.5, 3.0, np.pi - 1e-3])
def test_the_kernel_log3_and_jlog3_are_pinocchios(angle):
    """log₃ and J_log₃ at small, ordinary and near-π angles, about a skew axis."""
    axis = np.array([0.3, -0.5, 0.81])
    axis /= np.linalg.norm(axis)
    r = pin.exp3(angle * axis)
    w, jac = np.empty(3), np.empty((3, 3))
    theta = cuff_kernel._log3(r, w)
    cuff_kernel._jlog3(theta, w, jac)
    assert theta == pytest.approx(angle, abs=1e-12)
    np.testing.assert_allclose(w, pin.log3(r), atol=1e-9 if angle > 3.0 else 1e-13)
    # Pinocchio's closed form cancels near 1e-4 rad (about 1e-10 there; the kernel's series
    # is exact), and both lose digits near π
    np.testing.assert_allclose(jac, pin.Jlog3(r), atol=1e-6 if angle > 3.0 else 1e-9)
    # the derivative itself: log₃(R exp₃(ε e_k)) − log₃(R) ≈ ε J_log₃ e_k
    if angle < 3.0:
        eps = 1e-7
        for k in range(3):
            step = np.zeros(3)
            step[k] = eps
            moved = np.empty(3)
            cuff_kernel._log3(r @ pin.exp3(step), moved)
            np.testing.assert_allclose((moved - w) / eps, jac[:, k], atol=1e-6)


def _numpy_pid(bank, state, tau_ref):
    """The torque loops' rate in numpy (the formulas the kernel replaced)."""
    g = bank.gains
    kp, ki, kd, cutoff, limit, tc = g
    n = bank.n
    tau, integral, filt = state[:n], state[n : 2 * n], state[2 * n :]
    error = tau_ref - np.clip(tau, -limit, limit)
    derivative = np.where(kd != 0.0, cutoff * (error - filt), 0.0)
    u = kp * error + ki * integral + kd * derivative
    saturated = np.abs(u) > limit
    u = np.clip(u, -limit, limit)
    integrate = ~(saturated & (np.sign(u) == np.sign(error)))
    return np.concatenate([(u - tau) / tc, np.where(integrate, error, 0.0), derivative])


@pytest.mark.parametrize("shared", [True, False])
def test_the_pid_kernel_gives_the_numpy_loops(shared):
    """Delivered torque and state rate, saturated and not, one model for all or one each."""
    act = ActuatorModel(time_constant=0.01, torque_limit=20.0)
    pid = TorquePID(kp=2.0, ki=50.0, kd=0.01, derivative_cutoff=150.0)
    if shared:
        bank = ActuatorBank(4, act, pid)
    else:
        acts = [
            ActuatorModel(time_constant=0.005 * (i + 1), torque_limit=10.0 + i) for i in range(4)
        ]
        pids = [TorquePID(kp=1.0 + i, ki=20.0, kd=0.0 if i % 2 else 0.02) for i in range(4)]
        bank = ActuatorBank(4, acts, pids)
    rng = np.random.default_rng(2)
    for scale in (1.0, 40.0):  # within the limits, and far past them
        state = scale * rng.standard_normal(12)
        ref = scale * rng.standard_normal(4)
        np.testing.assert_allclose(bank.derivative(state, ref), _numpy_pid(bank, state, ref))
        limit = bank.gains[4]
        np.testing.assert_allclose(bank.torque(state), np.clip(state[:4], -limit, limit))


def test_the_newton_kernels_give_the_numpy_correction():
    """``correct`` and ``correct_drives``: the residual, the step and the stop's two measures."""
    rng = np.random.default_rng(4)
    n, ns = 20, 6
    x, acc1 = rng.standard_normal(n), rng.standard_normal(n)
    mass = rng.standard_normal((n, n))
    inverse = rng.standard_normal((n + ns, n + ns))
    out = np.empty(n)
    worst = implicit_kernels.correct(x, acc1, mass, inverse[:n, :n].copy(), out)
    residual = mass @ (acc1 - x)
    assert worst == pytest.approx(np.abs(residual).max())
    np.testing.assert_allclose(out, x + inverse[:n, :n] @ residual)
    s1, weight = rng.standard_normal(ns), rng.random(ns)
    known, sdot1, h = rng.standard_normal(ns), rng.standard_normal(ns), 0.01
    target = known + 0.5 * h * sdot1  # s + ½h(ṡ + ṡ₁)
    s_out = np.empty(ns)
    worst, drive = implicit_kernels.correct_drives(
        x, acc1, s1, known, sdot1, h, mass, inverse, weight, out, s_out
    )
    delta = inverse @ np.concatenate([residual, target - s1])
    assert worst == pytest.approx(np.abs(residual).max())
    assert drive == pytest.approx(np.abs(weight * delta[n:]).max())
    np.testing.assert_allclose(out, x + delta[:n])
    np.testing.assert_allclose(s_out, s1 + delta[n:])


@pytest.mark.parametrize("tree", ["coupled", "lumped"])
def test_the_compiled_ground_load_is_pinocchios(tree):
    """The ground's Jᵀf on a plant's and a controller's model: kernel against frame Jacobians."""
    from prlle_pin.sim.gait import as_gait
    from prlle_pin.sim.plant import LumpedPlant
    from prlle_pin.sim.walking_loads import FootLoad, LoadGrid, WalkingLoads, ankle_ids

    params = params_for("boy10")
    gait = as_gait("normative:free", params)
    grid = LoadGrid(WalkingLoads(params, gait), 100, gait.period / 100)
    if tree == "coupled":
        model = CompliantCoupledPlant(params).model
        feet = FootLoad(model, ankle_ids(model, "exo"))
    else:
        model = LumpedPlant(params).model
        feet = FootLoad(model, ankle_ids(model, "lumped"))
    rng = np.random.default_rng(8)
    assert feet._tables is not None
    nv = feet.model.nv
    largest = 0.0
    for j in range(0, len(grid.gravity), 7):  # both feet loaded, one, and none
        q = rng.uniform(-0.8, 0.8, nv)
        expected = feet.pinocchio_generalized_at(q, grid, j)
        np.testing.assert_allclose(feet.generalized_at(q, grid, j), expected, atol=1e-10)
        largest = max(largest, np.abs(expected).max())
    assert largest > 50.0  # the stance load, in N·m


def test_the_compiled_walking_terms_give_the_python_run(monkeypatch):
    """Compliant runs through `loop_kernel` and through the Python terms agree in every logged
    column (walking, and the paper's gait with PIDs), and the moving-base RNEA is Pinocchio's
    rooted twin's."""
    from prlle_pin.sim import active_loop
    from prlle_pin.sim.active import simulate_active
    from prlle_pin.sim.gait import as_gait
    from prlle_pin.sim.pelvis_root import PelvisRoot, RootedDynamics
    from prlle_pin.sim.plant import LumpedPlant
    from prlle_pin.sim.tree_kernel import inertia_table, rnea_moving_base
    from prlle_pin.sim.walking_loads import WalkingLoads

    params = params_for("boy10")
    gait = as_gait("normative:free", params)
    model = LumpedPlant(params).model
    model.armature = np.linspace(0.01, 0.1, model.nv)
    rooted = RootedDynamics(model, PelvisRoot(WalkingLoads(params, gait), 50, gait.period / 50))
    twist, accel = rooted.base_motion()
    joints = cuff_kernel.KinematicTables(model, []).joints()
    rng = np.random.default_rng(1)
    out = np.empty(model.nv)
    for j in range(0, 101, 9):
        q, v, a = (rng.standard_normal(model.nv) for _ in range(3))
        rnea_moving_base(
            q, v, a, twist[j], accel[j], joints, inertia_table(model), model.armature, out
        )
        np.testing.assert_allclose(out, rooted.rnea(q, v, a, j), atol=1e-11)

    walking = {"gait": gait, "duration": 2 * gait.period, "braces": "compliant"}
    # the paper's gait with the torque PIDs and a misaligned knee: no walking loads
    paper = {"duration": 2.0, "braces": "compliant", "actuator": "pid", "misalignment": "knee=0.02"}
    for kwargs in (walking, paper):
        monkeypatch.setattr(active_loop, "COMPILED_TERMS", True)
        fast = simulate_active(params, 0.3, **kwargs)
        monkeypatch.setattr(active_loop, "COMPILED_TERMS", False)
        slow = simulate_active(params, 0.3, **kwargs)
        assert fast.series.keys() == slow.series.keys()
        for key, column in slow.series.items():
            scale = max(1.0, float(np.nanmax(np.abs(column))))
            # the stiff cuffs turn round-off in a force into 1e-9 of an acceleration
            np.testing.assert_allclose(fast.series[key], column, atol=1e-7 * scale, err_msg=key)


def test_the_newton_inverse_is_the_block_matrix_inverse():
    """`implicit_kernels.newton_inverse` against numpy's block matrix, with and without drives."""
    rng = np.random.default_rng(9)
    nv, ns, h, dq, dv = 20, 6, 0.01, 2e-5, 4e-3
    mass = np.eye(nv) + 0.1 * rng.standard_normal((nv, nv))
    damping, stiffness = rng.standard_normal((2, nv, nv))
    d_in, d_q, d_v, d_s = (
        rng.standard_normal(shape) for shape in [(nv, ns), (ns, nv), (ns, nv), (ns, ns)]
    )
    top = mass + dv * damping + dq * stiffness
    full = np.block([[top, -d_in], [-0.5 * h * (dq * d_q + dv * d_v), np.eye(ns) - 0.5 * h * d_s]])
    got = implicit_kernels.newton_inverse(mass, damping, stiffness, dq, dv, h, d_in, d_q, d_v, d_s)
    np.testing.assert_allclose(got, np.linalg.inv(full), atol=1e-10)
    empty = np.zeros((nv, 0)), np.zeros((0, nv)), np.zeros((0, nv)), np.zeros((0, 0))
    got = implicit_kernels.newton_inverse(mass, damping, stiffness, dq, dv, h, *empty)
    np.testing.assert_allclose(got, np.linalg.inv(top), atol=1e-10)


def _carried_motion_by_pinocchio(q, v, a, gravity, centre) -> tuple[np.ndarray, np.ndarray]:
    """`pelvis_root._carried_motion` by Pinocchio's forward kinematics, row by row (its check)."""
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelSphericalZYX(), pin.SE3(np.eye(3), centre), "r")
    model.appendBodyToJoint(jid, pin.Inertia.Zero(), pin.SE3.Identity())
    data = model.createData()
    shift = pin.SE3(np.eye(3), -centre)  # the carried frame in the joint's
    twist, accel = np.zeros((len(q), 6)), np.zeros((len(q), 6))
    for j in range(len(q)):
        pin.forwardKinematics(model, data, q[j], v[j], a[j])
        twist[j] = shift.actInv(data.v[1]).vector
        accel[j] = shift.actInv(data.a[1]).vector
        accel[j, :3] -= data.oMi[1].rotation.T @ gravity[j]
    return twist, accel


def test_the_carried_root_motion_is_pinocchios():
    """The pelvis root's Z–Y–X rates carried to the legs' base: closed form against Pinocchio."""
    from prlle_pin.sim.pelvis_root import _carried_motion

    rng = np.random.default_rng(0)
    q, v, a, g = (rng.standard_normal((50, 3)) for _ in range(4))
    centre = np.array([0.01, -0.02, 0.78])
    for ours, theirs in zip(
        _carried_motion(q, v, a, g, centre),
        _carried_motion_by_pinocchio(q, v, a, g, centre),
        strict=True,
    ):
        np.testing.assert_allclose(ours, theirs, atol=1e-13)


def test_a_step_begins_and_ends_as_the_formulas_say():
    """`begin_step`'s start and predictor, `end_step`'s a₁, slope and nearer guess."""
    from prlle_pin.sim.implicit import coefficients

    rng = np.random.default_rng(6)
    q, v, acc, aux, slope, shift = (rng.standard_normal(20) for _ in range(6))
    h, scheme = 0.01, np.array(coefficients(0.5))
    am, af, gamma, beta = scheme
    for which in (0, 1):
        x, q0, v0, a0 = (np.empty(20) for _ in range(4))
        implicit_kernels.begin_step(q, v, acc, aux, slope, shift, which, h, scheme, x, q0, v0, a0)
        np.testing.assert_allclose(x, acc + (shift if which else h * slope))
        np.testing.assert_allclose(a0, (af * acc - am * aux) / (1 - am))
        np.testing.assert_allclose(q0, q + h * v + h * h * ((0.5 - beta) * aux + beta * a0))
        np.testing.assert_allclose(v0, v + h * ((1 - gamma) * aux + gamma * a0))
    c = (1 - af) / (1 - am)
    for target, nearer in ((acc + h * slope, 0), (acc + shift, 1)):
        used = target + 1e-9
        aux1, slope1 = np.empty(20), np.empty(20)
        got = implicit_kernels.end_step(used, acc, a0, c, h, slope, shift, aux1, slope1)
        assert got == nearer
        np.testing.assert_allclose(aux1, a0 + c * used)
        np.testing.assert_allclose(slope1, (used - acc) / h)
