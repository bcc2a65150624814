"""`prlle reproduce`: the report is generated from the runs, and the runs are saved beside it."""

import re

import numpy as np
import pytest

from prlle_pin.app.cli import main
from prlle_pin.results.metrics import rms_tracking_error_deg
from prlle_pin.sim.result import SimulationResult
from prlle_pin.studies.reproduce import Settings, plan
from prlle_pin.studies.sweep import RunSpec, run_specs


@pytest.fixture(scope="module")
def quick(quick_reproduction):
    """One quick reproduction (about 20 s; conftest.py's, shared with test_failures.py)."""
    return quick_reproduction


def _table5_ours(outcome):
    """The "ours" cells of Table 5, row by row."""
    return [row[3:] for row in outcome.tables["table5"].rows if row[2] == "ours"]


@pytest.mark.slow
def test_every_planned_run_is_saved_and_reloads(quick):
    """results/ holds one loadable SimulationResult per planned run."""
    out, outcome = quick
    names = [s.name for s in plan(Settings(quick=True))]
    assert sorted(p.name for p in (out / "results").iterdir()) == sorted(names)
    back = SimulationResult.load(out / "results" / "active-boy10-C0.3")
    assert back.metadata["assist"] == 0.3 and back.metadata["run"] == "active-boy10-C0.3"


@pytest.mark.slow
def test_report_numbers_come_from_the_saved_runs(quick):
    """Table 5's "ours" cells equal the RMS errors recomputed from the saved timeseries."""
    out, outcome = quick
    run = SimulationResult.load(out / "results" / "passive-coupled-disturbed")
    rms = rms_tracking_error_deg(run)
    first = _table5_ours(outcome)[0]  # right leg, coupled ("simscape")
    expected = [rms["right"][j] for j in ("hip_frontal", "hip_sagittal", "knee", "ankle")]
    np.testing.assert_allclose(first, expected, rtol=1e-12)
    md = (out / "report.md").read_text()
    assert f"{expected[2]:.4f}" in md


@pytest.mark.slow
def test_report_has_every_table_figure_and_erratum(quick):
    """report.md names Tables 5–9, links existing figures, and lists errata 1–9."""
    out, _ = quick
    md = (out / "report.md").read_text()
    for n in range(5, 10):
        assert f"Table {n}" in md
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(links) >= 10
    for link in links:
        assert (out / link).stat().st_size > 10_000
    for n in range(1, 10):
        assert re.search(rf"^- {n} \(", md, flags=re.M)


@pytest.mark.slow
def test_html_report_is_self_contained(quick):
    """report.html embeds every figure as a data URI and loads nothing from elsewhere."""
    out, _ = quick
    page = (out / "report.html").read_text()
    sources = re.findall(r'src="([^"]+)"', page)
    assert sources and all(s.startswith("data:image/png;base64,") for s in sources)
    assert "http://" not in page and "https://" not in page
    assert page.count("<table>") >= 7


@pytest.mark.slow
def test_cli_reproduce_with_another_gain_changes_the_report(quick, tmp_path, capsys):
    """`prlle reproduce --quick --parts passive --kp 16` prints wall times and changes Table 5's numbers."""
    out, _ = quick
    code = main(
        ["reproduce", "--quick", "--parts", "passive", "--kp", "16", "--out", str(tmp_path)]
    )
    printed = capsys.readouterr().out
    assert code == 0
    assert re.search(r"passive:\s+\d+\.\d+ s", printed)
    assert (tmp_path / "report.html").is_file()
    assert "K_p = 16" in (tmp_path / "report.md").read_text()
    for run in ("passive-coupled-disturbed", "passive-lumped-undisturbed"):
        ours = rms_tracking_error_deg(SimulationResult.load(out / "results" / run))
        theirs = rms_tracking_error_deg(SimulationResult.load(tmp_path / "results" / run))
        for side in ("right", "left"):
            for j in ("hip_frontal", "hip_sagittal", "knee", "ankle"):
                assert abs(ours[side][j] - theirs[side][j]) > 1e-4, (run, side, j)


def test_cli_reproduce_rejects_an_unknown_part(capsys):
    """An unknown --parts value is a one-line error naming the valid parts."""
    code = main(["reproduce", "--parts", "passive,everything", "--out", "/tmp/never"])
    assert code == 2
    assert "passive, active" in capsys.readouterr().err


SPECS = [
    RunSpec("a", "active", "plle-sim", {"assist": 0.3, "duration": 1.0, "plant": "lumped"}),
    RunSpec("b", "passive", "boy10", {"duration": 1.0}),
    RunSpec("c", "active", "girl8", {"assist": 0.6, "duration": 1.0, "plant": "lumped"}),
]


def _same(first, second):
    for (r1, _), (r2, _) in zip(first, second, strict=True):
        assert r1.metadata["run"] == r2.metadata["run"]
        for key in r1.series:
            np.testing.assert_array_equal(r1.series[key], r2.series[key])


def test_process_pool_gives_the_sequential_results_in_order():
    """Two worker processes return the same runs, bit for bit and in the order given."""
    _same(run_specs(SPECS), run_specs(SPECS, workers=2))


def test_dask_cluster_gives_the_sequential_results_in_order():
    """A local Dask cluster returns the same runs, bit for bit and in the order given."""
    _same(run_specs(SPECS), run_specs(SPECS, workers=1, scheduler="dask"))


def test_sweep_rejects_duplicate_names_and_unknown_scenarios():
    """Run names must be unique and scenarios known; both errors name the field."""
    from prlle_pin.errors import ParameterError

    with pytest.raises(ParameterError, match="specs"):
        run_specs([SPECS[0], SPECS[0]])
    with pytest.raises(ParameterError, match="scenario"):
        RunSpec("x", "sprint", "boy10")


def test_an_error_in_a_worker_process_arrives_as_itself():
    """A child the device cannot fit, run in a process pool, raises DeviceFitError with its fields."""
    from prlle_pin.errors import DeviceFitError
    from prlle_pin.model.anthropometry import Subject

    tall = Subject(12, "male", 1.70, 50.0, name="tall")
    specs = [SPECS[0], RunSpec("tall", "active", tall, {"assist": 0.3, "duration": 1.0})]
    with pytest.raises(DeviceFitError) as info:
        run_specs(specs, workers=2)
    assert info.value.field == "height" and info.value.high == 1.48
    assert "1.15–1.48 m" in str(info.value)
