"""FMI timing any importer gets right: the controller unit's command depends directly on
its inputs at the same communication point (declared in <ModelStructure>), so a
Gauss–Seidel master (plant outputs -> controller inputs -> read u -> plant input, then
both doStep) reproduces `flexlink run`, and a fixed-step Jacobi master (every unit steps
on the values of the previous exchange) reproduces `flexlink run` with
`[controller] delay_samples = 1`. On the Quanser rig in volts, whose units exchange the
rig's channels (encoder, strain) rather than the state."""

import csv
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description

from conftest import REPO
from test_fmu import open_unit as open_raw, start

QUANSER = REPO / "scenarios" / "quanser_rfl.toml"


def units_of(packager, scenario, out):
    subprocess.run([packager, "--out", str(out), str(scenario)], check=True, capture_output=True)
    return out / "flexlink_plant.fmu", out / "flexlink_controller.fmu"


def open_unit(path, name, tmp_path):
    unit, refs = open_raw(str(path), name, tmp_path)
    start(unit)
    return unit, refs, read_model_description(str(path))


def run_u(cli, scenario_text, tmp_path, name):
    path = tmp_path / f"{name}.toml"
    path.write_text(scenario_text)
    out = tmp_path / name
    subprocess.run([cli, "run", str(path), "--out", str(out), "--no-plots"], check=True,
                   capture_output=True)
    with open(out / "trajectory.csv") as f:
        return np.array([float(r["u"]) for r in csv.DictReader(f)])


def master(units, tmp_path, order, steps):
    plant, p, _ = open_unit(units[0], "plant", tmp_path / order)
    ctrl, c, md = open_unit(units[1], "controller", tmp_path / order)
    channels = [v.name for v in md.modelVariables if v.causality == "input"]
    assert channels == ["encoder", "strain"]
    y_refs, u_in = [p[n] for n in channels], p["u_v"]
    h, us = 0.002, []
    u_prev = 0.0  # the controller's output before any exchange (its start value)
    for k in range(steps + 1):
        t = k * h
        y = plant.getReal(y_refs)
        ctrl.setReal([c[n] for n in channels], y)
        if order == "gauss-seidel":
            u = ctrl.getReal([c["u"]])[0]  # the command for y(t_k), now
            plant.setReal([u_in], [u])
            ctrl.doStep(t, h)
            plant.doStep(t, h)
            us.append(u)
        else:  # Jacobi: both step on the previous exchange, then exchange
            plant.setReal([u_in], [u_prev])
            ctrl.doStep(t, h)
            plant.doStep(t, h)
            us.append(u_prev)
            u_prev = ctrl.getReal([c["u"]])[0]
    for unit in (plant, ctrl):
        unit.terminate()
        unit.freeInstance()
    return np.array(us)


@pytest.fixture(scope="module")
def quanser_units(packager, tmp_path_factory):
    return units_of(packager, QUANSER, tmp_path_factory.mktemp("q") / "fmus")


def test_the_controller_declares_its_direct_dependency_on_the_channels(quanser_units):
    md = read_model_description(str(quanser_units[1]))
    index = {v.name: i + 1 for i, v in enumerate(md.modelVariables)}
    outputs = {md.modelVariables[o.variable.valueReference].name if False else o.variable.name: o
               for o in md.outputs}
    deps = sorted(index[d.name] for d in outputs["u"].dependencies)
    assert deps == [index["encoder"], index["strain"]]
    u = next(v for v in md.modelVariables if v.name == "u")
    assert u.unit == "V"
    plant = read_model_description(str(quanser_units[0]))
    assert {v.name: v.causality for v in plant.modelVariables}["u_v"] == "input"


@pytest.mark.parametrize("order,delay", [("gauss-seidel", 0), ("jacobi", 1)])
def test_each_master_order_reproduces_run_with_its_delay(quanser_units, cli, tmp_path, order,
                                                          delay):
    steps = 600
    text = QUANSER.read_text().replace("duration_s = 5.0", "duration_s = 1.2")
    text += f"\n[controller]\ndelay_samples = {delay}\n"
    want = run_u(cli, text, tmp_path, f"run{delay}")
    assert len(want) == steps + 1
    got = master(quanser_units, tmp_path, order, steps)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_an_input_changed_after_its_command_was_read_is_refused(quanser_units, tmp_path):
    ctrl, c, _ = open_unit(quanser_units[1], "controller", tmp_path / "refuse")
    ctrl.setReal([c["encoder"], c["strain"]], [0.01, 0.0])
    first = ctrl.getReal([c["u"]])[0]
    assert ctrl.getReal([c["u"]])[0] == first  # read again: the same command
    ctrl.setReal([c["encoder"]], [0.01])  # the same value: fine
    with pytest.raises(Exception):
        ctrl.setReal([c["encoder"]], [0.02])
