"""A step for stiff cuffs: generalized-α (Chung & Hulbert 1993) with a Newton solve per step.

The cuffs' modes are far faster than the gait (a 0.2 kg foot on a 2·10⁵ N/m sole: ≈ 10³ rad/s;
a near-massless device: unbounded), so an explicit RK4 step would be set by the stiffest cuff.
This scheme is implicit and second-order accurate; modes far above 1/h are damped towards their
quasi-static equilibrium (spectral radius ``rho_inf`` at infinite frequency), so the step is set
by the gait and the controllers, not by the cuffs. The form is Arnold & Brüls's (2007, Multibody
Syst. Dyn. 18:185): the dynamics hold exactly at each step's end,

    q₁ = q + h q̇ + h²((½ − β) a + β a₁),   q̇₁ = q̇ + h((1 − γ) a + γ a₁),
    (1 − α_m) a₁ + α_m a = (1 − α_f) q̈₁ + α_f q̈,   q̈₁ = f(q₁, q̇₁)

(a the auxiliary acceleration). A simplified Newton iteration solves for q̈₁ and the extra
first-order states s₁ (the torque PIDs, trapezoidal rule) together, with the matrix of
`_newton_matrix`: M + γ′h D + β′h² K, D and K the cuffs' damping and stiffness in joint space
(`CompliantCoupledPlant.joint_stiffness`) plus the run's own feedback (the controllers, the
passive joints, the drives: `linearize.LoopLinearization`), built at the predicted end of the
step and kept over a few steps. The run's torques enter through f in full at every iterate, so
the matrix only sets how fast Newton converges, not what it converges to; the iteration stops on
the generalised force left unbalanced (`FORCE_TOLERANCE`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from tqdm import tqdm

from . import implicit_kernels as kernels
from .integrate import MAX_SPEED
from .linearize import Linear

#: Spectral radius at infinite frequency: how much of a mode far above 1/h survives a step.
RHO_INF = 0.5
#: Newton stops when the generalised force an iterate leaves unbalanced is below this, and
#: the drives' update changes their torque by less [N·m].
FORCE_TOLERANCE = 3e-3
#: The Newton matrix is rebuilt every this many steps ...
REFRESH_STEPS = 6
#: ... and after a step that needed more iterations than this.
SLOW_ITERATIONS = 2
#: Sub-steps of the first step (from rest, before the cuffs carry anything).
STARTUP_SUBSTEPS = 10
#: A step whose iteration shrinks the unbalanced force by less than this factor rebuilds the
#: matrix before its next iteration.
SLOW_CONTRACTION = 0.3
#: At most this many Newton iterations per step.
MAX_ITERATIONS = 12


def coefficients(rho_inf: float = RHO_INF) -> tuple[float, float, float, float]:
    """α_m, α_f, γ, β of generalized-α for ``rho_inf`` in [0, 1] (second order, optimal)."""
    alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    alpha_f = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 - alpha_m + alpha_f
    beta = 0.25 * (1.0 - alpha_m + alpha_f) ** 2
    return alpha_m, alpha_f, gamma, beta


class StepStats:
    """Newton iterations of a run: total, worst step, steps that did not converge."""

    def __init__(self) -> None:
        self.iterations = 0
        self.worst = 0
        self.unconverged = 0
        self.steps = 0
        self.unbalanced = 0.0  # the largest force an unconverged step left [N·m]
        self.predictor = 1  # which guess starts the next step (`_advance`; 1: the reference's)

    def describe(self) -> dict:
        """Plain data for a run's metadata."""
        mean = self.iterations / self.steps if self.steps else 0.0
        return {
            "method": "generalized-alpha",
            "rho_inf": RHO_INF,
            "mean_newton_iterations": round(mean, 3),
            "max_newton_iterations": self.worst,
            "unconverged_steps": self.unconverged,
            "steps": self.steps,
            "max_unbalanced_nm": self.unbalanced,
        }


def _drive_jacobian(f, q, v, s, sdot) -> np.ndarray | None:
    """∂ṡ/∂s of the drives' states (constant: the torque loops are linear in their state)."""
    if s is None:
        return None
    jac = np.empty((len(s), len(s)))
    eps = 1e-6
    for i in range(len(s)):
        step = np.zeros(len(s))
        step[i] = eps
        jac[:, i] = (f(q, v, s + step, 0)[1] - sdot) / eps
    return jac


