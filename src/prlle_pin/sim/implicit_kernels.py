"""The implicit step's per-iteration arithmetic in compiled calls (numba).

One generalized-α step (`sim.implicit`) is a few evaluations of the run's right-hand side and,
around each, a dozen vector operations on 20 to 26 numbers: the iterate's state, the
generalised force it leaves unbalanced, the Newton correction. Each numpy call costs about a
microsecond whatever its size, so these few lines took a fifth of a compliant run; here they
are two calls. The formulas are `implicit._advance`'s.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True)
def predict(q, v, acc, aux, h, scheme, q0, v0, a0):
    """The parts of q₁, q̇₁, a₁ that do not depend on the iterate x of q̈₁.

    With c = (1 − α_f)/(1 − α_m): a₁ = a₀ + c x, q₁ = q₀ + h²βc x, q̇₁ = q̇₀ + hγc x.

    Args:
        q: The step's start: positions [rad].
        v: Rates [rad/s].
        acc: q̈ [rad/s²].
        aux: The auxiliary acceleration a [rad/s²].
        h: The step [s].
        scheme: (α_m, α_f, γ, β).
        q0: Written: q₀ [rad].
        v0: Written: q̇₀ [rad/s].
        a0: Written: a₀ [rad/s²].
    """
    alpha_m, alpha_f, gamma, beta = scheme[0], scheme[1], scheme[2], scheme[3]
    for i in range(q.shape[0]):
        a0[i] = (alpha_f * acc[i] - alpha_m * aux[i]) / (1.0 - alpha_m)
        q0[i] = q[i] + h * v[i] + h * h * ((0.5 - beta) * aux[i] + beta * a0[i])
        v0[i] = v[i] + h * ((1.0 - gamma) * aux[i] + gamma * a0[i])


@nb.njit(cache=True)
def begin_step(q, v, acc, aux, slope, shift, which, h, scheme, x, q0, v0, a0):
    """A step's Newton start x and `predict`'s q₀, q̇₀, a₀.

    x = q̈ + h · slope (q̈ extrapolated linearly; ``which`` 0) or q̈ + shift (the reference
    acceleration's change over the step; ``which`` 1), into ``x``.
    """
    for i in range(x.shape[0]):
        x[i] = acc[i] + (shift[i] if which == 1 else h * slope[i])
    predict(q, v, acc, aux, h, scheme, q0, v0, a0)


@nb.njit(cache=True)
def end_step(used, acc, a0, c, h, slope, shift, aux1, slope1):
    """The next step's a₁ = a₀ + c q̈₁ and slope (q̈₁ − q̈)/h; which guess came nearer q̈₁.

    Returns:
        0 if q̈ + h · slope was at least as near q̈₁ as q̈ + shift, else 1.
    """
    near, far = 0.0, 0.0
    for i in range(used.shape[0]):
        aux1[i] = a0[i] + c * used[i]
        slope1[i] = (used[i] - acc[i]) / h
        near = max(near, abs(used[i] - acc[i] - h * slope[i]))
        far = max(far, abs(used[i] - acc[i] - shift[i]))
    return 0 if near <= far else 1


@nb.njit(cache=True)
def state(x, q0, v0, c_q, c_v, q1, v1):
    """q₁ = q₀ + c_q x and q̇₁ = q̇₀ + c_v x, written into ``q1`` and ``v1``."""
    for i in range(x.shape[0]):
        q1[i] = q0[i] + c_q * x[i]
        v1[i] = v0[i] + c_v * x[i]


@nb.njit(cache=True)
def correct(x, acc1, mass, inverse, x_next):
    """One simplified-Newton correction of q̈₁ without drive states.

    The residual r = M (f(x) − x) [N·m]; x_next = x + A⁻¹ r. Returns max |r|.
    """
    n = x.shape[0]
    gap = acc1 - x
    residual = mass @ gap
    worst = 0.0
    for i in range(n):
        worst = max(worst, abs(residual[i]))
    step = inverse @ residual
    for i in range(n):
        x_next[i] = x[i] + step[i]
    return worst


@nb.njit(cache=True)
def correct_drives(x, acc1, s1, s_known, sdot1, h, mass, inverse, weight, x_next, s_next):
    """`correct` with the drives' states solved alongside (trapezoidal rule).

    Residuals (M (f(x) − x), s_target − s₁) with s_target = s + ½h(ṡ + ṡ₁) = ``s_known`` +
    ½h ṡ₁; the correction (δq̈, δs) = A⁻¹ of them. Returns (max |r_a| [N·m],
    max |weight · δs| [N·m]).
    """
    n, ns = x.shape[0], s1.shape[0]
    s_target = np.empty(ns)
    for i in range(ns):
        s_target[i] = s_known[i] + 0.5 * h * sdot1[i]
    gap = acc1 - x
    rhs = np.empty(n + ns)
    rhs[:n] = mass @ gap
    worst = 0.0
    for i in range(n):
        worst = max(worst, abs(rhs[i]))
    for i in range(ns):
        rhs[n + i] = s_target[i] - s1[i]
    delta = inverse @ rhs
    drive = 0.0
    for i in range(n):
        x_next[i] = x[i] + delta[i]
    for i in range(ns):
        s_next[i] = s1[i] + delta[n + i]
        drive = max(drive, abs(weight[i] * delta[n + i]))
    return worst, drive


@nb.njit(cache=True)
def pid_torque(state, limit, out):
    """The torque loops' delivered torques, saturated (`actuator.ActuatorBank.torque`)."""
    for i in range(out.shape[0]):
        out[i] = min(max(state[i], -limit[i]), limit[i])


@nb.njit(cache=True)
def pid_derivative(state, tau_ref, gains, out):
    """`actuator.ActuatorBank.derivative` on per-actuator arrays.

    Args:
        state: (3n,) delivered torque [N·m], error integral [N·m·s], derivative filter [N·m].
        tau_ref: (n,) reference torques [N·m].
        gains: (6, n) rows kp, ki, kd, derivative cutoff [rad/s], torque limit [N·m], time
            constant [s].
        out: (3n,) written: the state's rate.
    """
    n = tau_ref.shape[0]
    for i in range(n):
        kp, ki, kd, cutoff = gains[0, i], gains[1, i], gains[2, i], gains[3, i]
        limit, tc = gains[4, i], gains[5, i]
        tau = state[i]
        error = tau_ref[i] - min(max(tau, -limit), limit)
        derivative = cutoff * (error - state[2 * n + i]) if kd != 0.0 else 0.0
        u = kp * error + ki * state[n + i] + kd * derivative
        saturated = abs(u) > limit
        u = min(max(u, -limit), limit)
        out[i] = (u - tau) / tc
        # conditional integration: no wind-up while saturated in the error's sense
        wind = saturated and np.sign(u) == np.sign(error)
        out[n + i] = 0.0 if wind else error
        out[2 * n + i] = derivative


@nb.njit(cache=True)
def loop_feedback(total, ex, cx, upper_e, upper_c, terms, gains, ref_q, ref_v):
    """Add the controllers' and passive joints' feedback to the cuffs' K_q and D_q.

    `linearize.LoopLinearization`'s blocks: ∂τ_ref/∂(q_e, q̇_e) = −(C M_e + diag(feed))
    (K_p, K_d) of the device's controller; τ_exo's own derivatives (the passive joints' springs
    and dampers, the motors' τ_ref unless a PID holds the torque); the child's −τ_exo and its
    computed torque's M_c (K_p, K_d).

    Args:
        total: (2, nv, nv) K_q and D_q of the plant, added to.
        ex: (n,) the device's joints in the plant's order.
        cx: (n,) the child's.
        upper_e: (n, n) the internal model's M at q_e, its upper triangle read (``crba``).
        upper_c: (n, n) the same at q_c.
        terms: (4, n) rows: the rotors' feed-forward (1 − C) N²J_m, the passive joints' spring
            [N·m/rad] and damper [N·m·s/rad], 1 at a motor whose torque follows τ_ref.
        gains: (5, n) rows: C, the device's K_p and K_d, the child's K_p and K_d.
        ref_q: (n, n) written: ∂τ_ref/∂q_e.
        ref_v: (n, n) written: ∂τ_ref/∂q̇_e.
    """
    n = ex.shape[0]
    for a in range(n):
        for b in range(n):
            lo, hi = min(a, b), max(a, b)
            scale = gains[0, a] * upper_e[lo, hi] + (terms[0, a] if a == b else 0.0)
            ref_q[a, b] = -scale * gains[1, b]
            ref_v[a, b] = -scale * gains[2, b]
    for a in range(n):
        follows = terms[3, a] != 0.0
        for b in range(n):
            if follows:
                exo_q, exo_v = ref_q[a, b], ref_v[a, b]
            elif a == b:
                exo_q, exo_v = -terms[1, a], -terms[2, a]
            else:
                exo_q, exo_v = 0.0, 0.0
            m_c = upper_c[min(a, b), max(a, b)]
            total[0, ex[a], ex[b]] -= exo_q
            total[0, cx[a], ex[b]] += exo_q
            total[0, cx[a], cx[b]] += m_c * gains[3, b]
            total[1, ex[a], ex[b]] -= exo_v
            total[1, cx[a], ex[b]] += exo_v
            total[1, cx[a], cx[b]] += m_c * gains[4, b]


@nb.njit(cache=True)
def newton_inverse(mass, damping, stiffness, dq, dv, h, drive_input, drive_q, drive_v, drive_state):
    """The inverse of `implicit._newton_matrix`'s matrix.

    No drive rows when ``drive_state`` is 0 × 0.
    """
    nv, ns = mass.shape[0], drive_state.shape[0]
    full = np.empty((nv + ns, nv + ns))
    for a in range(nv):
        for b in range(nv):
            full[a, b] = mass[a, b] + dv * damping[a, b] + dq * stiffness[a, b]
        for b in range(ns):
            full[a, nv + b] = -drive_input[a, b]
    for a in range(ns):
        for b in range(nv):
            full[nv + a, b] = -0.5 * h * (dq * drive_q[a, b] + dv * drive_v[a, b])
        for b in range(ns):
            full[nv + a, nv + b] = (1.0 if a == b else 0.0) - 0.5 * h * drive_state[a, b]
    return np.linalg.inv(full)
