"""Integrity: atomic files and folders, saved runs that never mix, values that cannot change."""

from __future__ import annotations

import dataclasses
import os
import stat

import numpy as np
import pytest

from prlle_pin import SimulationResult, build_urdf, parameter_set, simulate_passive
from prlle_pin._io import MANIFEST, replace_folder, write_file
from prlle_pin.app.cli import main
from prlle_pin.tables import read_table

from .conftest import params_for


@pytest.fixture(scope="module")
def two_runs():
    """Two different runs: 3 s and 1 s of the passive scenario on the lumped plant."""
    params = params_for("plle-sim")
    return simulate_passive(params, duration=3.0), simulate_passive(params, duration=1.0, kp=36.0)


def _same(a: SimulationResult, b: SimulationResult) -> bool:
    return (
        list(a.series) == list(b.series)
        and all(np.array_equal(a.series[k], b.series[k], equal_nan=True) for k in a.series)
        and a.metadata == b.metadata
    )


def test_write_file_is_atomic_and_world_readable(tmp_path):
    """A failed write leaves nothing behind; a finished one has mode 0644 like every other file."""
    target = tmp_path / "out.txt"
    with pytest.raises(TypeError):
        write_file(target, 123)  # type: ignore[arg-type]
    assert os.listdir(tmp_path) == []
    write_file(target, "hello")
    write_file(tmp_path / "b.bin", b"\x00\x01")
    assert target.read_text() == "hello"
    for p in tmp_path.iterdir():
        assert stat.S_IMODE(p.stat().st_mode) == 0o644


@pytest.mark.parametrize("first_fmt", ["csv", "parquet"])
@pytest.mark.parametrize("second_fmt", ["csv", "parquet"])
@pytest.mark.parametrize("order", [(0, 1), (1, 0)])
def test_second_save_into_a_folder_gives_the_second_run(
    tmp_path, two_runs, first_fmt, second_fmt, order
):
    """Saving two different runs into one folder, in either order and format, loads the second exactly."""
    first, second = (two_runs[i] for i in order)
    first.save(tmp_path / "run", fmt=first_fmt)
    second.save(tmp_path / "run", fmt=second_fmt)
    back = SimulationResult.load(tmp_path / "run")
    assert _same(back, second)
    names = {p.name for p in (tmp_path / "run").iterdir()}
    assert names == {f"timeseries.{second_fmt}", "metadata.json", MANIFEST}
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no temporary left beside it


def test_save_keeps_files_it_did_not_write(tmp_path, two_runs):
    """A user's own file in a run folder survives a new save; only the old run's files go."""
    two_runs[0].save(tmp_path / "run")
    (tmp_path / "run" / "notes.txt").write_text("mine")
    two_runs[1].save(tmp_path / "run", fmt="parquet")
    assert (tmp_path / "run" / "notes.txt").read_text() == "mine"
    assert not (tmp_path / "run" / "timeseries.csv").exists()
    assert _same(SimulationResult.load(tmp_path / "run"), two_runs[1])


def test_a_failed_save_leaves_the_previous_run(tmp_path, two_runs):
    """An error while the new content is written leaves the folder as it was, no temporary beside it."""
    two_runs[0].save(tmp_path / "run")
    before = sorted(p.name for p in (tmp_path / "run").iterdir())
    with pytest.raises(RuntimeError), replace_folder(tmp_path / "run", owned=lambda p: True) as tmp:
        (tmp / "timeseries.csv").write_text("half")
        raise RuntimeError("interrupted")
    assert sorted(p.name for p in (tmp_path / "run").iterdir()) == before
    assert _same(SimulationResult.load(tmp_path / "run"), two_runs[0])
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_multi_level_run_replaces_a_single_level_run(tmp_path):
    """`simulate active --assist 0,0.6` into a folder holding a one-level run leaves no stale timeseries."""
    out = tmp_path / "out"
    base = [
        "simulate",
        "active",
        "--params",
        "plle-sim",
        "--duration",
        "2",
        "--settle",
        "0",
        "--no-plots",
    ]
    assert main([*base, "--assist", "0.3", "--out", str(out)]) == 0
    assert (out / "timeseries.csv").is_file()
    assert main([*base, "--assist", "0,0.6", "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert names == {"assist_0", "assist_0.6", "metrics.json", MANIFEST}
    assert main([*base, "--assist", "0.3", "--out", str(out)]) == 0
    assert not (out / "assist_0").exists() and (out / "timeseries.csv").is_file()


def test_parameter_sets_cannot_be_mutated():
    """Legs, link arrays and the packaged tables are read-only."""
    params = parameter_set("boy10")
    with pytest.raises(TypeError):
        params.legs["right"] = params.legs["left"]  # type: ignore[index]
    link = params.legs["right"].exo[2]
    with pytest.raises(ValueError, match="read-only"):
        link.com[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        link.inertia[0, 0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.name = "other"  # type: ignore[misc]
    row = read_table("dh_table2.csv")[0]
    with pytest.raises(TypeError):
        row["a"] = "1"  # type: ignore[index]


def test_urdf_of_a_modified_copy_reflects_the_copy():
    """A URDF built after building a modified copy of a set has the copy's numbers (cache by value)."""
    params = parameter_set("boy10")
    original = build_urdf(params, "exoskeleton")
    leg = params.legs["right"]
    thigh = leg.exo[2]
    moved = dataclasses.replace(thigh, com=thigh.com + np.array([0.0123, 0.0, 0.0]))
    exo = (*leg.exo[:2], moved, *leg.exo[3:])
    copy = dataclasses.replace(
        params, legs={"right": dataclasses.replace(leg, exo=exo), "left": params.legs["left"]}
    )
    changed = build_urdf(copy, "exoskeleton")
    assert changed != original
    assert build_urdf(params, "exoskeleton") == original
    equal = dataclasses.replace(params, legs=dict(params.legs))  # equal value, new object
    assert build_urdf(equal, "exoskeleton") == original


def test_memo_ties_values_to_their_owner_and_skips_large_ones():
    """A memo returns a value only for the owner it was stored with, freezes its arrays, and does not keep values above its byte budget."""
    from prlle_pin._frozen import Memo

    memo = Memo(size=2, max_bytes=1000)
    owner, other = object(), object()
    key = ("k", np.arange(3.0))
    stored = memo.put(key, owner, (np.zeros(4), 1.0))
    assert memo.get(("k", np.arange(3.0)), owner) is stored
    assert memo.get(key, other) is None
    assert memo.get(("k", np.arange(3.0) + 1e-12), owner) is None
    with pytest.raises(ValueError):
        stored[0][0] = 1.0
    big = memo.put(("big",), owner, (np.zeros(1000),))
    assert memo.get(("big",), owner) is None and big[0].flags.writeable
    for i in range(3):
        memo.put(("n", i), owner, (np.zeros(1),))
    assert memo.get(key, owner) is None  # the oldest entries went first


def test_timeseries_csv_is_the_csv_modules_text(tmp_path):
    """A saved timeseries.csv is byte for byte what Python's csv writer makes of the series (NaN included)."""
    import csv
    import io

    run = simulate_passive(params_for("plle-sim"), duration=2.0, walking=None)
    run.series["right.cop.x"] = np.full(len(run.t), np.nan)
    run.save(tmp_path / "run")
    names = list(run.series)
    buffer = io.StringIO(newline="")
    writer = csv.writer(buffer)
    writer.writerow(names)
    writer.writerows(np.column_stack([run.series[n] for n in names]).tolist())
    assert (tmp_path / "run" / "timeseries.csv").read_bytes() == buffer.getvalue().encode()
