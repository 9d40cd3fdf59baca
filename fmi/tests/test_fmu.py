"""The FMI units checked by FMPy, an importer flexlink did not write: the model
descriptions, each unit alone against the CLI, the documented master loop against
`flexlink run`, the lifecycle, and bad calls."""

import csv
import shutil
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import REPO

CASE3 = REPO / "scenarios" / "paper_case3.toml"


def read_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def test_units_validate_and_declare_their_variables_with_units(units):
    plant, controller = units
    assert validate_fmu(plant) == []
    assert validate_fmu(controller) == []
    md = read_model_description(plant)
    v = {x.name: x for x in md.modelVariables}
    assert v["tau"].causality == "input" and v["tau"].unit == "N.m"
    for name in ["theta", "q", "theta_dot", "q_dot", "tip_deflection"]:
        assert v[name].causality == "output", name
    assert v["theta"].unit == "rad" and v["tip_deflection"].unit == "m"
    for name in ["rigid_inertia", "coupling", "modal_mass", "stiffness", "viscous_friction",
                 "damping_ratio", "theta0"]:
        assert v[name].causality == "parameter", name
    assert float(v["rigid_inertia"].start) == 0.13 and float(v["damping_ratio"].start) == 0.045
    assert md.coSimulation.canHandleVariableCommunicationStepSize
    assert md.defaultExperiment.stepSize == "0.001"
    mc = read_model_description(controller)
    c = {x.name: x for x in mc.modelVariables}
    for name in ["theta", "q", "theta_dot", "q_dot"]:
        assert c[name].causality == "input"
    for name in ["u", "u_nom", "u_ism", "s"]:
        assert c[name].causality == "output"
    assert c["np"].type == "Integer" and int(c["np"].start) == 2000
    for name in ["nc", "q_theta", "q_q1", "r", "theta_ref"]:
        assert c[name].causality == "parameter", name
    assert not mc.coSimulation.canHandleVariableCommunicationStepSize
    assert md.guid != mc.guid


def test_plant_alone_equals_flexlink_simulate(units, cli, tmp_path):
    out = tmp_path / "sim"
    subprocess.run([cli, "simulate", "--torque-step", "0.5", "--duration", "2", "--step", "0.001",
                    "--out", str(out), "--no-plots"], check=True, capture_output=True)
    want = read_csv(out / "trajectory.csv")
    got = simulate_fmu(units[0], stop_time=2.0, step_size=0.001, output_interval=0.001,
                       start_values={"tau": 0.5})
    for name in ["theta", "q", "theta_dot", "q_dot", "tip_deflection"]:
        # The same RK4 steps of the same model: rounding only.
        np.testing.assert_allclose(got[name], want[name], rtol=0, atol=1e-12, err_msg=name)
    # A communication step of 10 samples: 10 internal RK4 steps, the same trajectory.
    coarse = simulate_fmu(units[0], stop_time=2.0, output_interval=0.01,
                          start_values={"tau": 0.5})
    np.testing.assert_allclose(coarse["theta"], want["theta"][::10], rtol=0, atol=1e-12)


def test_controller_alone_runs_with_a_fixed_input(units):
    got = simulate_fmu(units[1], stop_time=0.05, output_interval=0.001,
                       start_values={"theta": 0.3, "q_dot": 0.01})
    assert np.all(np.isfinite(got["u"])) and np.any(got["u"] != 0.0)
    np.testing.assert_array_equal(got["u"], got["u_nom"] + got["u_ism"])


def open_unit(path, name, tmp_path):
    md = read_model_description(path)
    unzipped = shutil.unpack_archive(path, tmp_path / name, "zip") or tmp_path / name
    unit = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped),
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    refs = {v.name: v.valueReference for v in md.modelVariables}
    return unit, refs


def start(unit, reals=None, ints=None, refs=None):
    unit.instantiate()
    unit.setupExperiment(startTime=0.0)
    unit.enterInitializationMode()
    for name, value in (reals or {}).items():
        unit.setReal([refs[name]], [value])
    for name, value in (ints or {}).items():
        unit.setInteger([refs[name]], [value])
    unit.exitInitializationMode()


def master_loop(plant_fmu, controller_fmu, tmp_path, steps, controller_ints=None):
    """The documented connection: per step h = step_s, controller inputs <- plant
    outputs at t_k, controller doStep, u -> plant tau, plant doStep."""
    plant, p = open_unit(plant_fmu, "plant", tmp_path)
    ctrl, c = open_unit(controller_fmu, "controller", tmp_path)
    start(plant, refs=p)
    start(ctrl, ints=controller_ints, refs=c)
    names = ["theta", "q", "theta_dot", "q_dot"]
    pv, cv = [p[n] for n in names], [c[n] for n in names]
    h, t = 0.001, 0.0
    log = {"theta": [], "q": [], "u": []}
    for k in range(steps + 1):
        t = k * h
        x = plant.getReal(pv)
        log["theta"].append(x[0])
        log["q"].append(x[1])
        ctrl.setReal(cv, x)
        ctrl.doStep(t, h)
        u = ctrl.getReal([c["u"]])[0]
        log["u"].append(u)
        plant.setReal([p["tau"]], [u])
        plant.doStep(t, h)
    for unit in (plant, ctrl):
        unit.terminate()
        unit.freeInstance()
    return {k: np.array(v) for k, v in log.items()}