def _newton_matrix(lin: Linear, h: float, scheme) -> np.ndarray:
    """The inverse of the Newton matrix of one step of ``h`` [s] (`_advance`'s unknowns).

    Unknowns (q̈₁, s₁); residuals r_a = f_a − q̈₁ (scaled by M) and r_s = s₁ − s − ½h(ṡ + ṡ₁):

        [ M + γ′h D + β′h² K                  −∂τ/∂s       ] [δq̈]   [ M r_a ]
        [ −½h (β′h² ∂ṡ/∂q + γ′h ∂ṡ/∂q̇)   I − ½h ∂ṡ/∂s ] [δs ] = [ −r_s  ]

    with β′ = β ∂a₁/∂q̈₁ and γ′ = γ ∂a₁/∂q̈₁ (∂q₁/∂q̈₁ and ∂q̇₁/∂q̈₁).
    """
    alpha_m, alpha_f, gamma, beta = scheme
    ratio = (1.0 - alpha_f) / (1.0 - alpha_m)  # ∂a₁/∂q̈₁
    dq, dv = beta * h * h * ratio, gamma * h * ratio
    if lin.drive_state is None:
        nv = len(lin.mass)
        drives = np.zeros((nv, 0)), np.zeros((0, nv)), np.zeros((0, nv)), np.zeros((0, 0))
    else:
        drives = lin.drive_input, lin.drive_q, lin.drive_v, lin.drive_state
    return kernels.newton_inverse(lin.mass, lin.damping, lin.stiffness, dq, dv, h, *drives)


class _Matrix:
    """The Newton matrix's inverse and M, kept over a few steps (`REFRESH_STEPS`).

    Rebuilt sooner when the plant's springs change (a foot lifting off or landing on its sole:
    the plant's ``linearised_at`` against its ``contact_state``), or after a slow step.
    """

    def __init__(self, linear: Callable, scheme, plant=None) -> None:
        self.linear, self.scheme, self.plant = linear, scheme, plant
        self.packed = np.array(scheme)  # for the compiled arithmetic
        self.h = None
        self.age = 0
        self.inverse = self.mass = self.weight = None

    def at(self, q: np.ndarray, h: float) -> tuple:
        """The inverse, M and the drives' weights for a step of ``h`` [s] ending near ``q``."""
        if h != self.h or self.age >= REFRESH_STEPS:
            return self.rebuild(q, h)
        self.age += 1
        return self.inverse, self.mass, self.weight

    def rebuild(self, q: np.ndarray, h: float) -> tuple:
        """The matrix built at ``q`` [rad] for a step of ``h`` [s]."""
        lin = self.linear(q)
        self.inverse, self.mass = _newton_matrix(lin, h, self.scheme), lin.mass
        self.weight = lin.drive_weight
        if self.weight is None and lin.drive_state is not None:
            self.weight = np.ones(len(lin.drive_state))
        self.h, self.age = h, 1
        return self.inverse, self.mass, self.weight

    def outdated(self) -> bool:
        """Whether the plant's springs changed since the matrix was built."""
        at = getattr(self.plant, "linearised_at", None)
        return at is not None and at != self.plant.contact_state()

    def stale(self) -> None:
        """Rebuild at the next step (Newton converged slowly on this one)."""
        self.age = REFRESH_STEPS


def _settled(unbalanced: float, previous: float) -> bool:
    """Whether the next iterate is within the tolerance, from this iteration's contraction.

    With θ = r_k / r_{k−1} the contraction the last iteration showed, the iterate after this
    correction leaves about θ r_k, and every later one θ/(1 − θ) r_k in all (Hairer & Wanner,
    Solving ODEs II, §IV.8, the stopping criterion of simplified Newton iterations): stop when
    that is below `FORCE_TOLERANCE`.
    """
    theta = unbalanced / previous
    return theta < 1.0 and theta / (1.0 - theta) * unbalanced <= FORCE_TOLERANCE


