"""DHChain (closed-form Eqs. 1-10, pure numpy) against LumpedLeg (Pinocchio) on every set."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import pytest

from prlle_pin import LumpedLeg
from prlle_pin.model.dh import DHChain, foot_position_closed_form

from .conftest import params_for

SETS = ("paper", "plle-sim", "girl8", "boy10", "boy12")
SIDES = ("right", "left")
CASES = [(name, side) for name in SETS for side in SIDES]
N_STATES = 1000
RTOL = 1e-10


params_of = params_for


@dataclass(frozen=True)
class Case:
    """Random states and the quantities of both implementations at them (batch first)."""

    chain: DHChain
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    reference: dict[str, np.ndarray]
    closed: dict[str, np.ndarray]


@cache
def case_of(name: str, side: str) -> Case:
    params = params_of(name)
    leg = LumpedLeg(params, side)
    chain = DHChain.for_leg(params, side)
    seed = 1000 * SETS.index(name) + SIDES.index(side)
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.2, 1.2, (N_STATES, 5))
    v = rng.uniform(-3.0, 3.0, (N_STATES, 5))
    a = rng.uniform(-5.0, 5.0, (N_STATES, 5))
    ref: dict[str, list[np.ndarray]] = {
        k: [] for k in ("M", "C", "G", "bias", "tau", "acc", "foot")
    }
    for qi, vi, ai in zip(q, v, a, strict=True):
        ref["M"].append(leg.mass_matrix(qi).copy())
        ref["C"].append(leg.coriolis_matrix(qi, vi).copy())
        ref["G"].append(leg.gravity(qi).copy())
        ref["bias"].append(leg.bias(qi, vi).copy())
        tau = leg.inverse_dynamics(qi, vi, ai).copy()
        ref["tau"].append(tau)
        ref["acc"].append(leg.forward_dynamics(qi, vi, tau).copy())
        ref["foot"].append(np.array(leg.foot_position(qi), dtype=float))
    reference = {k: np.array(x) for k, x in ref.items()}
    closed = {
        "M": chain.mass_matrix(q),
        "C": chain.coriolis_matrix(q, v),
        "G": chain.gravity(q),
        "bias": chain.bias(q, v),
        "tau": chain.inverse_dynamics(q, v, a),
        # forward dynamics at the reference torques, so that both should return a
        "acc": chain.forward_dynamics(q, v, reference["tau"]),
        "foot": chain.foot_position(q),
    }
    return Case(chain, q, v, a, reference, closed)


def relative_errors(value: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Per state: max |value − reference| over max |reference|."""
    axes = tuple(range(1, reference.ndim))
    return np.max(np.abs(value - reference), axis=axes) / np.max(np.abs(reference), axis=axes)


def max_relative_error(name: str, side: str, quantity: str) -> float:
    case = case_of(name, side)
    return float(np.max(relative_errors(case.closed[quantity], case.reference[quantity])))


@pytest.mark.parametrize(("name", "side"), CASES)
def test_mass_matrix_matches_pinocchio(name: str, side: str) -> None:
    """The closed-form M(q) equals Pinocchio's CRBA to 1e-10 relative at 1000 random states."""
    assert max_relative_error(name, side, "M") <= RTOL


@pytest.mark.parametrize(("name", "side"), CASES)
def test_coriolis_matrix_matches_pinocchio(name: str, side: str) -> None:
    """The Christoffel C(q, q̇) from analytic ∂M/∂q equals Pinocchio's to 1e-10 relative."""
    assert max_relative_error(name, side, "C") <= RTOL


@pytest.mark.parametrize(("name", "side"), CASES)
def test_gravity_matches_pinocchio(name: str, side: str) -> None:
    """G(q) = −Σ m Jvᵀ g⃗ equals Pinocchio's generalized gravity to 1e-10 relative."""
    assert max_relative_error(name, side, "G") <= RTOL


@pytest.mark.parametrize(("name", "side"), CASES)
def test_bias_matches_pinocchio(name: str, side: str) -> None:
    """C q̇ + G equals Pinocchio's nonLinearEffects to 1e-10 relative."""
    assert max_relative_error(name, side, "bias") <= RTOL


@pytest.mark.parametrize(("name", "side"), CASES)
def test_inverse_dynamics_matches_rnea(name: str, side: str) -> None:
    """M q̈ + C q̇ + G equals Pinocchio's RNEA to 1e-10 relative."""
    assert max_relative_error(name, side, "tau") <= RTOL


@pytest.mark.parametrize(("name", "side"), CASES)
def test_forward_dynamics_matches_aba(name: str, side: str) -> None:
    """M⁻¹(τ − C q̇ − G) equals Pinocchio's ABA to 1e-10 relative at the RNEA torques."""
    assert max_relative_error(name, side, "acc") <= RTOL


@pytest.mark.parametrize(("name", "side"), CASES)
def test_forward_dynamics_recovers_acceleration(name: str, side: str) -> None:
    """Forward dynamics at τ = RNEA(q, q̇, q̈) gives back q̈ to 1e-10 relative."""
    case = case_of(name, side)
    assert np.max(relative_errors(case.closed["acc"], case.a)) <= RTOL


@pytest.mark.parametrize(("name", "side"), CASES)
def test_foot_position_matches_pinocchio(name: str, side: str) -> None:
    """The origin of D–H frame 5 equals LumpedLeg's foot point to 1e-10 relative."""
    assert max_relative_error(name, side, "foot") <= RTOL


