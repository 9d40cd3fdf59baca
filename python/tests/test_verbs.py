"""The verbs every door has, against the CLI: sweep, Scenario.get, Monte Carlo ranges as
the CLI writes them, every trajectory column as an attribute, FileNotFoundError."""

import csv
import io
import subprocess

import numpy as np
import pytest

import flexlink
from conftest import REPO

CASE3 = REPO / "scenarios" / "paper_case3.toml"


def test_sweep_equals_the_cli_sweep_csv(cli, tmp_path):
    out = tmp_path / "sweep"
    subprocess.run([cli, "sweep", str(CASE3), "--set", "plant.damping_ratio=0.02,0.045",
                    "--set", "ampc.np=100,200", "--out", str(out)], check=True,
                   capture_output=True)
    want = (out / "sweep.csv").read_text()
    got = flexlink.sweep(CASE3, set={"plant.damping_ratio": [0.02, 0.045], "ampc.np": [100, 200]})
    assert got.equals(flexlink._frame(want))
    # The CLI's text form of the values gives the same table.
    again = flexlink.sweep([CASE3], set={"plant.damping_ratio": "0.02,0.045",
                                          "ampc.np": "100,200"})
    assert again.equals(got)
    with pytest.raises(ValueError, match="set"):
        flexlink.sweep(CASE3, set={})
    with pytest.raises(ValueError, match="no_such"):
        flexlink.sweep(CASE3, set={"ampc.no_such": [1]})


def test_get_reads_what_the_scenario_writes():
    scn = flexlink.Scenario.from_toml(CASE3)
    assert scn.get("ampc.np") == 2000
    assert scn.get("name") == scn.name
    weights = scn.get("ampc.q_weights")
    assert isinstance(weights, list) and scn.get("ampc.q_weights[1]") == weights[1]
    assert scn.set("ampc.np", 500).get("ampc.np") == 500
    with pytest.raises(KeyError, match="ampc.no_such"):
        scn.get("ampc.no_such")
    with pytest.raises(KeyError):
        scn.get("ampc.q_weights[9]")
    with pytest.raises(ValueError, match="whole number"):
        scn.get("ampc.q_weights[x]")


def test_montecarlo_takes_the_cli_range_text(cli, tmp_path):
    scn = flexlink.Scenario.from_toml(CASE3).set("duration_s", 1.0)
    by_pair = flexlink.montecarlo(scn, {"plant.rigid_inertia": (0.104, 0.156)}, samples=4)
    by_pct = flexlink.montecarlo(scn, {"plant.rigid_inertia": "0.13+-20%"}, samples=4)
    by_dots = flexlink.montecarlo(scn, {"plant.rigid_inertia": "0.104..0.156"}, samples=4)
    assert by_dots.equals(by_pair)
    # 0.13 +- 20 % is 0.104..0.156 up to the rounding of 0.13 * 0.8 and 0.13 * 1.2.
    assert np.allclose(by_pct["plant.rigid_inertia"], by_pair["plant.rigid_inertia"],
                       rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match="plant.rigid_inertia"):
        flexlink.montecarlo(scn, {"plant.rigid_inertia": "0.13+-x%"}, samples=2)


def test_every_trajectory_column_is_an_attribute(cli, tmp_path):
    out = tmp_path / "run"
    subprocess.run([cli, "run", str(CASE3), "--out", str(out), "--no-plots"], check=True,
                   capture_output=True)
    rows = list(csv.reader(io.StringIO((out / "trajectory.csv").read_text())))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    res = flexlink.Scenario.from_toml(CASE3).run()
    assert res.columns == header
    for i, name in enumerate(header):
        # The CSV holds the shortest text that reads back to the same float: equal.
        assert np.array_equal(getattr(res, name), body[:, i]), name
    assert res.units["theta_dot"][0] == "rad/s" and res.units["q"][0] == "m"
    with pytest.raises(AttributeError, match="theta_dot"):
        res.no_such_column


def test_estimates_are_attributes_with_an_estimator():
    scn = flexlink.Scenario.from_toml(CASE3).set("duration_s", 0.5).set("estimator", {"kind": "ekf"})
    res = scn.run()
    for name in ["theta_hat", "q_hat", "theta_dot_hat", "q_dot_hat"]:
        assert name in res.columns and len(getattr(res, name)) == len(res)
    # The filter tracks the hub angle it measures: the encoder's noise is 1e-4 rad (the
    # default), so an error of 1e-2 rad (100 sigma) would be a filter that lost the hub.
    assert np.max(np.abs(res.theta_hat - res.theta)) < 1e-2


def test_a_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        flexlink.Scenario.from_toml(tmp_path / "nope.toml")
    with pytest.raises(FileNotFoundError):
        flexlink.Scenario.from_toml(str(tmp_path / "nope.toml"))