def _advance(f, matrix: _Matrix, state, h: float, j: int, scheme, stats: StepStats, shift=None):
    """One step of ``h`` [s] ending at grid index ``j``: the new state, its q̈ and outputs.

    q̈₁ and the drives' s₁ are solved together (one linear solve per iteration), from a
    predicted q̈₁ and s₁ = s + hṡ, until the generalised force the iterate leaves
    unbalanced, M (f(q̈₁) − q̈₁), and the drives' update (weighted into the torque it makes)
    are below `FORCE_TOLERANCE`. The prediction (`implicit_kernels.begin_step`): q̈
    extrapolated linearly, or q̈ plus ``shift`` (the reference acceleration's change over the
    step: the deviation from it held), whichever came nearer the last step's q̈₁
    (``stats.predictor``). The arithmetic around each evaluation is compiled
    (`implicit_kernels`).
    """
    alpha_m, alpha_f, gamma, beta = scheme
    q, v, s, sdot, aux, acc, slope, s_slope = state
    zero = np.zeros_like(acc)
    slope = zero if slope is None else slope
    has_shift = shift is not None
    which = stats.predictor if has_shift else 0
    shift = shift if has_shift else zero
    # a₁ = a₀ + c x, q₁ = q₀ + c_q x, q̇₁ = q̇₀ + c_v x for the iterate x of q̈₁
    c = (1.0 - alpha_f) / (1.0 - alpha_m)
    x, q0, v0, a0 = (np.empty_like(acc) for _ in range(4))
    kernels.begin_step(q, v, acc, aux, slope, shift, which, h, matrix.packed, x, q0, v0, a0)
    c_q, c_v = h * h * beta * c, h * gamma * c
    drives = None if s is None else _DriveStep(s, sdot, s_slope, h)
    used, q1, v1, acc1, out1, iteration = _iterate(
        f, matrix, (x, q0, v0, c_q, c_v), drives, h, j, stats
    )
    if iteration > SLOW_ITERATIONS:
        matrix.stale()
    stats.iterations += iteration
    stats.worst = max(stats.worst, iteration)
    stats.steps += 1
    # the logged outputs are the last evaluation's (its update is below the tolerance)
    aux1, slope1 = np.empty_like(acc), np.empty_like(acc)
    nearer = kernels.end_step(used, acc, a0, c, h, slope, shift, aux1, slope1)
    if has_shift:  # the next step starts from the guess that was nearer this one's q̈₁
        stats.predictor = nearer
    if drives is None:
        return (q1, v1, None, None, aux1, used, slope1, None), acc1, out1
    s_used, sdot1 = drives.used, drives.sdot1
    return (q1, v1, s_used, sdot1, aux1, used, slope1, (sdot1 - sdot) / h), acc1, out1


class _DriveStep:
    """The drives' states through one step's Newton iterations (trapezoidal rule)."""

    def __init__(self, s, sdot, s_slope, h: float) -> None:
        self.s1 = s + h * sdot  # s₁ predicted, with ṡ₁ extrapolated where known
        if s_slope is not None:
            self.s1 = self.s1 + 0.5 * h * h * s_slope
        self.known = s + 0.5 * h * sdot
        self.used = self.sdot1 = None


def _iterate(f, matrix: _Matrix, start, drives, h: float, j: int, stats: StepStats):
    """Newton's iterations of one step from ``start`` = (x, q₀, q̇₀, c_q, c_v).

    Returns:
        The accepted q̈₁, q₁, q̇₁, the last evaluation's q̈ and outputs, and the number of
        evaluations.
    """
    x, q0, v0, c_q, c_v = start
    x_next = np.empty_like(x)
    previous = np.inf  # the last iteration's unbalanced force [N·m]
    s1 = None if drives is None else drives.s1
    for iteration in range(1, MAX_ITERATIONS + 1):  # noqa: B007 (returned)
        q1, v1 = np.empty_like(q0), np.empty_like(v0)
        kernels.state(x, q0, v0, c_q, c_v, q1, v1)
        acc1, sdot1, out1 = f(q1, v1, s1, j)
        if iteration == 1:  # the matrix at the predicted end of the step, where the iterates are
            inverse, mass, weight = matrix.at(q1, h)
        if matrix.outdated():  # a foot lifted off or landed on its sole: the springs changed
            inverse, mass, weight = matrix.rebuild(q1, h)
        used = x
        if drives is None:
            unbalanced = kernels.correct(x, acc1, mass, inverse, x_next)
            done = unbalanced <= FORCE_TOLERANCE
        else:
            s_next = np.empty_like(s1)
            unbalanced, drive = kernels.correct_drives(
                x, acc1, s1, drives.known, sdot1, h, mass, inverse, weight, x_next, s_next
            )
            done = unbalanced <= FORCE_TOLERANCE and drive <= FORCE_TOLERANCE
            drives.used, drives.sdot1, s1 = s1, sdot1, s_next
        if not done and unbalanced > SLOW_CONTRACTION * previous:
            # the matrix has drifted from f's Jacobian (kept over steps that converged fast):
            # rebuilt here for the next iterations
            inverse, mass, weight = matrix.rebuild(q1, h)
        elif not done and drives is None and iteration > 1 and _settled(unbalanced, previous):
            # the correction just computed leaves less than the tolerance (Hairer & Wanner's
            # stop): taken without evaluating f there
            used = x_next
            q1, v1 = np.empty_like(q0), np.empty_like(v0)
            kernels.state(used, q0, v0, c_q, c_v, q1, v1)
            done = True
        previous = unbalanced
        x, x_next = x_next, np.empty_like(x_next)
        if done:
            break
    else:
        stats.unconverged += 1
        stats.unbalanced = max(stats.unbalanced, float(unbalanced))
    return used, q1, v1, acc1, out1, iteration