def run_cli(cli, text, tmp_path, name):
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    out = tmp_path / name
    subprocess.run([cli, "run", str(path), "--out", str(out), "--no-plots"], check=True,
                   capture_output=True)
    return read_csv(out / "trajectory.csv")


def test_master_loop_over_both_units_equals_flexlink_run(units, cli, tmp_path):
    got = master_loop(*units, tmp_path / "a", 10_000)
    want = run_cli(cli, CASE3.read_text(), tmp_path, "case3")
    # The same controller and the same RK4 steps; the CSV is printed exactly.
    np.testing.assert_allclose(got["theta"], want["theta"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(got["q"], want["q"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(got["u"], want["u"], rtol=0, atol=1e-9)


def test_a_tuning_parameter_set_through_fmi_equals_the_changed_scenario(units, cli, tmp_path):
    got = master_loop(*units, tmp_path / "b", 3000, controller_ints={"np": 500})
    text = CASE3.read_text().replace("np = 2000", "np = 500").replace("duration_s = 10.0",
                                                                      "duration_s = 3.0")
    want = run_cli(cli, text, tmp_path, "np500")
    np.testing.assert_allclose(got["theta"], want["theta"], rtol=0, atol=1e-9)
    default = run_cli(cli, CASE3.read_text().replace("duration_s = 10.0", "duration_s = 3.0"),
                      tmp_path, "np2000")
    assert np.max(np.abs(default["theta"] - want["theta"])) > 1e-3, "np must matter"


def test_a_baseline_controller_unit_equals_its_flexlink_run(packager, cli, tmp_path):
    # An input-shaped PD: no AMPC tuning is declared, the scenario's gains are used.
    text = "name = \"shaped pd\"\nduration_s = 3.0\n[controller]\nkind = \"shaped-pd\"\n"
    scenario = tmp_path / "shaped.toml"
    scenario.write_text(text)
    out = tmp_path / "fmus"
    subprocess.run([packager, str(scenario), "--out", str(out)], check=True, capture_output=True)
    controller = str(out / "flexlink_controller.fmu")
    names = {v.name for v in read_model_description(controller).modelVariables}
    assert "np" not in names and "theta_ref" in names
    got = master_loop(str(out / "flexlink_plant.fmu"), controller, tmp_path / "c", 3000)
    want = run_cli(cli, text, tmp_path, "shaped")
    np.testing.assert_allclose(got["theta"], want["theta"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(got["u"], want["u"], rtol=0, atol=1e-9)


def test_lifecycle_in_legal_orders_and_two_instances_side_by_side(units, tmp_path):
    plant_a, p = open_unit(units[0], "a", tmp_path)
    plant_b, _ = open_unit(units[0], "b", tmp_path)
    start(plant_a, refs=p, reals={"rigid_inertia": 0.13})
    start(plant_b, refs=p, reals={"rigid_inertia": 0.26})
    for unit in (plant_a, plant_b):
        unit.setReal([p["tau"]], [1.0])
        unit.doStep(0.0, 0.1)
    theta_a = plant_a.getReal([p["theta"]])[0]
    theta_b = plant_b.getReal([p["theta"]])[0]
    assert theta_a > theta_b > 0, "twice the inertia accelerates less"
    # Reset: back to instantiated, parameters at their start values, then again.
    plant_b.reset()
    plant_b.setupExperiment(startTime=0.0)
    plant_b.enterInitializationMode()
    plant_b.exitInitializationMode()
    plant_b.setReal([p["tau"]], [1.0])
    plant_b.doStep(0.0, 0.1)
    assert plant_b.getReal([p["theta"]])[0] == theta_a
    for unit in (plant_a, plant_b):
        unit.terminate()
        unit.reset()
        unit.freeInstance()


def test_bad_calls_are_errors_with_a_logged_reason(units, tmp_path, capfd):
    plant, p = open_unit(units[0], "p", tmp_path)
    plant.instantiate()
    plant.setupExperiment(startTime=0.0)
    plant.enterInitializationMode()
    plant.setReal([p["rigid_inertia"]], [-1.0])
    with pytest.raises(FMICallException):
        plant.exitInitializationMode()
    assert "rigid_inertia" in capfd.readouterr().out
    plant.reset()
    start(plant, refs=p)
    with pytest.raises(FMICallException):
        plant.setReal([p["tau"]], [float("nan")])
    assert "finite" in capfd.readouterr().out
    with pytest.raises(FMICallException):
        plant.setReal([p["theta"]], [1.0])
    with pytest.raises(FMICallException):
        plant.setReal([p["stiffness"]], [1.0])
    with pytest.raises(FMICallException):
        plant.getReal([10_000])
    plant.freeInstance()

    ctrl, c = open_unit(units[1], "c", tmp_path)
    ctrl.instantiate()
    ctrl.setupExperiment(startTime=0.0)
    ctrl.enterInitializationMode()
    ctrl.setInteger([c["np"]], [1])
    with pytest.raises(FMICallException):
        ctrl.exitInitializationMode()
    assert "ampc.np" in capfd.readouterr().out
    ctrl.reset()
    start(ctrl, refs=c)
    with pytest.raises(FMICallException):
        ctrl.doStep(0.0, 0.002)
    assert "step_s" in capfd.readouterr().out
    with pytest.raises(FMICallException):
        ctrl.getInteger([c["u"]])
    ctrl.freeInstance()


def test_the_plant_unit_has_the_divergence_guard_of_run(units, tmp_path, capfd):
    # One stepper and one guard for `flexlink run` and the plant unit: an initial state
    # beyond the scenario's divergence_bound (1e3 by default) is refused at
    # initialization, and a state that leaves it during a step fails that step.
    plant, p = open_unit(units[0], "p", tmp_path)
    plant.instantiate()
    for state in ["theta0", "q0", "theta_dot0", "q_dot0"]:
        plant.setupExperiment(startTime=0.0)
        plant.enterInitializationMode()
        plant.setReal([p[state]], [1e300])
        with pytest.raises(FMICallException):
            plant.exitInitializationMode()
        assert "divergence bound" in capfd.readouterr().out, state
        plant.reset()
    # 1e6 N m on J = 0.13 kg m^2: theta passes 1e3 rad after about 16 ms.
    start(plant, reals={"tau": 1e6}, refs=p)
    with pytest.raises(FMICallException):
        for k in range(1000):
            plant.doStep(k * 1e-3, 1e-3)
    assert "divergence bound" in capfd.readouterr().out
    plant.freeInstance()


def test_fmu_files_are_reproducible(packager, tmp_path):
    for d in ("one", "two"):
        subprocess.run([packager, "--out", str(tmp_path / d), str(CASE3)], check=True,
                       capture_output=True)
    for name in ("flexlink_plant.fmu", "flexlink_controller.fmu"):
        assert (tmp_path / "one" / name).read_bytes() == (tmp_path / "two" / name).read_bytes()


def test_a_malformed_kernel_pin_fails_instantiation_with_the_reason(units, tmp_path, capfd,
                                                                   monkeypatch):
    monkeypatch.setenv("FLEXLINK_KERNEL", "turbo")
    plant, _ = open_unit(units[0], "k", tmp_path)
    with pytest.raises(Exception, match="instantiate"):
        plant.instantiate()
    assert "FLEXLINK_KERNEL" in capfd.readouterr().out
    monkeypatch.setenv("FLEXLINK_KERNEL", "portable")
    plant.instantiate()
    plant.freeInstance()


def test_the_adapted_keys_estimates_are_controller_outputs(packager, cli, tmp_path):
    """p_<key> and p_<key>_std of a controller unit that adapts keys are what `flexlink
    run` logs, sample for sample, when the unit reads that run's measurements."""
    payload = REPO / "scenarios" / "quanser_rfl_payload.toml"
    out = tmp_path / "fmus"
    subprocess.run([packager, str(payload), "--out", str(out)], check=True, capture_output=True)
    controller = str(out / "flexlink_controller.fmu")
    assert validate_fmu(controller) == []
    md = {v.name: v for v in read_model_description(controller).modelVariables}
    key = "p_plant.tip_mass_kg"
    assert md[key].causality == "output" and md[key].unit == "kg"
    assert md[key + "_std"].causality == "output"
    want = run_cli(cli, payload.read_text().replace("duration_s = 5.0", "duration_s = 1.0"),
                   tmp_path, "payload")
    ctrl, c = open_unit(controller, "controller", tmp_path / "u")
    start(ctrl, refs=c)
    h = 0.002
    for k in range(len(want["t"])):
        ctrl.setReal([c["encoder"], c["strain"]],
                     [want["y_encoder"][k], want["y_strain"][k]])
        ctrl.doStep(k * h, h)
        got, std = ctrl.getReal([c[key], c[key + "_std"]])
        # The same filter on the same doubles (the CSV prints them exactly).
        assert got == want[key][k] and std == want[key + "_std"][k], k
    ctrl.terminate()
    ctrl.freeInstance()
    # The estimate moved: the payload joined at 0.5 s.
    assert want[key][-1] > 0.03
