"""Metrics of a run: RMS tracking error (Table 5), torques, brace forces, step length and height."""

from __future__ import annotations

import numpy as np

from .device import JOINTS, SIDES
from .result import BRACE_NAMES, SimulationResult


def _window(result: SimulationResult, start: float) -> np.ndarray:
    """Rows with t ≥ start, or every row if the run is shorter than ``start``."""
    keep = result.t >= start
    return keep if np.any(keep) else np.ones_like(keep)


def _per_joint(values: np.ndarray) -> dict[str, float]:
    return {joint: float(x) for joint, x in zip(JOINTS, values, strict=True)}


def rms_tracking_error_deg(result: SimulationResult, start: float = 0.0) -> dict:
    """RMS of q_desired − q per side and joint [deg], over t ≥ ``start`` [s] (Table 5)."""
    keep = _window(result, start)
    out = {}
    for side in SIDES:
        e = result.joints(side, "q_desired")[keep] - result.joints(side, "q")[keep]
        out[side] = _per_joint(np.degrees(np.sqrt(np.mean(e**2, axis=0))))
    return out


def torque_stats(result: SimulationResult, quantity: str = "tau_exo") -> dict:
    """Peak |τ| and RMS τ per side and joint [N·m]."""
    out = {}
    for side in SIDES:
        tau = result.joints(side, quantity)
        out[side] = {
            "peak": _per_joint(np.max(np.abs(tau), axis=0)),
            "rms": _per_joint(np.sqrt(np.mean(tau**2, axis=0))),
        }
    return out


def peak_brace_forces(result: SimulationResult) -> dict:
    """Peak |perpendicular force| per side and brace [N] (NaN where the plant has no braces)."""
    out = {}
    for side in SIDES:
        out[side] = {}
        for brace in BRACE_NAMES:
            f = result.series[f"{side}.{brace}_brace.force_perp"]
            out[side][brace] = float(np.max(np.abs(f))) if np.all(np.isfinite(f)) else None
    return out


def step_length_and_height(result: SimulationResult, start: float = 0.0) -> dict:
    """Range of the foot point forwards (−z₀) and upwards (y₀) per side [m], over t ≥ ``start``."""
    keep = _window(result, start)
    out = {}
    for side in SIDES:
        foot = result.foot(side)[keep]
        out[side] = {
            "step_length_m": float(np.ptp(-foot[:, 2])),
            "step_height_m": float(np.ptp(foot[:, 1])),
        }
    return out


def passive_metrics(result: SimulationResult, settle: float = 10.0) -> dict:
    """All passive-scenario metrics; ``settle`` [s] is where the after-transient window starts."""
    return {
        "rms_tracking_error_deg": rms_tracking_error_deg(result),
        "rms_tracking_error_after_transient_deg": rms_tracking_error_deg(result, settle),
        "exoskeleton_torque_nm": torque_stats(result, "tau_exo"),
        "peak_brace_force_n": peak_brace_forces(result),
        "foot": step_length_and_height(result, settle),
    }
