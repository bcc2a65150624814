"""The 30-s two-leg passive run against a bare loop of raw Pinocchio calls doing the same work.

Run: pytest benchmarks/ --benchmark-only. The ratio lumped-run / bare-loop is the overhead of
prlle-pin's simulation loop; the paper's Simscape run took about 12 minutes (720 s).
"""

import warnings

import numpy as np
import pinocchio as pin
import pytest

from prlle_pin import build_urdf, parameter_set
from prlle_pin.gait import GaitTrajectory
from prlle_pin.simulate import simulate_passive

PAPER_RUN_S = 720.0

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    PARAMS = parameter_set("plle-sim")


def bare_loop(model, data, qd, vd, ad, n, dt):
    """RK4 with one RNEA (controller) and one ABA (plant) per stage, nothing else."""
    q = np.zeros(model.nq)
    v = np.zeros(model.nv)
    kp, kd = 25.0, 10.0

    def f(q, v, j):
        tau = pin.rnea(model, data, q, v, ad[j] + kd * (vd[j] - v) + kp * (qd[j] - q))
        return pin.aba(model, data, q, v, tau)

    for k in range(n):
        j = 2 * k
        a1 = f(q, v, j)
        q2, v2 = q + 0.5 * dt * v, v + 0.5 * dt * a1
        a2 = f(q2, v2, j + 1)
        q3, v3 = q + 0.5 * dt * v2, v + 0.5 * dt * a2
        a3 = f(q3, v3, j + 1)
        q4, v4 = q + dt * v3, v + dt * a3
        a4 = f(q4, v4, j + 2)
        q = q + dt / 6 * (v + 2 * v2 + 2 * v3 + v4)
        v = v + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    return q


@pytest.mark.benchmark(group="passive-30s-lumped")
def test_bare_pinocchio_loop(benchmark):
    model = pin.buildModelFromXML(build_urdf(PARAMS, "lumped"))
    data = model.createData()
    n, dt = 3000, 0.01
    grid = np.arange(2 * n + 1) * dt / 2
    gait = GaitTrajectory.paper()
    parts = [gait.desired(grid, side) for side in ("right", "left")]
    qd, vd, ad = (np.hstack([p[i] for p in parts]) for i in range(3))
    benchmark(bare_loop, model, data, qd, vd, ad, n, dt)


@pytest.mark.benchmark(group="passive-30s-lumped")
def test_prlle_lumped_run(benchmark):
    result = benchmark(simulate_passive, PARAMS, duration=30.0, dt=0.01)
    mean = benchmark.stats.stats.mean
    print(f"\n30-s passive run: {mean:.3f} s; speed-up over the paper's ~12-min run: {PAPER_RUN_S / mean:.0f}x")
    assert len(result.t) == 3001
