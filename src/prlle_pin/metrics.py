"""Metrics of a run: RMS tracking error (Table 5), torques, brace forces, step length and height."""

from __future__ import annotations

import numpy as np

from .device import ACTUATED_JOINTS, JOINTS, SIDES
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


def torque_stats(result: SimulationResult, quantity: str = "tau_exo", start: float = 0.0) -> dict:
    """Peak |τ| and RMS τ per side and joint [N·m], over t ≥ ``start`` [s]."""
    keep = _window(result, start)
    out = {}
    for side in SIDES:
        tau = result.joints(side, quantity)[keep]
        out[side] = {
            "peak": _per_joint(np.max(np.abs(tau), axis=0)),
            "rms": _per_joint(np.sqrt(np.mean(tau**2, axis=0))),
        }
    return out


def peak_brace_forces(result: SimulationResult, start: float = 0.0) -> dict:
    """Peak |perpendicular force| per side and brace [N], t ≥ ``start`` [s] (None: no braces)."""
    keep = _window(result, start)
    out = {}
    for side in SIDES:
        out[side] = {}
        for brace in BRACE_NAMES:
            f = result.series[f"{side}.{brace}_brace.force_perp"][keep]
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


def peak_actuator_power(result: SimulationResult, start: float = 0.0) -> dict:
    """Peak |τ_exo · q̇| per side and driven joint [W] over t ≥ ``start`` [s] (Table 8).

    Active runs list the four motors (the device's hip transverse joint is passive: its
    centring spring is not an actuator); passive runs drive all five joints, as the paper does.
    """
    keep = _window(result, start)
    driven = ACTUATED_JOINTS if result.metadata.get("scenario") == "active" else JOINTS
    out = {}
    for side in SIDES:
        power = result.joints(side, "tau_exo")[keep] * result.joints(side, "v")[keep]  # [W]
        peak = _per_joint(np.max(np.abs(power), axis=0))
        out[side] = {j: peak[j] for j in driven}
    return out


def active_metrics(result: SimulationResult, settle: float = 10.0) -> dict:
    """Metrics of one active run; peaks and RMS over t ≥ ``settle`` [s] (after the start-up).

    The run starts from q = 0 away from the gait, and the first second's catch-up torques are
    not walking; one gait cycle (10 s) is skipped by default. ``window_start_s`` records it.
    """
    out = {
        "assist": result.metadata.get("assist"),
        "window_start_s": float(settle),
        "rms_tracking_error_deg": rms_tracking_error_deg(result, settle),
        "peak_actuator_power_w": peak_actuator_power(result, settle),
        "peak_brace_force_n": peak_brace_forces(result, settle),
        "exoskeleton_torque_nm": torque_stats(result, "tau_exo", settle),
        "child_torque_nm": torque_stats(result, "tau_child", settle),
    }
    if "right.knee.q_child" in result.series:
        keep = _window(result, settle)
        child = {}
        for side in SIDES:
            e = result.joints(side, "q_desired")[keep] - result.joints(side, "q_child")[keep]
            child[side] = _per_joint(np.degrees(np.sqrt(np.mean(e**2, axis=0))))
        out["child_rms_tracking_error_deg"] = child
    return out


def level_key(assist: float) -> str:
    """The JSON key of an assist level: ``0.3`` → ``"0.3"``."""
    return f"{float(assist):g}"


def assist_comparison(results: list[SimulationResult], settle: float = 10.0) -> dict:
    """The child's torque at each assist level against the first level given (Tables 6 and 7).

    ``child_torque_rms_reduction_nm``: RMS(τ_child at the first level) − RMS(τ_child) [N·m];
    ``child_torque_max_reduction_pct``: 100 (1 − max|τ_child| / max|τ_child at the first level|).
    Keyed by level (`level_key`), side and joint; the first level itself gives zeros.
    """
    base = results[0]
    keep_b = _window(base, settle)
    rms_out: dict = {}
    max_out: dict = {}
    for result in results:
        key = level_key(result.metadata.get("assist", float("nan")))
        keep = _window(result, settle)
        rms_out[key], max_out[key] = {}, {}
        for side in SIDES:
            ref = base.joints(side, "tau_child")[keep_b]
            tau = result.joints(side, "tau_child")[keep]
            rms_ref, rms = np.sqrt(np.mean(ref**2, axis=0)), np.sqrt(np.mean(tau**2, axis=0))
            peak_ref, peak = np.max(np.abs(ref), axis=0), np.max(np.abs(tau), axis=0)
            with np.errstate(invalid="ignore", divide="ignore"):
                pct = np.where(peak_ref > 0.0, 100.0 * (1.0 - peak / peak_ref), np.nan)
            rms_out[key][side] = _per_joint(rms_ref - rms)
            max_out[key][side] = _per_joint(pct)
    return {
        "reference_assist": base.metadata.get("assist"),
        "child_torque_rms_reduction_nm": rms_out,
        "child_torque_max_reduction_pct": max_out,
    }


def subject_comparison(
    results: dict[str, SimulationResult], nominal: str, settle: float = 10.0
) -> dict:
    """Peaks of other subjects relative to the nominal one, in % (Table 9).

    ``max_brace_force_pct``: 100 max|F_perp| / max|F_perp of the nominal| per side and brace;
    ``max_child_torque_pct``: the same for the child's joint torques per side and joint.
    """
    ref_f = peak_brace_forces(results[nominal], settle)
    ref_t = torque_stats(results[nominal], "tau_child", settle)
    force_out: dict = {}
    torque_out: dict = {}
    for name, result in results.items():
        if name == nominal:
            continue
        f = peak_brace_forces(result, settle)
        t = torque_stats(result, "tau_child", settle)
        force_out[name] = {
            side: {
                b: (100.0 * f[side][b] / ref_f[side][b] if f[side][b] and ref_f[side][b] else None)
                for b in BRACE_NAMES
            }
            for side in SIDES
        }
        torque_out[name] = {
            side: {
                j: 100.0 * t[side]["peak"][j] / ref_t[side]["peak"][j]
                if ref_t[side]["peak"][j] > 0.0
                else None
                for j in JOINTS
            }
            for side in SIDES
        }
    return {
        "nominal": nominal,
        "max_brace_force_pct": force_out,
        "max_child_torque_pct": torque_out,
    }