def _plant_linear(plant, drives):
    """`Linear` from the plant's cuffs alone, the drives uncoupled (no loop linearisation)."""

    def linear(q):
        lin = Linear(*plant.joint_stiffness(q))
        if drives is not None:
            nv, ns = len(q), len(drives)
            lin.drive_input, lin.drive_state = np.zeros((nv, ns)), drives
            lin.drive_q = lin.drive_v = np.zeros((ns, nv))
        return lin

    return linear


def generalized_alpha(
    f: Callable,
    plant,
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
    rho_inf: float = RHO_INF,
    linear: Callable | None = None,
    reference: Callable[[int], np.ndarray] | None = None,
) -> StepStats:
    """Integrate ``n`` steps of ``dt`` [s] with the same ``f`` and ``log`` as `integrate.rk4`.

    Args:
        f: ``f(q, v, s, j) → (q̈, ṡ, outputs)`` at half-step grid index ``j``.
        plant: The compliant plant (its ``joint_stiffness(q)`` gives M, K_q, D_q).
        q: Initial positions [rad].
        v: Initial velocities [rad/s].
        s: Initial extra states, or None.
        n: Number of steps; rows 0…n are logged (each with its own f outputs).
        dt: Step [s].
        log: ``log(k, q, v, s, q̈, outputs)``.
        diverged: Called with (time [s], |v|) on a runaway or NaN speed; expected to raise.
        progress: Show a progress bar.
        desc: Its label.
        rho_inf: Spectral radius at infinite frequency, in [0, 1].
        linear: ``linear(q)`` → `linearize.Linear`, f's derivatives for the Newton matrix;
            None: the plant's cuffs alone (``plant.joint_stiffness``).
        reference: ``reference(j)`` → the acceleration the controllers aim at, at half-step
            ``j`` [rad/s²] (the desired q̈ in the plant's order): a step's Newton start is the
            last q̈ moved by its change (the tracking error's acceleration held) or q̈
            extrapolated linearly, whichever predicted the last step better. None: the latter.

    Returns:
        The Newton iteration counts.
    """
    scheme = coefficients(rho_inf)
    stats = StepStats()
    acc, sdot, out = f(q, v, s, 0)
    if linear is None:
        linear = _plant_linear(plant, _drive_jacobian(f, q, v, s, sdot))
    matrix = _Matrix(linear, scheme, plant)
    state = (q, v, s, sdot, acc.copy(), acc, None, None)
    log(0, q, v, s, acc, out)
    for k in tqdm(range(1, n + 1), disable=not progress, desc=desc, unit="step", mininterval=0.25):
        if k == 1:  # the start from rest jolts the cuffs: sub-steps, the desired state of t = dt
            state = (*state[:4], np.zeros_like(acc), np.zeros_like(acc), None, None)
            for _ in range(STARTUP_SUBSTEPS):
                sub = dt / STARTUP_SUBSTEPS
                state, acc1, out = _advance(f, matrix, state, sub, 2, scheme, stats)
        else:
            shift = None if reference is None else reference(2 * k) - reference(2 * k - 2)
            state, acc1, out = _advance(f, matrix, state, dt, 2 * k, scheme, stats, shift)
        q, v, s = state[:3]
        log(k, q, v, s, acc1, out)
        speed = np.abs(v)
        if not speed.max() < MAX_SPEED:  # also catches NaN
            diverged(k * dt, speed)
    return stats
