"""Physical properties of both implementations (DHChain and LumpedLeg), property-based."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from prlle_pin import LumpedLeg
from prlle_pin.model.dh import DHChain

from .conftest import params_for

SETS = ("paper", "plle-sim", "girl8", "boy10", "boy12")
CASES = [(name, side) for name in SETS for side in ("right", "left")]
KINDS = ("dh", "pinocchio")
N = 5

#: Energy test: RK4 step [s], duration [s], allowed drift relative to the energy scale.
DT, DURATION, ENERGY_RTOL = 1e-3, 2.0, 1e-6
#: Initial states of the energy test (a free chain started higher or faster whips its light
#: distal links so hard that RK4 at 1 ms no longer holds 1e-6: up to ~2e-5 from |q| ≤ 1.2 rad,
#: |q̇| ≤ 3 rad/s; that is integration error, the same for both implementations, ∝ dt⁴).
ENERGY_Q, ENERGY_V = 0.6, 0.5

SETTINGS = settings(max_examples=50, deadline=None, derandomize=True)


def vectors(bound: float, shape: int | tuple[int, ...] = N) -> st.SearchStrategy[np.ndarray]:
    return arrays(np.float64, shape, elements=st.floats(-bound, bound, allow_nan=False))


angles, velocities, torques = vectors(1.2), vectors(3.0), vectors(30.0)
cases = st.sampled_from(CASES)


params_of = params_for


@dataclass(frozen=True)
class Dynamics:
    """One implementation's dynamics as plain functions returning fresh arrays."""

    mass_matrix: Callable[[np.ndarray], np.ndarray]
    coriolis_matrix: Callable[[np.ndarray, np.ndarray], np.ndarray]
    gravity: Callable[[np.ndarray], np.ndarray]
    forward_dynamics: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    inverse_dynamics: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
    kinetic_energy: Callable[[np.ndarray, np.ndarray], float]
    potential_energy: Callable[[np.ndarray], float]
    energy_scale: float  # Σ m g × reach + (kinetic energy added per state) [J]


@cache
def chain_of(name: str, side: str) -> DHChain:
    return DHChain.for_leg(params_of(name), side)


@cache
def leg_of(name: str, side: str) -> LumpedLeg:
    return LumpedLeg(params_of(name), side)


def potential_scale(name: str, side: str) -> float:
    """Total mass × g × the chain's reach, the size of the potential energy's swing [J]."""
    chain = chain_of(name, side)
    reach = float(np.sum(np.abs(chain.a) + np.abs(chain.d)))
    return float(chain.masses.sum()) * params_of(name).gravity * reach


@cache
def dynamics_of(kind: str, name: str, side: str) -> Dynamics:
    scale = potential_scale(name, side)
    if kind == "dh":
        c = chain_of(name, side)
        return Dynamics(
            c.mass_matrix,
            c.coriolis_matrix,
            c.gravity,
            c.forward_dynamics,
            c.inverse_dynamics,
            lambda q, v: float(c.kinetic_energy(q, v)),
            lambda q: float(c.potential_energy(q)),
            scale,
        )
    leg = leg_of(name, side)
    model, data = leg.model, leg.data
    return Dynamics(
        lambda q: leg.mass_matrix(q).copy(),
        lambda q, v: leg.coriolis_matrix(q, v).copy(),
        lambda q: leg.gravity(q).copy(),
        lambda q, v, tau: leg.forward_dynamics(q, v, tau).copy(),
        lambda q, v, a: leg.inverse_dynamics(q, v, a).copy(),
        lambda q, v: float(pin.computeKineticEnergy(model, data, q, v)),
        lambda q: float(pin.computePotentialEnergy(model, data, q)),
        scale,
    )


