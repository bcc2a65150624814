"""``prlle validate walking``: the child alone along the normative gait against measured children.

Inverse dynamics of the child's legs (no device) along the data's mean motion at a speed class
(Schwartz et al. 2008), with the pelvis turning as measured about its centre (midway between
the hips, `sim.walking.root_at_pelvis`), that centre accelerating with the whole body, and each
foot carrying the measured ground force at a modelled centre of pressure (`sim.ground`). The
hip moment is about the thigh-fixed flexion axis (the D–H hip sagittal joint, last of the
hip's three), as Plug-in Gait expresses joint moments in the distal segment's frame. The
internal joint moment per kg body mass in the data's convention (hip extensor, knee extensor,
ankle plantarflexor positive) is −s·τ/m with τ the joint torque of RNEA and s the clinical
sign of the joint (`sim.clinical.CLINICAL_SIGNS`: τ > 0 along a flexion-positive axis is a
flexor moment). It is compared with the data's mean curve over stance (percent of the cycle
below the data's ipsilateral foot off) and over swing: our peak, the data's peak, the RMS
difference and the correlation.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._io import write_with
from ..errors import ParameterError
from ..model.anthropometry import PRESETS, Subject
from ..model.parameters import parameter_set
from ..sim import normative as nd
from ..sim.clinical import CLINICAL_SIGNS
from ..sim.gait import GaitTrajectory
from ..sim.ground import FootGeometry, GroundReaction, check_cop_model
from ..sim.pelvis import PelvisMotion, base_gravity
from ..sim.walking import WalkingInverseDynamics

#: The compared moments: name -> the right leg's joint.
MOMENTS = {
    "hip_extension": "hip_sagittal",
    "knee_extension": "knee",
    "ankle_plantarflexion": "ankle",
}
PHASES = ("stance", "swing")
#: The issue's floors at free speed for boy10: (moment, phase) -> (max RMS [N·m/kg], min r).
FLOORS = {
    ("hip_extension", "stance"): (0.15, 0.9),
    ("knee_extension", "stance"): (0.15, 0.85),
    ("ankle_plantarflexion", "stance"): (0.15, 0.9),
    ("hip_extension", "swing"): (0.2, 0.9),
    ("knee_extension", "swing"): (0.15, 0.9),
    ("ankle_plantarflexion", "swing"): (0.05, None),
}
MOMENT_COLUMNS = {k: f"{k}_nm_per_kg" for k in MOMENTS}


@dataclass(frozen=True)
class PhaseComparison:
    """Ours against the data's mean over one phase of one moment [N·m/kg].

    Attributes:
        ours_peak: Our value of largest magnitude.
        data_peak: The data mean's value of largest magnitude.
        rms: RMS difference.
        r: Pearson correlation.
        floor_rms: The issue's bound on the RMS (None: none).
        floor_r: The issue's bound on r (None: none).
    """

    ours_peak: float
    data_peak: float
    rms: float
    r: float
    floor_rms: float | None = None
    floor_r: float | None = None

    @property
    def passes(self) -> bool:
        """Whether the floors (where given) are met."""
        ok = self.floor_rms is None or self.rms <= self.floor_rms
        return ok and (self.floor_r is None or self.r >= self.floor_r)


@dataclass(frozen=True)
class WalkingValidation:
    """The comparison of one child at one speed class.

    Attributes:
        subject: The child's name.
        speed: The speed class.
        segments: The anthropometric table.
        cop_model: The centre-of-pressure model.
        settings: Pelvis orientation, pelvis acceleration and ground force (on/off).
        stride_time: T [s].
        foot_off: Ipsilateral foot off [fraction of the cycle].
        percent: The data's grid, 0…100 % (51,).
        ours: moment -> our curve on the grid [N·m/kg].
        data_mean: moment -> the data's mean.
        data_sd: moment -> the data's SD.
        phases: moment -> phase -> `PhaseComparison`.
    """

    subject: str
    speed: str
    segments: str
    cop_model: str
    settings: dict
    stride_time: float
    foot_off: float
    percent: np.ndarray
    ours: dict
    data_mean: dict
    data_sd: dict
    phases: dict = field(default_factory=dict)

    @property
    def passes(self) -> bool:
        """Whether every floor is met (meaningful for boy10 at free speed)."""
        return all(c.passes for m in self.phases.values() for c in m.values())

    def to_json(self) -> dict:
        """A JSON-ready summary: settings and, per moment and phase, peaks, RMS and r."""
        return {
            "subject": self.subject,
            "speed": self.speed,
            "segments": self.segments,
            "cop_model": self.cop_model,
            "settings": dict(self.settings),
            "stride_time_s": self.stride_time,
            "foot_off_fraction": self.foot_off,
            "moments_nm_per_kg": {
                m: {p: dataclasses.asdict(c) | {"passes": c.passes} for p, c in ph.items()}
                for m, ph in self.phases.items()
            },
        }

    def rows(self) -> list[dict]:
        """One row per moment and phase."""
        return [
            {"moment": m, "phase": p, **dataclasses.asdict(c), "passes": c.passes}
            for m, ph in self.phases.items()
            for p, c in ph.items()
        ]


def _subject(subject: str | Subject, segments: str | None) -> Subject:
    if isinstance(subject, str):
        if subject not in PRESETS:
            raise ParameterError("subject", subject, f"one of {', '.join(PRESETS)}")
        subject = Subject.preset(subject)
    if segments is not None:
        subject = dataclasses.replace(subject, segments=segments)
    return subject


def _compare(ours: np.ndarray, data: np.ndarray) -> tuple[float, float, float, float]:
    peak_o = float(ours[np.argmax(np.abs(ours))])
    peak_d = float(data[np.argmax(np.abs(data))])
    rms = float(np.sqrt(np.mean((ours - data) ** 2)))
    r = float(np.corrcoef(ours, data)[0, 1]) if np.std(ours) > 0 and np.std(data) > 0 else math.nan
    return peak_o, peak_d, rms, r


def walking_moments(
    subject: str | Subject = "boy10",
    speed: str = "free",
    *,
    segments: str | None = None,
    cop_model: str = "rockers",
    pelvis_orientation: bool = True,
    pelvis_acceleration: bool = True,
    ground: bool = True,
    cycle_duration: float | None = None,
) -> tuple[Subject, float, dict[str, np.ndarray]]:
    """Our right-leg internal sagittal moments [N·m/kg] on the data's 2 % grid (51 points).

    Args:
        subject: A preset name or a `Subject`.
        speed: The speed class.
        segments: Override the subject's anthropometric table.
        cop_model: ``"rockers"`` or ``"linear"`` (see `sim.ground`).
        pelvis_orientation: Turn the pelvis as measured.
        pelvis_acceleration: Accelerate the base with the whole body (needs ``ground``).
        ground: Apply the measured ground forces.
        cycle_duration: Override the stride time [s] (e.g. the paper's 10 s).

    Returns:
        The subject, the stride time [s] and moment -> curve.
    """
    child = _subject(subject, segments)
    check_cop_model(cop_model)
    params = parameter_set(child)
    gait = GaitTrajectory.normative(speed, params, cycle_duration=cycle_duration)
    period = gait.period
    t = period * nd.PERCENT[:-1] / 100.0
    weight = child.mass * params.gravity
    foot = FootGeometry.of(child)
    grounds = None
    gravity = None
    if ground:
        grounds = {
            "right": GroundReaction(speed, weight, period, foot, cop_model=cop_model),
            "left": GroundReaction(
                speed, weight, period, foot, phase=period / 2.0, cop_model=cop_model
            ),
        }
        if pelvis_acceleration:
            total = grounds["right"].force(t) + grounds["left"].force(t)
            gravity = base_gravity(total, child.mass)
    model = WalkingInverseDynamics(params, "child", pelvis_orientation=pelvis_orientation)
    pelvis = PelvisMotion(speed, period) if pelvis_orientation else None
    out = model.torques(t, gait, pelvis=pelvis, grounds=grounds, base_gravity=gravity)
    from ..naming import JOINTS

    signs = CLINICAL_SIGNS["right"]
    curves = {}
    for name, joint in MOMENTS.items():
        j = JOINTS.index(joint)
        values = -signs[j] * out["tau"][:, j] / child.mass
        curves[name] = np.append(values, values[0])  # 100 % = 0 %
    return child, period, curves


def validate_walking(
    subject: str | Subject = "boy10",
    speed: str = "free",
    *,
    segments: str | None = None,
    cop_model: str = "rockers",
    pelvis_orientation: bool = True,
    pelvis_acceleration: bool = True,
    ground: bool = True,
    cycle_duration: float | None = None,
) -> WalkingValidation:
    """Compare the child's walking moments with the data's mean (arguments: `walking_moments`)."""
    nd.check_speed(speed)
    child, period, ours = walking_moments(
        subject,
        speed,
        segments=segments,
        cop_model=cop_model,
        pelvis_orientation=pelvis_orientation,
        pelvis_acceleration=pelvis_acceleration,
        ground=ground,
        cycle_duration=cycle_duration,
    )
    data = nd.moments(speed)
    off = nd.foot_off(speed)
    pct = nd.PERCENT[:-1]
    select = {"stance": pct < 100.0 * off, "swing": pct >= 100.0 * off}
    phases: dict = {}
    for name in MOMENTS:
        phases[name] = {}
        for phase, sel in select.items():
            nominal = (child.name, speed, cycle_duration) == ("boy10", "free", None)
            floor = FLOORS[(name, phase)] if nominal else None
            o, d = ours[name][:-1][sel], data[name][0][:-1][sel]
            phases[name][phase] = PhaseComparison(
                *_compare(o, d),
                floor_rms=floor[0] if floor else None,
                floor_r=floor[1] if floor else None,
            )
    return WalkingValidation(
        subject=child.name,
        speed=speed,
        segments=child.segments,
        cop_model=cop_model,
        settings={
            "pelvis_orientation": pelvis_orientation,
            "pelvis_acceleration": pelvis_acceleration and ground,
            "ground": ground,
        },
        stride_time=period,
        foot_off=off,
        percent=nd.PERCENT.copy(),
        ours=ours,
        data_mean={k: v[0] for k, v in data.items()},
        data_sd={k: v[1] for k, v in data.items()},
        phases=phases,
    )


def write_moments_csv(validation: WalkingValidation, path: str | Path) -> Path:
    """``moments.csv``: ``percent_cycle`` and our three moments [N·m/kg] on the data's grid."""
    header = ["percent_cycle", *MOMENT_COLUMNS.values()]
    table = np.column_stack([validation.percent, *(validation.ours[k] for k in MOMENTS)])
    return write_with(
        path,
        lambda f: np.savetxt(
            f, table, fmt="%.6g", delimiter=",", header=",".join(header), comments=""
        ),
        newline="",
    )


def figure(validation: WalkingValidation):
    """Ours against the data's mean ± 1 SD, one panel per moment (a matplotlib Figure)."""
    from ..results.plots import subplots

    fig, axes = subplots(1, len(MOMENTS), figsize=(13, 3.8))
    pct = validation.percent
    for ax, name in zip(axes, MOMENTS, strict=True):
        mean, sd = validation.data_mean[name], validation.data_sd[name]
        ax.fill_between(pct, mean - sd, mean + sd, color="0.8", label="data mean ± 1 SD")
        ax.plot(pct, mean, color="0.3", lw=1.5, label="data mean")
        ax.plot(pct, validation.ours[name], color="tab:red", lw=1.8, label="ours")
        ax.axvline(100.0 * validation.foot_off, color="0.5", ls=":", lw=1)
        ax.axhline(0.0, color="0.5", lw=0.5)
        ax.set_title(name.replace("_", " "), fontsize=10)
        ax.set_xlabel("gait cycle [%]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("internal moment [N·m/kg]")
    axes[0].legend(fontsize=8)
    fig.suptitle(
        f"{validation.subject}, {validation.speed.replace('_', ' ')} speed "
        f"(T = {validation.stride_time:.2f} s), {validation.segments} segments, "
        f"{validation.cop_model} CoP",
        fontsize=10,
    )
    return fig


def summary_lines(validation: WalkingValidation) -> list[str]:
    """Human-readable lines: one per moment and phase."""
    lines = []
    for name, ph in validation.phases.items():
        for phase, c in ph.items():
            floor = ""
            if c.floor_rms is not None:
                floor = f"  (floor RMS ≤ {c.floor_rms:g}"
                floor += f", r ≥ {c.floor_r:g})" if c.floor_r is not None else ")"
                floor += " ok" if c.passes else " MISSED"
            lines.append(
                f"{name:>21} {phase:<6} ours {c.ours_peak:+.3f}  data {c.data_peak:+.3f}  "
                f"RMS {c.rms:.3f}  r {c.r:+.3f}{floor}"
            )
    return lines


def report_section(report, figures: Path) -> dict[str, WalkingValidation]:
    """Add the "Real walking" section to a `results.report.Report`; return its validations.

    Args:
        report: The report to extend.
        figures: Folder for the section's figure.
    """
    from .._io import save_figure
    from ..results.report import Table

    runs: dict[str, WalkingValidation] = {}
    runs["boy10 free"] = validate_walking("boy10", "free")
    for speed in nd.SPEEDS:
        if speed != "free":
            runs[f"boy10 {speed}"] = validate_walking("boy10", speed)
    for child in ("girl8", "boy12"):
        runs[f"{child} free"] = validate_walking(child, "free")
    runs["boy10 free, linear CoP"] = validate_walking("boy10", "free", cop_model="linear")
    for table in ("deleva", "dempster"):
        runs[f"boy10 free, {table} segments"] = validate_walking("boy10", "free", segments=table)
    runs["boy10 free, paper's setting"] = validate_walking(
        "boy10",
        "free",
        cycle_duration=10.0,
        ground=False,
        pelvis_orientation=False,
        pelvis_acceleration=False,
    )
    report.heading("Real walking: the child alone against measured children")
    report.paragraph(
        "Inverse dynamics of the child alone (no device) along the normative gait of Schwartz, "
        "Rozumalski & Trost (2008; 83 typically developing children, five speed classes) at the "
        "child's own stride time T = 2/(ĉ√(g/L)), with the pelvis turning as measured about its "
        "centre, that centre accelerating with the whole body, and each foot carrying the "
        "measured ground force at "
        "the three-rocker centre of pressure (Perry & Burnfield 2010); internal moments per kg "
        "body mass against the data's mean, over stance (before the data's foot off) and swing. "
        "The floors of issue 13 apply to boy10 at free speed; the other rows show what the same "
        "model gives elsewhere. The last row is the paper's setting: the data's angles at the "
        "paper's 10-s cycle, gravity alone, upright and still pelvis, no ground."
    )
    table = Table(
        ["run", "moment", "phase", "ours peak", "data peak", "RMS", "r", "floor"], digits=3
    )
    for label, v in runs.items():
        for name, ph in v.phases.items():
            for phase, c in ph.items():
                floor = "–"
                if c.floor_rms is not None:
                    floor = ("ok" if c.passes else "missed") + f" (≤ {c.floor_rms:g}"
                    floor += f", r ≥ {c.floor_r:g})" if c.floor_r is not None else ")"
                table.rows.append(
                    [
                        label,
                        name.replace("_", " "),
                        phase,
                        c.ours_peak,
                        c.data_peak,
                        c.rms,
                        c.r,
                        floor,
                    ]
                )
    report.table(table, "Internal sagittal moments [N·m/kg], right leg, against the data's mean")
    cop = {k: runs[k] for k in ("boy10 free", "boy10 free, linear CoP")}
    moved = {
        name: max(
            abs(
                cop["boy10 free"].phases[name]["stance"].ours_peak
                - cop["boy10 free, linear CoP"].phases[name]["stance"].ours_peak
            ),
            0.0,
        )
        for name in MOMENTS
    }
    report.paragraph(
        "Between the two centre-of-pressure models (three rockers, constant-speed heel to toe) "
        "the stance peaks move by "
        + ", ".join(f"{name.replace('_', ' ')} {x:.2f}" for name, x in moved.items())
        + " N·m/kg."
    )
    path = save_figure(figure(runs["boy10 free"]), figures / "real_walking_boy10_free.png")
    report.figure(path, "boy10 at free speed: ours against the data's mean ± 1 SD")
    return runs
