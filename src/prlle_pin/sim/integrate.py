"""Fixed-step RK4 (Simulink's ode4) for q̈ = f(q, q̇, s, t) with extra first-order states s."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from tqdm import tqdm

#: A joint speed above this [rad/s] is taken as divergence.
MAX_SPEED = 1e3

Derivative = Callable[[np.ndarray, np.ndarray, np.ndarray | None, int], tuple]


def rk4(
    f: Derivative,
    q: np.ndarray,
    v: np.ndarray,
    s: np.ndarray | None,
    n: int,
    dt: float,
    log: Callable[..., None],
    diverged: Callable[[float, np.ndarray], None],
    *,
    progress: bool = False,
    desc: str = "simulate",
) -> None:
    """Integrate ``n`` steps of ``dt`` [s]; the stage-1 outputs of each step are logged.

    Args:
        f: ``f(q, v, s, j) → (q̈, ṡ, outputs)`` at half-step grid index ``j`` (t = j dt / 2);
            ṡ is None when s is.
        q: Initial positions [rad].
        v: Initial velocities [rad/s].
        s: Initial extra states (actuators), or None.
        n: Number of steps; rows 0…n are logged.
        dt: Step [s].
        log: ``log(k, q, v, s, q̈, outputs)`` for row k (time k dt).
        diverged: Called with (time [s], |v|) when a speed exceeds `MAX_SPEED` or is NaN;
            expected to raise.
        progress: Show a progress bar.
        desc: Its label.
    """
    h = dt
    for k in tqdm(range(n + 1), disable=not progress, desc=desc, unit="step", mininterval=0.25):
        j = 2 * k
        a1, s1, out = f(q, v, s, j)
        log(k, q, v, s, a1, out)
        if k == n:
            break
        q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
        a2, s2, _ = f(q2, v2, None if s is None else s + 0.5 * h * s1, j + 1)
        q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
        a3, s3, _ = f(q3, v3, None if s is None else s + 0.5 * h * s2, j + 1)
        q4, v4 = q + h * v3, v + h * a3
        a4, s4, _ = f(q4, v4, None if s is None else s + h * s3, j + 2)
        q = q + (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4)
        v = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        if s is not None:
            s = s + (h / 6.0) * (s1 + 2.0 * s2 + 2.0 * s3 + s4)
        speed = np.abs(v)
        if not speed.max() < MAX_SPEED:  # also catches NaN
            diverged((k + 1) * h, speed)


def rk4_closed_loop(
    kp: np.ndarray,
    kd: np.ndarray,
    desired: tuple[np.ndarray, np.ndarray, np.ndarray],
    n: int,
    dt: float,
    diverged: Callable[[float, np.ndarray], None],
    *,
    progress: bool = False,
    desc: str = "simulate",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`rk4` of the computed-torque closed loop q̈ = q̈_d + K_d (q̇_d − q̇) + K_p (q_d − q) from rest.

    The motion of a plant driven by computed torque on its own model (`fastpath.use_closed_loop`).

    Args:
        kp: Proportional gains (nv,) [1/s²].
        kd: Derivative gains (nv,) [1/s].
        desired: q_d [rad], q̇_d [rad/s], q̈_d [rad/s²] on the half-step grid, each (2n+1, nv).
        n: Number of steps.
        dt: Step [s].
        diverged: As for `rk4`.
        progress: Show a progress bar.
        desc: Its label.

    Returns:
        q [rad], q̇ [rad/s] and the integrated q̈ [rad/s²] at rows 0…n, each (n+1, nv).
    """
    qd, vd, ad = desired
    nv = qd.shape[1]
    qs, vs, acc = (np.empty((n + 1, nv)) for _ in range(3))

    def commanded(q, v, _s, j):
        return ad[j] + kd * (vd[j] - v) + kp * (qd[j] - q), None, None

    def keep(k, q, v, _s, a, _out):
        qs[k], vs[k], acc[k] = q, v, a

    q0 = np.zeros(nv)
    rk4(commanded, q0, q0.copy(), None, n, dt, keep, diverged, progress=progress, desc=desc)
    return qs, vs, acc