@pytest.mark.parametrize("kind", KINDS)
@SETTINGS
@given(case=cases, q=angles)
def test_mass_matrix_symmetric_positive_definite(kind: str, case: tuple[str, str], q) -> None:
    """M(q) is symmetric to 1e-14 relative and positive definite."""
    mass = dynamics_of(kind, *case).mass_matrix(q)
    scale = np.max(np.abs(mass))
    assert np.max(np.abs(mass - mass.T)) <= 1e-14 * scale
    eigenvalues = np.linalg.eigvalsh(0.5 * (mass + mass.T))
    assert eigenvalues[0] > 1e-10 * scale
    np.linalg.cholesky(mass)


@pytest.mark.parametrize("kind", KINDS)
@SETTINGS
@given(case=cases, q=angles, v=velocities)
def test_mdot_minus_two_c_is_skew(kind: str, case: tuple[str, str], q, v) -> None:
    """Ṁ − 2C is skew-symmetric, Ṁ from a central difference of M along q̇ (1e-7 relative)."""
    dyn = dynamics_of(kind, *case)
    speed = max(float(np.max(np.abs(v))), 1e-300)
    h = 1e-5 / speed  # a step of 1e-5 rad along q̇, whatever its size
    mass = dyn.mass_matrix(q)
    mdot = (dyn.mass_matrix(q + h * v) - dyn.mass_matrix(q - h * v)) / (2.0 * h)
    coriolis = dyn.coriolis_matrix(q, v)
    n = mdot - 2.0 * coriolis
    # Ṁ's natural size is |q̇| |M| per radian; the difference quotient is good to ~1e-10 of it
    scale = max(np.max(np.abs(mdot)), np.max(np.abs(coriolis)), speed * np.max(np.abs(mass)))
    assert np.max(np.abs(n + n.T)) <= 1e-7 * scale
    # Ṁ = C + Cᵀ is the same statement for a symmetric M
    assert np.max(np.abs(mdot - coriolis - coriolis.T)) <= 1e-7 * scale


@SETTINGS
@given(case=cases, q=angles, v=velocities)
def test_exact_mdot_minus_two_c_is_skew(case: tuple[str, str], q, v) -> None:
    """With DHChain's exact Ṁ = Σ ∂M/∂qᵢ q̇ᵢ, Ṁ − 2C is skew-symmetric to 1e-13 relative."""
    chain = chain_of(*case)
    mdot = np.einsum("ijk,i->jk", chain.mass_matrix_derivatives(q), v)
    coriolis = chain.coriolis_matrix(q, v)
    n = mdot - 2.0 * coriolis
    # relative to the terms that cancel: Ṁ may vanish (q = 0, v along z₀) while C does not
    scale = max(np.max(np.abs(mdot)), np.max(np.abs(coriolis)), 1e-12)
    assert np.max(np.abs(n + n.T)) <= 1e-13 * scale


@pytest.mark.parametrize("kind", KINDS)
@SETTINGS
@given(case=cases, q=angles, v=velocities, tau=torques)
def test_inverse_of_forward_dynamics_is_identity(kind: str, case: tuple[str, str], q, v, tau):
    """inverse_dynamics(q, q̇, forward_dynamics(q, q̇, τ)) returns τ to 1e-9 relative."""
    dyn = dynamics_of(kind, *case)
    acc = dyn.forward_dynamics(q, v, tau)
    back = dyn.inverse_dynamics(q, v, acc)
    scale = max(np.max(np.abs(tau)), np.max(np.abs(dyn.inverse_dynamics(q, v, 0.0 * q))), 1.0)
    assert np.max(np.abs(back - tau)) <= 1e-9 * scale


@pytest.mark.parametrize("kind", KINDS)
@SETTINGS
@given(case=cases, q=angles)
def test_gravity_is_gradient_of_potential(kind: str, case: tuple[str, str], q) -> None:
    """G(q) equals the central-difference gradient of the potential energy (1e-7 relative)."""
    dyn = dynamics_of(kind, *case)
    h = 1e-6
    grad = np.array(
        [
            (dyn.potential_energy(q + h * e) - dyn.potential_energy(q - h * e)) / (2 * h)
            for e in np.eye(N)
        ]
    )
    gravity = dyn.gravity(q)
    assert np.max(np.abs(grad - gravity)) <= 1e-7 * max(np.max(np.abs(gravity)), 1e-9)


