"""Figures of a run as PNG files: the paper's Figure 6 panels A–D."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .device import ACTUATED_JOINTS, JOINTS, SIDES  # noqa: E402
from .result import BRACE_NAMES, SimulationResult  # noqa: E402

LABELS = {
    "hip_frontal": "Hip (A/A)",
    "hip_sagittal": "Hip (F/E)",
    "knee": "Knee (F/E)",
    "ankle": "Ankle (D/P)",
}


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    tmp.replace(path)
    return path


def _joint_grid(result: SimulationResult, quantity: str, ylabel: str, desired: str | None):
    fig, axes = plt.subplots(len(ACTUATED_JOINTS), 2, figsize=(11, 9), sharex=True)
    for c, side in enumerate(SIDES):
        values = result.joints(side, quantity)
        ref = result.joints(side, desired) if desired else None
        for r, joint in enumerate(ACTUATED_JOINTS):
            j = JOINTS.index(joint)
            ax = axes[r, c]
            scale = np.degrees if quantity == "q" else (lambda x: x)
            ax.plot(result.t, scale(values[:, j]), label="simulated")
            if ref is not None:
                ax.plot(result.t, scale(ref[:, j]), "--", label="desired")
            ax.set_title(f"{side} {LABELS[joint]}", fontsize=9)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    return fig


def figure6(result: SimulationResult, directory: str | Path) -> list[Path]:
    """Write fig6A_joint_angles.png, fig6B_torques.png, fig6C_brace_forces.png, fig6D_foot.png."""
    out = Path(directory)
    paths = [
        _save(_joint_grid(result, "q", "angle [deg]", "q_desired"), out / "fig6A_joint_angles.png"),
        _save(_joint_grid(result, "tau_exo", "torque [N·m]", None), out / "fig6B_torques.png"),
    ]
    fig, axes = plt.subplots(len(BRACE_NAMES), 2, figsize=(11, 7), sharex=True)
    for c, side in enumerate(SIDES):
        for r, brace in enumerate(BRACE_NAMES):
            f = result.series[f"{side}.{brace}_brace.force_perp"]
            ax = axes[r, c]
            if np.all(np.isfinite(f)):
                ax.plot(result.t, f)
            else:
                ax.text(0.5, 0.5, "no braces on this plant", ha="center", transform=ax.transAxes)
            ax.set_title(f"{side} {brace} brace, perpendicular force", fontsize=9)
            ax.set_ylabel("[N]")
            ax.grid(alpha=0.3)
    paths.append(_save(fig, out / "fig6C_brace_forces.png"))
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    for side in SIDES:
        p = result.foot(side)
        ax.plot(-p[:, 2], p[:, 0], p[:, 1], label=f"{side} foot")
    ax.set_xlabel("forward −z₀ [m]")
    ax.set_ylabel("lateral x₀ [m]")
    ax.set_zlabel("up y₀ [m]")
    ax.legend()
    paths.append(_save(fig, out / "fig6D_foot.png"))
    return paths
