"""`SimulationResult`: the time series of a run and the metadata to rerun it; CSV + JSON on disk."""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .device import JOINTS, SIDES
from .errors import ParameterError, PrlleError

JOINT_QUANTITIES = (
    "q",
    "v",
    "a",
    "q_desired",
    "v_desired",
    "a_desired",
    "tau_exo",
    "tau_child",
    "tau_ref",
    "power",
)
CHILD_QUANTITIES = ("q_child", "v_child")
BRACE_NAMES = ("thigh", "shank", "foot")
BRACE_QUANTITIES = ("fx", "fy", "fz", "tx", "ty", "tz", "force_perp")
FOOT_AXES = ("x", "y", "z")


def columns(child_joints: bool = False) -> list[str]:
    """The column names of ``timeseries.csv``, in order."""
    cols = ["t"]
    for side in SIDES:
        for joint in JOINTS:
            cols += [f"{side}.{joint}.{k}" for k in JOINT_QUANTITIES]
            if child_joints:
                cols += [f"{side}.{joint}.{k}" for k in CHILD_QUANTITIES]
        for brace in BRACE_NAMES:
            cols += [f"{side}.{brace}_brace.{k}" for k in BRACE_QUANTITIES]
        cols += [f"{side}.foot.{k}" for k in FOOT_AXES]
    return cols


def _pyarrow():
    """Import pyarrow (the optional ``parquet`` extra) or say how to install it."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ModuleNotFoundError as exc:
        raise PrlleError(
            "Parquet needs pyarrow: pip install 'prlle-pin[parquet]' (or use --format csv)"
        ) from exc
    return pa, pq


@dataclass
class SimulationResult:
    """A simulated run: one row per step from t = 0, SI units, angles in radians.

    Attributes:
        series: Column name → array of shape (N,); names as in `columns` (``t`` included).
        metadata: Everything needed to rerun it (parameter set, plant, gains, dt, seed, …).
    """

    series: dict[str, np.ndarray]
    metadata: dict = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        """Time [s]."""
        return self.series["t"]

    def joints(self, side: str, quantity: str) -> np.ndarray:
        """Array (N, 5) of ``quantity`` (e.g. ``"q"``, ``"tau_exo"``) for ``side``'s joints."""
        if side not in SIDES:
            raise ParameterError("side", side, f"one of {', '.join(SIDES)}")
        keys = [f"{side}.{joint}.{quantity}" for joint in JOINTS]
        missing = [k for k in keys if k not in self.series]
        if missing:
            raise ParameterError("quantity", quantity, f"one of {', '.join(JOINT_QUANTITIES)}")
        return np.column_stack([self.series[k] for k in keys])

    def brace(self, side: str, brace: str) -> np.ndarray:
        """Array (N, 7): fx, fy, fz [N], tx, ty, tz [N·m], force_perp [N] in the segment frame."""
        return np.column_stack([self.series[f"{side}.{brace}_brace.{k}"] for k in BRACE_QUANTITIES])

    def foot(self, side: str) -> np.ndarray:
        """Array (N, 3): the foot point in the leg's D–H frame 0 [m]."""
        return np.column_stack([self.series[f"{side}.foot.{k}"] for k in FOOT_AXES])

    def save(self, directory: str | os.PathLike, fmt: str = "csv") -> Path:
        """Write ``timeseries.csv`` (or ``.parquet``) and ``metadata.json`` atomically.

        The files are written into a temporary directory beside ``directory`` and moved into
        place, so an interrupted save leaves no half-written result.
        """
        if fmt not in ("csv", "parquet"):
            raise ParameterError("format", fmt, "csv or parquet")
        target = Path(directory)
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}."))
        try:
            names = list(self.series)
            if fmt == "csv":
                data = np.column_stack([self.series[n] for n in names])
                with open(tmp / "timeseries.csv", "w", newline="", encoding="utf-8") as f:
                    writer = csv.writer(f)
                    writer.writerow(names)
                    writer.writerows(data.tolist())
            else:
                pa, pq = _pyarrow()
                pq.write_table(
                    pa.table({n: self.series[n] for n in names}), tmp / "timeseries.parquet"
                )
            (tmp / "metadata.json").write_text(
                json.dumps(self.metadata, indent=2), encoding="utf-8"
            )
            target.mkdir(exist_ok=True)
            for item in tmp.iterdir():
                os.replace(item, target / item.name)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return target

    @classmethod
    def load(cls, directory: str | os.PathLike) -> SimulationResult:
        """Read a result written by `save`."""
        source = Path(directory)
        meta_path = source / "metadata.json"
        if not meta_path.is_file():
            raise ParameterError(
                "result", str(source), "a directory written by SimulationResult.save"
            )
        metadata = json.loads(meta_path.read_text(encoding="utf-8"))
        if (source / "timeseries.parquet").is_file() and not (source / "timeseries.csv").is_file():
            _, pq = _pyarrow()
            table = pq.read_table(source / "timeseries.parquet")
            series = {n: table.column(n).to_numpy() for n in table.column_names}
        else:
            with open(source / "timeseries.csv", encoding="utf-8") as f:
                reader = csv.reader(f)
                names = next(reader)
                data = np.array([[float(x) for x in row] for row in reader])
            series = {n: data[:, i].copy() for i, n in enumerate(names)}
        return cls(series, metadata)

    @classmethod
    def from_arrays(
        cls, t: np.ndarray, arrays: Mapping[str, np.ndarray], metadata: dict, child_joints: bool
    ) -> SimulationResult:
        """Assemble from ``t`` and ``{column: array}``; absent columns are filled with NaN."""
        n = len(t)
        series = {"t": np.asarray(t, dtype=float)}
        for name in columns(child_joints)[1:]:
            series[name] = (
                np.asarray(arrays[name], dtype=float) if name in arrays else np.full(n, np.nan)
            )
        return cls(series, metadata)