@SETTINGS
@given(case=cases, q=angles, v=velocities)
def test_energies_agree_up_to_potential_reference(case: tuple[str, str], q, v) -> None:
    """Both kinetic energies agree, and both potentials differ by the same constant at every q."""
    dh, pinocchio = dynamics_of("dh", *case), dynamics_of("pinocchio", *case)
    kinetic = dh.kinetic_energy(q, v)
    assert abs(kinetic - pinocchio.kinetic_energy(q, v)) <= 1e-12 * max(kinetic, 1e-9)
    zero = np.zeros(N)
    offset = pinocchio.potential_energy(zero) - dh.potential_energy(zero)
    difference = pinocchio.potential_energy(q) - dh.potential_energy(q)
    assert abs(difference - offset) <= 1e-12 * dh.energy_scale


def rk4(
    acceleration: Callable[[np.ndarray, np.ndarray], np.ndarray],
    q: np.ndarray,
    v: np.ndarray,
    dt: float,
    steps: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Classical fourth-order Runge–Kutta on (q, q̇); works on single states and batches."""
    for _ in range(steps):
        a1 = acceleration(q, v)
        v2 = v + 0.5 * dt * a1
        a2 = acceleration(q + 0.5 * dt * v, v2)
        v3 = v + 0.5 * dt * a2
        a3 = acceleration(q + 0.5 * dt * v2, v3)
        v4 = v + dt * a3
        a4 = acceleration(q + dt * v3, v4)
        q = q + dt / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
        v = v + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q, v


def relative_energy_drift(kind: str, case: tuple[str, str], q0, v0) -> float:
    dyn = dynamics_of(kind, *case)
    zero = np.zeros(N)
    q1, v1 = rk4(lambda q, v: dyn.forward_dynamics(q, v, zero), q0, v0, DT, round(DURATION / DT))
    e0 = dyn.kinetic_energy(q0, v0) + dyn.potential_energy(q0)
    e1 = dyn.kinetic_energy(q1, v1) + dyn.potential_energy(q1)
    return abs(e1 - e0) / (dyn.energy_scale + dyn.kinetic_energy(q0, v0))


@settings(max_examples=20, deadline=None, derandomize=True)
@given(case=cases, q0=vectors(ENERGY_Q), v0=vectors(ENERGY_V))
def test_energy_conserved_pinocchio(case: tuple[str, str], q0, v0) -> None:
    """Unforced, undamped, LumpedLeg's total energy drifts < 1e-6 over 2 s of RK4 at 1 ms."""
    assert relative_energy_drift("pinocchio", case, q0, v0) < ENERGY_RTOL


@pytest.mark.slow
@settings(max_examples=3, deadline=None, derandomize=True)
@given(case=cases, q0=vectors(ENERGY_Q, (3, N)), v0=vectors(ENERGY_V, (3, N)))
def test_energy_conserved_dh(case: tuple[str, str], q0, v0) -> None:
    """Unforced, undamped, DHChain's total energy drifts < 1e-6 over 2 s of RK4 at 1 ms."""
    chain = chain_of(*case)
    scale = potential_scale(*case)
    zero = np.zeros_like(q0)  # three states integrated as one batch
    q1, v1 = rk4(lambda q, v: chain.forward_dynamics(q, v, zero), q0, v0, DT, round(DURATION / DT))
    e0 = chain.kinetic_energy(q0, v0) + chain.potential_energy(q0)
    e1 = chain.kinetic_energy(q1, v1) + chain.potential_energy(q1)
    drift = np.abs(e1 - e0) / (scale + chain.kinetic_energy(q0, v0))
    assert np.all(drift < ENERGY_RTOL)
