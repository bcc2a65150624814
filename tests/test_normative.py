"""Normative children's gait: packaged data, stride time, the normative trajectory and the CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from prlle_pin import InertiaRepairWarning, parameter_set
from prlle_pin.app.cli import main
from prlle_pin.errors import ParameterError
from prlle_pin.naming import JOINTS, SIDES
from prlle_pin.sim import normative as nd
from prlle_pin.sim.gait import GaitTrajectory
from prlle_pin.sim.passive import simulate_passive

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "schwartz2008"


def test_packaged_curves_have_the_data_grid_and_known_landmarks():
    """Every curve has 51 points on the 2 % grid; free-speed peak knee flexion and ankle moment are the data's."""
    for speed in nd.SPEEDS:
        for curve in (*nd.angles(speed).values(), *nd.ground_force(speed).values()):
            assert curve.shape == nd.PERCENT.shape
    knee = nd.angles("free")["knee_flexion"]
    assert 55.0 < knee.max() < 65.0  # peak swing knee flexion ≈ 60°
    ankle, _ = nd.moments("free")["ankle_plantarflexion"]
    assert 1.1 < ankle.max() < 1.35 and 40 <= nd.PERCENT[np.argmax(ankle)] <= 54
    assert nd.foot_off("free") == pytest.approx(0.59)


def test_packaged_tables_equal_the_shared_reference():
    """The package's copies hold the shared reference's numbers exactly (skips without it)."""
    if not SHARED.is_dir():
        pytest.skip("../shared/reference/schwartz2008 is not available")
    import csv

    with open(SHARED / "joint_angles_deg.csv", encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if r["quantity"] == "Knee Flex/Extension"]
    free = sorted(
        (float(r["percent_cycle"]), float(r["mean"])) for r in rows if r["speed"] == "Free"
    )
    np.testing.assert_array_equal(nd.angles("free")["knee_flexion"], [m for _, m in free])


def test_stride_time_follows_hof_scaling():
    """T = 2/(ĉ√(g/L)): about 1.0 s for boy10 at free speed, ∝ √L, and longer at slower speeds."""
    length = parameter_set("boy10").subject.leg_length
    t = nd.stride_time("free", length)
    assert t == pytest.approx(2.0 / (0.564795 * math.sqrt(9.81 / length)), rel=1e-12)
    assert 0.95 < t < 1.05
    assert nd.stride_time("free", 4 * length) == pytest.approx(2 * t, rel=1e-12)
    times = [nd.stride_time(s, length) for s in nd.SPEEDS]
    assert all(a > b for a, b in zip(times, times[1:], strict=False))
    with pytest.raises(ParameterError, match="speed"):
        nd.stride_time("jog", length)


def test_published_set_uses_thigh_plus_shank_links():
    """A published set's leg length is its thigh plus shank link lengths."""
    with pytest.warns(InertiaRepairWarning):  # the published link-1 repair
        params = parameter_set("plle-sim")
    leg = params.leg("right")
    assert nd.leg_length(params) == pytest.approx(leg.lengths[2] + leg.lengths[3])


def test_normative_gait_is_periodic_smooth_and_left_is_half_a_cycle_later():
    """q, q̇, q̈ repeat after T, the left leg's clinical knee equals the right's half a cycle earlier, and q̇ is q's derivative."""
    gait = GaitTrajectory.normative("free", "boy10")
    period = gait.period
    t = np.linspace(0.0, period, 401)
    for side in SIDES:
        a, b = gait.desired(t, side), gait.desired(t + period, side)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_allclose(x, y, atol=1e-9)
        q, v, _ = a
        h = 1e-6
        dq = (gait.desired(t + h, side)[0] - gait.desired(t - h, side)[0]) / (2 * h)
        np.testing.assert_allclose(dq, v, atol=1e-5)
    k = JOINTS.index("knee")
    right = gait.desired(t, "right")[0][:, k]
    left = gait.desired(t + period / 2, "left")[0][:, k]
    np.testing.assert_allclose(left, -right, atol=1e-12)  # knee flexion is −θ right, +θ left


