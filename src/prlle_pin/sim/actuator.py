"""Exoskeleton actuators: a first-order torque lag driven by a PID on the torque error (Fig. 3).

Each actuated joint has a brushless DC motor behind a harmonic drive. Its torque loop is modelled
as a first-order lag ``T τ̇ = u − τ`` from the driver command ``u`` to the joint torque ``τ``
(current loop, motor and torque sensing lumped into the time constant ``T``), saturated at the
joint-side torque limit. A PID on the error ``e = τ_ref − τ`` makes ``τ`` follow the reference.

Tuning (`TorquePID.imc`): internal-model (lambda) tuning of the first-order plant. The PI zero
cancels the lag's pole, ``K_p = T/λ``, ``K_i = 1/λ``, ``K_d = 0``, and the closed loop from
``τ_ref`` to ``τ`` is ``1/(λ s + 1)``: no overshoot, 10–90 % rise time ``λ ln 9`` (22 ms for the
default λ = 10 ms); `step_response` measures it. A derivative term (with a first-order filter)
is available for other plants; it adds nothing to a first-order one, so it is off by default.

The gear ratio and rotor inertia give the reflected inertia ``N² J_m`` that the motor adds to
its joint (Pinocchio's ``armature``); it is zero by default, as in the paper's model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from . import implicit_kernels as kernels


def _check(name: str, value: float, *, positive: bool = True, allow_inf: bool = False) -> None:
    ok = isinstance(value, int | float) and not math.isnan(value)
    ok = ok and (allow_inf or math.isfinite(value))
    ok = ok and (value > 0.0 if positive else value >= 0.0)
    if not ok:
        kind = "a positive" if positive else "a non-negative"
        raise ParameterError(name, value, f"{kind} number" + (" (or inf)" if allow_inf else ""))


@dataclass(frozen=True)
class ActuatorModel:
    """One joint's motor, gear and driver.

    Attributes:
        time_constant: Torque-loop lag T [s].
        gear_ratio: Harmonic-drive reduction N [-].
        rotor_inertia: Motor rotor inertia J_m, motor side [kg·m²].
        torque_limit: Peak joint-side torque [N·m] (inf: unlimited).
        speed_limit: Rated joint-side speed [rad/s], reported by the metrics, not enforced.
    """

    time_constant: float = 0.01
    gear_ratio: float = 100.0
    rotor_inertia: float = 0.0
    torque_limit: float = math.inf
    speed_limit: float = math.inf

    def __post_init__(self) -> None:
        _check("time_constant", self.time_constant)
        _check("gear_ratio", self.gear_ratio)
        _check("rotor_inertia", self.rotor_inertia, positive=False)
        _check("torque_limit", self.torque_limit, allow_inf=True)
        _check("speed_limit", self.speed_limit, allow_inf=True)

    @property
    def reflected_inertia(self) -> float:
        """N² J_m [kg·m²], the inertia the motor adds to its joint."""
        return self.gear_ratio**2 * self.rotor_inertia


class DriveLimits:
    """The saturating drives: each motor's torque clipped at what its drive gives at its speed.

    The limit at output speed q̇ is `ActuatorSpec.envelope` (peak): the gearbox's peak torque,
    the motor's peak torque times N η, the voltage line, and nothing beyond the speed limits.
    No lag: the delivered torque is the reference, clipped.

    Args:
        specs: One `ActuatorSpec` per motor, in the order of the motors' columns.
    """

    def __init__(self, specs: Sequence) -> None:
        self.specs = tuple(specs)

    def available(self, v: np.ndarray) -> np.ndarray:
        """The torque [N·m] each drive can give at speeds ``v`` [rad/s] (rows or one vector)."""
        v = np.asarray(v, dtype=float)
        out = np.empty_like(v)
        for k, spec in enumerate(self.specs):
            out[..., k] = spec.envelope(v[..., k], "peak")
        return out

    def clip(self, tau: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``tau`` [N·m] clipped at ± the torque available at ``v`` [rad/s]."""
        limit = self.available(v)
        return np.clip(tau, -limit, limit)


@dataclass(frozen=True)
class TorquePID:
    """PID on the torque error, u = K_p e + K_i ∫e + K_d ė (ė through a first-order filter).

    Attributes:
        kp: Proportional gain [-].
        ki: Integral gain [1/s].
        kd: Derivative gain [s].
        derivative_cutoff: Corner of the derivative filter [rad/s].
    """

    kp: float
    ki: float
    kd: float = 0.0
    derivative_cutoff: float = 200.0

    def __post_init__(self) -> None:
        _check("kp", self.kp, positive=False)
        _check("ki", self.ki, positive=False)
        _check("kd", self.kd, positive=False)
        _check("derivative_cutoff", self.derivative_cutoff)

    @classmethod
    def imc(cls, actuator: ActuatorModel, closed_loop_time_constant: float = 0.01) -> TorquePID:
        """Lambda tuning for the first-order lag: K_p = T/λ, K_i = 1/λ (closed loop 1/(λs+1)).

        Args:
            actuator: The actuator whose lag T is cancelled.
            closed_loop_time_constant: λ [s].
        """
        _check("closed_loop_time_constant", closed_loop_time_constant)
        lam = closed_loop_time_constant
        return cls(kp=actuator.time_constant / lam, ki=1.0 / lam)