@pytest.mark.parametrize(("name", "side"), CASES)
def test_closed_form_foot_equals_transforms(name: str, side: str) -> None:
    """Eqs. (3)–(5), Eq. (4)'s sign corrected, equal the translation of T₀⁵ to 1e-12 m."""
    case = case_of(name, side)
    lengths = params_of(name).leg(side).lengths
    closed = foot_position_closed_form(case.q, lengths, side)
    product = case.chain.transforms(case.q)[-1][..., :3, 3]
    assert np.max(np.abs(closed - product)) <= 1e-12


@pytest.mark.parametrize("name", SETS)
def test_right_foot_hangs_below_hip_at_zero(name: str) -> None:
    """At q = 0 the right foot is at Py = −(a3 + a4), where the printed Eq. (4) gives +(a3 + a4)."""
    a1, a2, a3, a4, a5 = params_of(name).leg("right").lengths
    chain = case_of(name, "right").chain
    foot = chain.foot_position(np.zeros(5))
    np.testing.assert_allclose(foot, [a1, -(a3 + a4), -(a2 + a5)], rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        foot_position_closed_form(np.zeros(5), (a1, a2, a3, a4, a5), "right"), foot, atol=1e-12
    )
    # the printed Eq. (4), Py = a1S1 + C1U − S1S2W, at q = 0: U = a3 + a4
    printed_py = a3 + a4
    assert printed_py > 0.0 > foot[1]


@pytest.mark.parametrize("name", SETS)
def test_left_foot_mirrors_right_at_zero(name: str) -> None:
    """At q = 0 the left foot is the right one mirrored in x: (−a1, −(a3 + a4), −(a2 + a5))."""
    a1, a2, a3, a4, a5 = params_of(name).leg("left").lengths
    foot = case_of(name, "left").chain.foot_position(np.zeros(5))
    np.testing.assert_allclose(foot, [-a1, -(a3 + a4), -(a2 + a5)], rtol=0, atol=1e-12)


@pytest.mark.parametrize(("name", "side"), [("plle-sim", "right"), ("paper", "left")])
def test_mass_matrix_derivatives_match_finite_differences(name: str, side: str) -> None:
    """The analytic ∂M/∂qᵢ equal central finite differences of M to 1e-7 relative."""
    case = case_of(name, side)
    chain, h = case.chain, 1e-5
    for q in case.q[:20]:
        exact = chain.mass_matrix_derivatives(q)
        steps = q + h * np.eye(5)
        back = q - h * np.eye(5)
        numeric = (chain.mass_matrix(steps) - chain.mass_matrix(back)) / (2.0 * h)
        assert np.max(np.abs(exact - numeric)) <= 1e-7 * np.max(np.abs(exact))


@pytest.mark.parametrize(("name", "side"), [("plle-sim", "right"), ("boy10", "left")])
def test_batched_equals_single_evaluation(name: str, side: str) -> None:
    """A batch evaluation equals the state-by-state evaluation, bit for bit up to 1e-14."""
    case = case_of(name, side)
    chain = case.chain
    for i in range(0, N_STATES, 97):
        q, v, a = case.q[i], case.v[i], case.a[i]
        np.testing.assert_allclose(chain.mass_matrix(q), case.closed["M"][i], atol=1e-14)
        np.testing.assert_allclose(chain.coriolis_matrix(q, v), case.closed["C"][i], atol=1e-13)
        np.testing.assert_allclose(
            chain.inverse_dynamics(q, v, a), case.closed["tau"][i], atol=1e-12
        )


@pytest.mark.parametrize(("name", "side"), CASES)
def test_energy_function_consistency(name: str, side: str) -> None:
    """K = ½ q̇ᵀ M q̇ and G = ∂P/∂q (central differences of P, 1e-7 relative)."""
    case = case_of(name, side)
    chain, h = case.chain, 1e-6
    q, v = case.q[:50], case.v[:50]
    kinetic = chain.kinetic_energy(q, v)
    expected = 0.5 * np.einsum("bi,bij,bj->b", v, case.closed["M"][:50], v)
    np.testing.assert_allclose(kinetic, expected, rtol=1e-13)
    grad = np.stack(
        [
            (chain.potential_energy(q + h * e) - chain.potential_energy(q - h * e)) / (2.0 * h)
            for e in np.eye(5)
        ],
        axis=-1,
    )
    gravity = case.closed["G"][:50]
    assert np.max(np.abs(grad - gravity)) <= 1e-7 * np.max(np.abs(gravity))


@pytest.mark.parametrize(("name", "side"), [("plle-sim", "left"), ("girl8", "right")])
def test_com_jacobians_are_velocity_maps(name: str, side: str) -> None:
    """Jv q̇ and Jω q̇ equal the central-difference CoM velocity and Ṙ Rᵀ of every link (1e-8)."""
    case = case_of(name, side)
    chain, h = case.chain, 1e-6
    for q, v in zip(case.q[:10], case.v[:10], strict=True):
        jv, jw = chain.com_jacobians(q)
        ahead, behind, now = (chain.transforms(x) for x in (q + h * v, q - h * v, q))
        for k in range(5):
            com = [t[k][:3, :3] @ chain.coms[k] + t[k][:3, 3] for t in (ahead, behind)]
            velocity = (com[0] - com[1]) / (2.0 * h)
            rdot = (ahead[k][:3, :3] - behind[k][:3, :3]) / (2.0 * h)
            omega = rdot @ now[k][:3, :3].T
            spin = np.array([omega[2, 1], omega[0, 2], omega[1, 0]])
            assert np.max(np.abs(jv[k] @ v - velocity)) <= 1e-8
            assert np.max(np.abs(jw[k] @ v - spin)) <= 1e-8
