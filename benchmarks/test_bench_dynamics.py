"""Per-call cost of M, C, G, bias, ABA and RNEA: LumpedLeg, DHChain and raw Pinocchio.

Run with ``pytest benchmarks/ --benchmark-only``. Each quantity is one benchmark group, so the
table shows LumpedLeg's overhead over the bare Pinocchio call it wraps, and the closed form's cost.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from functools import lru_cache

import numpy as np
import pinocchio as pin
import pytest

from prlle_pin import InertiaRepairWarning, LumpedLeg, parameter_set
from prlle_pin.model.dh import DHChain

IMPLEMENTATIONS = ("raw-pinocchio", "LumpedLeg", "DHChain")
QUANTITIES = ("M", "C", "G", "bias", "ABA", "RNEA")


@lru_cache(maxsize=1)
def models() -> tuple[LumpedLeg, DHChain]:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InertiaRepairWarning)
        params = parameter_set("plle-sim")
    return LumpedLeg(params, "right"), DHChain.for_leg(params, "right")


def state() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(2024)
    q, v, a = rng.uniform(-1.2, 1.2, 5), rng.uniform(-3, 3, 5), rng.uniform(-5, 5, 5)
    return q, v, a, rng.uniform(-20, 20, 5)


def call(implementation: str, quantity: str) -> Callable[[], np.ndarray]:
    leg, chain = models()
    q, v, a, tau = state()
    if implementation == "raw-pinocchio":
        model, data = leg.model, leg.data
        return {
            "M": lambda: pin.crba(model, data, q),
            "C": lambda: pin.computeCoriolisMatrix(model, data, q, v),
            "G": lambda: pin.computeGeneralizedGravity(model, data, q),
            "bias": lambda: pin.nonLinearEffects(model, data, q, v),
            "ABA": lambda: pin.aba(model, data, q, v, tau),
            "RNEA": lambda: pin.rnea(model, data, q, v, a),
        }[quantity]
    impl = leg if implementation == "LumpedLeg" else chain
    return {
        "M": lambda: impl.mass_matrix(q),
        "C": lambda: impl.coriolis_matrix(q, v),
        "G": lambda: impl.gravity(q),
        "bias": lambda: impl.bias(q, v),
        "ABA": lambda: impl.forward_dynamics(q, v, tau),
        "RNEA": lambda: impl.inverse_dynamics(q, v, a),
    }[quantity]


@pytest.mark.parametrize("implementation", IMPLEMENTATIONS)
@pytest.mark.parametrize("quantity", QUANTITIES)
def test_per_call(benchmark, quantity: str, implementation: str) -> None:
    benchmark.group = quantity
    benchmark.extra_info["implementation"] = implementation
    result = benchmark(call(implementation, quantity))
    assert np.all(np.isfinite(result))