class ActuatorBank:
    """``n`` actuators with their PIDs as one linear state (τ, ∫e, filtered e) per joint.

    Args:
        n: Number of actuators.
        actuator: The model shared by all of them, or one per actuator.
        pid: The torque controller shared by all of them, or one per actuator.
    """

    def __init__(
        self,
        n: int,
        actuator: ActuatorModel | Sequence[ActuatorModel],
        pid: TorquePID | Sequence[TorquePID],
    ) -> None:
        self.n = n
        actuators = [actuator] * n if isinstance(actuator, ActuatorModel) else list(actuator)
        pids = [pid] * n if isinstance(pid, TorquePID) else list(pid)
        if len(actuators) != n or len(pids) != n:
            raise ParameterError("actuators", len(actuators), f"{n} actuator models and PIDs")
        self.actuators, self.pids = tuple(actuators), tuple(pids)
        self.actuator, self.pid = actuators[0], pids[0]
        #: (6, n) kp, ki [1/s], kd [s], derivative cutoff [rad/s], torque limit [N·m] and time
        #: constant [s] per actuator, for the compiled loops (`implicit_kernels.pid_derivative`)
        self.gains = np.array(
            [[p.kp for p in pids], [p.ki for p in pids], [p.kd for p in pids]]
            + [[p.derivative_cutoff for p in pids], [a.torque_limit for a in actuators]]
            + [[a.time_constant for a in actuators]],
            dtype=float,
        ).reshape(6, n)

    @property
    def state_size(self) -> int:
        """3 n: delivered torque, error integral, derivative-filter state per actuator."""
        return 3 * self.n

    def torque(self, state: np.ndarray) -> np.ndarray:
        """Delivered joint torques τ_exo [N·m] (saturated at the torque limit)."""
        out = np.empty(self.n)
        kernels.pid_torque(state, self.gains[4], out)
        return out

    def derivative(self, state: np.ndarray, tau_ref: np.ndarray) -> np.ndarray:
        """d(state)/dt for reference torques ``tau_ref`` [N·m].

        The PID on the error to the delivered torque, its derivative through a first-order
        filter, the command saturated at the torque limit, conditional integration (no
        wind-up while the command is saturated in the error's sense), and the delivered torque
        following the command with the actuator's time constant; compiled
        (`implicit_kernels.pid_derivative`).
        """
        out = np.empty(3 * self.n)
        kernels.pid_derivative(state, np.asarray(tau_ref, dtype=float), self.gains, out)
        return out

    def fastest_rate(self) -> float:
        """Largest eigenvalue magnitude of the linear loops [1/s] (for the step-size check)."""
        return max(
            _loop_rate(act, pid) for act, pid in set(zip(self.actuators, self.pids, strict=True))
        )


def _loop_rate(act: ActuatorModel, pid: TorquePID) -> float:
    """Largest eigenvalue magnitude of one actuator's linear loop [1/s]."""
    t = act.time_constant
    a = np.array(
        [
            [-(1.0 + pid.kp + pid.kd * pid.derivative_cutoff) / t, pid.ki / t, 0.0],
            [-1.0, 0.0, 0.0],
            [-pid.derivative_cutoff, 0.0, -pid.derivative_cutoff],
        ]
    )
    a[0, 2] = -pid.kd * pid.derivative_cutoff / t
    if not pid.kd:
        a = a[:2, :2]
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def step_response(
    actuator: ActuatorModel, pid: TorquePID, duration: float = 0.2, dt: float = 1e-5
) -> tuple[np.ndarray, np.ndarray]:
    """Delivered torque for a unit step of τ_ref at t = 0 (RK4, fine step).

    Args:
        actuator: The actuator.
        pid: Its torque controller.
        duration: Simulated time [s].
        dt: Step [s].

    Returns:
        Times [s] and delivered torque [N·m per N·m of step].
    """
    bank = ActuatorBank(1, actuator, pid)
    n = int(round(duration / dt))
    x = np.zeros(3)
    ref = np.ones(1)
    out = np.empty(n + 1)
    out[0] = 0.0
    for k in range(n):
        k1 = bank.derivative(x, ref)
        k2 = bank.derivative(x + 0.5 * dt * k1, ref)
        k3 = bank.derivative(x + 0.5 * dt * k2, ref)
        k4 = bank.derivative(x + dt * k3, ref)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[k + 1] = bank.torque(x)[0]
    return np.arange(n + 1) * dt, out


def step_metrics(t: np.ndarray, y: np.ndarray, target: float = 1.0) -> dict[str, float]:
    """Rise time 10–90 % [s], overshoot [%] and 2 % settling time [s] of a step response."""
    t10 = float(t[np.argmax(y >= 0.1 * target)])
    t90 = float(t[np.argmax(y >= 0.9 * target)])
    outside = np.nonzero(np.abs(y - target) > 0.02 * abs(target))[0]
    settle = float(t[outside[-1] + 1]) if len(outside) and outside[-1] + 1 < len(t) else 0.0
    return {
        "rise_time_s": t90 - t10,
        "overshoot_pct": float(max(0.0, (y.max() - target) / target * 100.0)),
        "settling_time_s": settle,
    }