def test_normative_gait_passes_through_the_data():
    """At the data's grid points the right knee and ankle are the data's mean curves (clinical signs)."""
    gait = GaitTrajectory.normative("slow", 0.8)
    data = nd.angles("slow")
    pct = nd.PERCENT[1:-1]
    q = np.degrees(gait.desired(gait.period * pct / 100.0, "right")[0])
    np.testing.assert_allclose(-q[:, JOINTS.index("knee")], data["knee_flexion"][1:-1], atol=1e-9)
    np.testing.assert_allclose(
        q[:, JOINTS.index("ankle")], data["ankle_dorsiflexion"][1:-1], atol=1e-9
    )


def test_cli_normative_gait_defaults_to_twelve_strides(tmp_path):
    """``--gait normative:free`` runs twelve of the child's strides, metrics over the last ten."""
    out = tmp_path / "run"
    assert (
        main(
            [
                "simulate",
                "active",
                "--subject",
                "girl8",
                "--gait",
                "normative:fast",
                "--assist",
                "0.3",
                "--plant",
                "lumped",
                "--no-plots",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    meta = json.loads((out / "metadata.json").read_text())
    period = GaitTrajectory.normative("fast", "girl8").period
    assert meta["duration"] == pytest.approx(12 * period)
    assert "normative" in meta["gait"]


def test_cli_rejects_an_unknown_speed(capsys):
    """An unknown speed class exits 2 naming the field and the allowed classes."""
    status = main(["simulate", "passive", "--gait", "normative:jog", "--out", "/tmp/never"])
    assert status == 2
    err = capsys.readouterr().err
    assert "speed" in err and "very_fast" in err


def test_paper_gait_run_is_unchanged_by_the_new_defaults(tmp_path):
    """Without --gait the passive CLI still simulates 30 s of the paper's gait."""
    out = tmp_path / "run"
    assert (
        main(["simulate", "passive", "--params", "plle-sim", "--no-plots", "--out", str(out)]) == 0
    )
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["duration"] == 30.0 and "paper" in meta["gait"]


def test_normative_run_on_the_lumped_plant_tracks_the_gait():
    """A passive run of the normative gait converges to it (error after two strides below 0.5°)."""
    gait = GaitTrajectory.normative("free", "boy10")
    run = simulate_passive("boy10", gait=gait, duration=4 * gait.period, dt=0.002)
    late = run.t > 2 * gait.period
    for side in SIDES:
        err = run.joints(side, "q") - run.joints(side, "q_desired")
        assert np.degrees(np.abs(err[late]).max()) < 0.5


def test_sweep_takes_a_normative_gait_with_each_childs_stride(tmp_path):
    """``prlle sweep --gait normative:free`` runs each child at its own stride time (12 strides)."""
    out = tmp_path / "sweep"
    status = main(
        [
            "sweep",
            "--subjects",
            "girl8",
            "--assist",
            "0.3",
            "--plant",
            "lumped",
            "--gait",
            "normative:free",
            "--no-plots",
            "--save-runs",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    meta = json.loads((out / "runs" / "girl8-C0.3" / "metadata.json").read_text())
    assert meta["duration"] == pytest.approx(12 * GaitTrajectory.normative("free", "girl8").period)
    assert meta["walking"]["ground"] is True


def test_view_plays_a_normative_gait(monkeypatch):
    """``prlle view --gait normative:slow`` hands the viewer a passive run of three strides."""
    import prlle_pin.app.viewer as viewer

    seen = {}

    def fake_serve(params, *, result=None, **kwargs):
        seen["result"], seen["params"] = result, params

    monkeypatch.setattr(viewer, "serve", fake_serve)
    assert main(["view", "--subject", "boy10", "--gait", "normative:slow"]) == 0
    run = seen["result"]
    period = GaitTrajectory.normative("slow", "boy10").period
    assert run.t[-1] == pytest.approx(3 * period, abs=0.005)
    assert "normative" in run.metadata["gait"]
