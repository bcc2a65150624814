"""Actuator sizing: consistency with the saved time series, limit checks, energy balance."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from prlle_pin import Device, parameter_set
from prlle_pin.app.cli import main
from prlle_pin.naming import ACTUATED_JOINTS, JOINTS, SIDES
from prlle_pin.results.metrics import active_metrics
from prlle_pin.results.sizing import SIZING_QUANTITIES, actuator_sizing, run_device
from prlle_pin.sim.active import simulate_active
from prlle_pin.sim.result import SimulationResult

SETTLE = 2.0


@pytest.fixture(scope="module")
def run() -> SimulationResult:
    return simulate_active(parameter_set("boy10"), 0.6, duration=6.0)


def _with_knee(device: Device, **changes) -> Device:
    joints = list(device.joints)
    k = JOINTS.index("knee")
    joints[k] = replace(joints[k], actuator=replace(joints[k].actuator, **changes))
    return replace(device, joints=tuple(joints))


def test_sizing_is_in_active_metrics_for_every_actuated_joint(run):
    """metrics.json has actuator_sizing → side → each actuated joint → every quantity."""
    sizing = active_metrics(run, SETTLE).to_json()["actuator_sizing"]
    assert set(sizing) == set(SIDES)
    for side in SIDES:
        assert tuple(sizing[side]) == ACTUATED_JOINTS
        for joint in ACTUATED_JOINTS:
            assert tuple(sizing[side][joint]) == SIZING_QUANTITIES
            assert sizing[side][joint]["within_limits"] is True  # the paper's: no limits
            assert sizing[side][joint]["limiting"] == []


def test_sizing_agrees_with_timeseries_csv(run, tmp_path):
    """Peak torque, RMS torque and peak speed recomputed from timeseries.csv agree to 1e-9."""
    metrics = active_metrics(run, SETTLE).actuator_sizing
    run.save(tmp_path / "run")
    saved = SimulationResult.load(tmp_path / "run")
    keep = saved.t >= SETTLE
    for side in SIDES:
        for joint in ACTUATED_JOINTS:
            tau = saved.series[f"{side}.{joint}.tau_exo"][keep]
            v = saved.series[f"{side}.{joint}.v"][keep]
            m = metrics[side][joint]
            assert abs(m.peak_torque_nm - np.max(np.abs(tau))) <= 1e-9
            assert abs(m.rms_torque_nm - np.sqrt(np.mean(tau**2))) <= 1e-9
            assert abs(m.peak_speed_rad_s - np.max(np.abs(v))) <= 1e-9
            assert abs(m.peak_mechanical_power_w - np.max(np.abs(tau * v))) <= 1e-9
    # and the saved run's own device gives the same numbers
    again = actuator_sizing(saved, SETTLE)
    assert again["right"]["knee"].peak_torque_nm == pytest.approx(
        metrics["right"]["knee"].peak_torque_nm, abs=1e-9
    )


@pytest.mark.parametrize(
    ("limit", "measured", "name"),
    [
        ("peak_torque", "peak_torque_nm", "peak_torque"),
        ("continuous_torque", "rms_torque_nm", "continuous_torque"),
        ("max_speed", "peak_speed_rad_s", "max_speed"),
    ],
)
def test_within_limits_flips_just_below_the_measured_value(run, limit, measured, name):
    """A limit 1e-6 above the measured value passes; 1e-6 below it fails and is named."""
    value = getattr(actuator_sizing(run, SETTLE)["right"]["knee"], measured)
    for factor, ok in ((1 + 1e-6), True), ((1 - 1e-6), False):
        changes = {limit: value * factor}
        if limit == "continuous_torque":
            changes["peak_torque"] = 1e3
        if limit == "peak_torque":
            changes["continuous_torque"] = value * factor
        device = _with_knee(run_device(run), **changes)
        knee = actuator_sizing(run, SETTLE, device)["right"]["knee"]
        assert knee.within_limits is ok
        assert (name in knee.limiting) is not ok


def test_voltage_limit_is_named_when_the_supply_is_too_low(run):
    """With a supply below the back-EMF plus R·I the run needs, supply_voltage is limiting."""
    knee = actuator_sizing(run, SETTLE)["right"]["knee"]
    spec = run_device(run).joint("knee").actuator
    e = spec.electrical(run.series["right.knee.tau_exo"], run.series["right.knee.v"])
    keep = run.t >= SETTLE
    needed = float(np.max(np.abs((0.0707 * e["motor_speed"] + 0.422 * e["current"])[keep])))
    low = _with_knee(
        run_device(run), supply_voltage=0.9 * needed, speed_constant=60 / (2 * np.pi * 0.0707)
    )
    high = _with_knee(low, supply_voltage=1.1 * needed)
    assert "supply_voltage" in actuator_sizing(run, SETTLE, low)["right"]["knee"].limiting
    assert actuator_sizing(run, SETTLE, high)["right"]["knee"].within_limits
    assert knee.within_limits


def test_energy_per_stride_bounds_the_net_and_the_mechanical_work(run):
    """Positive electrical energy ≥ net energy ≥ net mechanical work per stride (losses ≥ 0)."""
    knee = actuator_sizing(run, SETTLE)["right"]["knee"]
    keep = run.t >= SETTLE
    t = run.t[keep]
    p = (run.series["right.knee.tau_exo"] * run.series["right.knee.v"])[keep]
    work = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t))) / ((t[-1] - t[0]) / 10.0)
    assert knee.energy_per_stride_j >= knee.net_energy_per_stride_j >= work - 1e-9
    assert knee.rms_copper_loss_w > 0.0


def test_cli_writes_sizing_and_the_torque_speed_figure(tmp_path, capsys):
    """simulate active writes actuator_sizing per level, a torque–speed figure per run and Figure 7's panels."""
    out = tmp_path / "run"
    code = main(
        ["simulate", "active", "--subject", "girl8", "--assist", "0,0.5", "--duration", "1.5",
         "--settle", "0", "--out", str(out)]
    )  # fmt: skip
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("0", "0.5"):
        assert "knee" in metrics["levels"][key]["actuator_sizing"]["right"]
        assert (out / f"assist_{key}" / "fig8_torque_speed.png").stat().st_size > 1000
    zero = metrics["levels"]["0"]["actuator_sizing"]["right"]["knee"]
    assert zero["peak_torque_nm"] == 0.0  # no assist: the motors deliver nothing
    for panel in ("fig7A_child_torques", "fig7B_actuator_torques", "fig7C_brace_forces"):
        assert (out / f"{panel}.png").stat().st_size > 10_000


def test_columns_for_a_population_table(run):
    """ActuatorSizing.columns gives {side}.{joint}.{quantity} for every actuated joint."""
    cols = actuator_sizing(run, SETTLE).columns()
    assert len(cols) == len(SIDES) * len(ACTUATED_JOINTS) * len(SIZING_QUANTITIES)
    assert cols["left.ankle.within_limits"] is True and cols["right.knee.limiting"] == ""


def test_tidy_rows_hold_the_sizing(run):
    """ActiveMetrics.rows carries each sizing number once, equal to the table's value."""
    metrics = active_metrics(run, SETTLE)
    rows = [r for r in metrics.rows() if r.metric == "actuator_sizing.rms_torque_nm"]
    assert len(rows) == len(SIDES) * len(ACTUATED_JOINTS)
    knee = next(r for r in rows if r.side == "right" and r.item == "knee")
    assert knee.value == metrics.actuator_sizing["right"]["knee"].rms_torque_nm
