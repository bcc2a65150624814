"""Sweep summaries: children × assist levels → one table row each, and a plot against assist."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from .._io import safe_name, save_figure, write_file
from ..errors import ParameterError
from ..model.anthropometry import SEXES, Subject
from ..naming import ACTUATED_JOINTS, BRACE_NAMES
from ..sim.result import SimulationResult
from .metrics import assist_comparison, level_key, peak_actuator_power, peak_brace_forces

CHILD_COLUMNS = ("name", "age", "sex", "height", "mass")


#: Most children one CSV may list (a larger population is several sweeps).
MAX_CHILDREN = 100_000


def read_children(path: str | Path) -> list[Subject]:
    """Children from a CSV with columns name, age, sex, height [m], mass [kg].

    Headers are read as the gait CSVs are: case and surrounding spaces do not matter, a UTF-8
    byte-order mark is skipped. Names become folder names, so they must be safe ones.

    Raises:
        ParameterError: An unreadable or binary file, a missing column, a cell that is not a
            valid value, an unsafe or repeated name, or more than `MAX_CHILDREN` rows (the
            message names the line and the field; `Subject` checks the ranges).
    """
    source = Path(path)
    try:
        raw = source.read_bytes()
    except OSError as exc:
        raise ParameterError(
            "children", str(source), f"a readable CSV file ({exc.strerror})"
        ) from None
    if b"\x00" in raw:
        raise ParameterError("children", str(source), "a text CSV file (this one is binary)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ParameterError(
            "children", str(source), f"UTF-8 text (byte {exc.start} is not)"
        ) from None
    rows = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    if len(rows) - 1 > MAX_CHILDREN:
        raise ParameterError(
            "children", f"{len(rows) - 1} rows", f"at most {MAX_CHILDREN} children per sweep"
        )
    reader = csv.DictReader(rows)
    reader.fieldnames = [f.strip().lower() for f in (reader.fieldnames or [])]
    missing = [c for c in CHILD_COLUMNS if c not in reader.fieldnames]
    if missing:
        raise ParameterError(
            "children CSV columns",
            reader.fieldnames,
            f"{', '.join(CHILD_COLUMNS)} (missing {', '.join(missing)})",
        )
    children = []
    seen: set[str] = set()
    for number, row in enumerate(reader, start=2):
        try:
            age, height, mass = float(row["age"]), float(row["height"]), float(row["mass"])
        except (TypeError, ValueError):
            raise ParameterError(
                f"children CSV line {number}", row, "numbers for age, height [m] and mass [kg]"
            ) from None
        sex = (row["sex"] or "").strip().lower()
        if sex not in SEXES:
            raise ParameterError(f"children CSV line {number} sex", sex, f"one of {SEXES}")
        name = safe_name((row["name"] or "").strip(), f"children CSV line {number} name")
        if name in seen:
            raise ParameterError(f"children CSV line {number} name", name, "unique names")
        seen.add(name)
        try:
            children.append(Subject(age, sex, height, mass, name=name))
        except ParameterError as exc:
            raise ParameterError(
                f"children CSV line {number} {exc.field}", exc.value, exc.allowed
            ) from None
    if not children:
        raise ParameterError("children CSV", str(source), "at least one child")
    return children


def summary_rows(
    runs: dict[str, Sequence[SimulationResult]], settle: float, side: str = "right"
) -> list[dict]:
    """One row per child and assist level: powers, brace forces, the child's reductions.

    Args:
        runs: Child name → its runs at increasing assist levels (the first is the reference).
        settle: Metrics use t ≥ settle [s].
        side: The leg reported.
    """
    rows = []
    for name, results in runs.items():
        comparison = assist_comparison(list(results), settle)
        for result in results:
            level = result.metadata["assist"]
            key = level_key(level)
            row = {"child": name, "assist": level}
            subject = result.metadata.get("subject") or {}
            for field in ("age", "sex", "height", "mass"):
                row[field] = subject.get(field, "")
            power = peak_actuator_power(result, settle)[side]
            for joint in ACTUATED_JOINTS:
                row[f"peak_power_w.{joint}"] = power[joint]
            forces = peak_brace_forces(result, settle)[side]
            for brace in BRACE_NAMES:
                row[f"peak_brace_force_n.{brace}"] = forces[brace]
            for joint in ACTUATED_JOINTS:
                row[f"child_torque_max_reduction_pct.{joint}"] = (
                    comparison.child_torque_max_reduction_pct[key][side][joint]
                )
                row[f"child_torque_rms_reduction_nm.{joint}"] = (
                    comparison.child_torque_rms_reduction_nm[key][side][joint]
                )
            rows.append(row)
    return rows


def write_summary(rows: list[dict], path: str | Path) -> Path:
    """Write the rows as CSV, atomically."""
    if not rows:
        raise ParameterError("rows", rows, "at least one run")
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow(
            {
                k: ("" if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in row.items()
            }
        )
    return write_file(path, buffer.getvalue())


def plot_summary(rows: list[dict], path: str | Path) -> Path:
    """Peak knee power, peak shank-brace force and the knee's torque reduction against assist."""
    from .plots import subplots

    fig, axes = subplots(1, 3, figsize=(14, 3.8))
    for child in dict.fromkeys(r["child"] for r in rows):
        mine = [r for r in rows if r["child"] == child]
        assist = [100 * r["assist"] for r in mine]
        axes[0].plot(assist, [r["peak_power_w.knee"] for r in mine], "o-", label=child)
        forces = [r["peak_brace_force_n.shank"] for r in mine]
        axes[1].plot(assist, [f if f is not None else float("nan") for f in forces], "o-")
        axes[2].plot(assist, [r["child_torque_max_reduction_pct.knee"] for r in mine], "o-")
    for ax, title in zip(
        axes,
        (
            "peak knee actuator power [W]",
            "peak shank-brace force [N]",
            "child knee torque drop [%]",
        ),
        strict=True,
    ):
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("assist [%]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    return save_figure(fig, Path(path))
