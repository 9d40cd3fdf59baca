"""The rig's door from Python: Controller.step_measured fed what `flexlink run`'s
controller received (the y_* columns) gives `run`'s commands, for the Quanser rig in volts
and for a full-state scenario; its names, unit and refusals."""

import csv
import subprocess

import numpy as np
import pytest

import flexlink
from conftest import REPO

QUANSER = REPO / "scenarios" / "quanser_rfl.toml"
CASE3 = REPO / "scenarios" / "paper_case3.toml"


def trajectory(cli, scenario, tmp_path):
    out = tmp_path / "run"
    subprocess.run([cli, "run", str(scenario), "--out", str(out), "--no-plots"], check=True,
                   capture_output=True)
    with open(out / "trajectory.csv") as f:
        return list(csv.DictReader(f))


def test_step_measured_reproduces_run_on_the_quanser_rig(cli, tmp_path):
    rows = trajectory(cli, QUANSER, tmp_path)
    ctrl = flexlink.Controller.from_scenario(flexlink.Scenario.from_toml(QUANSER))
    assert ctrl.measurement_names == ["encoder", "strain"]
    assert ctrl.input_unit == "V"
    for row in rows:
        y = [float(row["y_encoder"]), float(row["y_strain"])]
        u = ctrl.step_measured(float(row["t"]), y)
        # The CSV holds shortest round-trip floats: equal means the same bits.
        assert u == float(row["u_v"]), row["t"]


def test_without_sensors_the_measurement_is_the_full_state(cli, tmp_path):
    rows = trajectory(cli, CASE3, tmp_path)[:500]
    scn = flexlink.Scenario.from_toml(CASE3)
    ctrl = flexlink.Controller.from_scenario(scn)
    assert ctrl.measurement_names == ["theta", "q", "theta_dot", "q_dot"]
    assert ctrl.input_unit == "N m"
    for row in rows:
        x = np.array([float(row[n]) for n in ctrl.measurement_names])
        assert ctrl.step_measured(float(row["t"]), x) == float(row["u_nm"])


def test_bad_measurements_are_value_errors_naming_y():
    ctrl = flexlink.Controller.from_scenario(flexlink.Scenario.from_toml(QUANSER))
    with pytest.raises(ValueError, match=r"`y` must have 2 entries"):
        ctrl.step_measured(0.0, [0.0])
    with pytest.raises(ValueError, match=r"`y\[1\]` is not finite"):
        ctrl.step_measured(0.0, [0.0, float("nan")])
    with pytest.raises(ValueError, match="`t`"):
        ctrl.step_measured(float("inf"), [0.0, 0.0])
    # One door per instance: the state door would read a second, separate stack.
    ctrl.step_measured(0.0, [0.0, 0.0])
    with pytest.raises(RuntimeError, match="reset"):
        ctrl.step(0.002, np.zeros(4))
    ctrl.reset()
    ctrl.step(0.0, np.zeros(4))


def test_the_rig_loop_example_moves_the_arm_45_degrees():
    import re
    import sys

    out = subprocess.run([sys.executable, str(REPO / "examples" / "rig_loop.py")],
                         check=True, capture_output=True, text=True).stdout
    hub, peak = map(float, re.search(r"hub at ([-\d.]+)°.*peak ([\d.]+) V", out).groups())
    assert abs(hub - 45.0) < 0.5 and 0.0 < peak <= 10.0, out


@pytest.mark.parametrize("door", ["step", "step_measured"])
def test_time_going_back_is_refused_naming_both_times_and_the_stack_steps_on(door):
    scn = flexlink.Scenario.from_toml(QUANSER)
    ctrl = flexlink.Controller.from_scenario(scn)
    n = (len(ctrl.measurement_names) if door == "step_measured"
         else flexlink.Plant.from_scenario(scn).n_states)
    step = getattr(ctrl, door)
    step(0.0, [0.0] * n)
    step(0.2, [0.0] * n)
    for t in (0.1, 0.2):
        with pytest.raises(ValueError, match=rf"t = {t} s.*t = 0\.2 s"):
            step(t, [0.0] * n)
    # A refusal, not a failure: the next sample steps.
    assert np.isfinite(step(0.202, [0.0] * n))


def test_the_adapted_keys_estimates_are_controller_parameters(cli, tmp_path):
    """`Controller.parameters` is what `flexlink run` logs as p_<key>, sample for sample."""
    payload = REPO / "scenarios" / "quanser_rfl_payload.toml"
    rows = trajectory(cli, payload, tmp_path)[:1000]
    ctrl = flexlink.Controller.from_scenario(flexlink.Scenario.from_toml(payload))
    assert ctrl.parameters == {"plant.tip_mass_kg": 0.0}
    for row in rows:
        ctrl.step_measured(float(row["t"]), [float(row["y_encoder"]), float(row["y_strain"])])
        assert ctrl.parameters["plant.tip_mass_kg"] == float(row["p_plant.tip_mass_kg"])
        assert ctrl.parameter_std["plant.tip_mass_kg"] == float(row["p_plant.tip_mass_kg_std"])
    without = flexlink.Controller.from_scenario(flexlink.Scenario.from_toml(QUANSER))
    assert without.parameters == {}


def test_reset_adaptation_is_a_scheduled_reset_at_that_sample(cli, tmp_path):
    """`Controller.reset_adaptation()` before the sample at 1.0 s gives what `flexlink run`
    logs with `adapt_reset_s = [1.0]`, bit for bit; without adapted keys it says False."""
    payload = (REPO / "scenarios" / "quanser_rfl_payload.toml").read_text()
    scheduled = tmp_path / "reset.toml"
    scheduled.write_text(payload.replace('adapt = ["plant.tip_mass_kg"]',
                                         'adapt = ["plant.tip_mass_kg"]\nadapt_reset_s = [1.0]'))
    rows = trajectory(cli, scheduled, tmp_path)[:1000]
    ctrl = flexlink.Controller.from_scenario(
        flexlink.Scenario.from_toml(REPO / "scenarios" / "quanser_rfl_payload.toml"))
    for row in rows:
        if float(row["t"]) == 1.0:
            assert ctrl.reset_adaptation() is True
        ctrl.step_measured(float(row["t"]), [float(row["y_encoder"]), float(row["y_strain"])])
        assert ctrl.parameters["plant.tip_mass_kg"] == float(row["p_plant.tip_mass_kg"])
        assert ctrl.parameter_std["plant.tip_mass_kg"] == float(row["p_plant.tip_mass_kg_std"])
    without = flexlink.Controller.from_scenario(flexlink.Scenario.from_toml(QUANSER))
    assert without.reset_adaptation() is False
