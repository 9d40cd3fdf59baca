"""The bindings against the CLI (same code, same numbers) and against independent truths:
the appendix equations, central differences, a closed loop written in Python."""

import json
import subprocess
import threading

import numpy as np
import pytest

import flexlink
from conftest import REPO, SCENARIOS


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_run_metrics_equal_the_cli_metrics_json(path, cli, tmp_path):
    out = tmp_path / "out"
    subprocess.run([cli, "run", str(path), "--out", str(out), "--no-plots"], check=True,
                   capture_output=True)
    want = json.loads((out / "metrics.json").read_text())
    got = flexlink.Scenario.from_toml(path).run().metrics
    # The same code on the same input: equal, not close.
    assert got == want


def test_compare_nominal_adds_the_deviations(cli, tmp_path):
    path = REPO / "scenarios" / "robust_disturbed.toml"
    out = tmp_path / "out"
    subprocess.run([cli, "run", str(path), "--out", str(out), "--no-plots", "--compare-nominal"],
                   check=True, capture_output=True)
    res = flexlink.Scenario.from_toml(path).run(compare_nominal=True)
    assert res.metrics == json.loads((out / "metrics.json").read_text())
    assert res.nominal is not None and len(res.nominal) == len(res)


def test_arrays_have_the_documented_shapes():
    res = flexlink.Scenario.from_toml(REPO / "scenarios" / "paper_case3.toml").run()
    n = len(res)
    assert n == 10001
    for name in ["t", "theta", "q", "u", "u_nom", "u_ism", "s", "tip_deflection", "slack"]:
        a = getattr(res, name)
        assert a.dtype == np.float64 and a.shape == (n,), name
    assert res.states.shape == (n, 4)
    assert res.state_names == ["theta", "q", "theta_dot", "q_dot"]
    np.testing.assert_array_equal(res.states[:, 0], res.theta)
    np.testing.assert_array_equal(res.states[:, 1], res.q)
    np.testing.assert_array_equal(res.u, res.u_nom + res.u_ism)
    assert res.t[1] == pytest.approx(0.001)


def test_states_columns_follow_trajectory_csv_for_several_modes(cli, tmp_path):
    text = 'duration_s = 0.5\n[plant]\npreset = "beam"\n[plant.beam]\nmodes = 3\n[ampc]\nnp = 500\n'
    scn_path = tmp_path / "s.toml"
    scn_path.write_text(text)
    out = tmp_path / "out"
    subprocess.run([cli, "run", str(scn_path), "--out", str(out), "--no-plots"], check=True,
                   capture_output=True)
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    res = flexlink.Scenario.from_toml(scn_path).run()
    states_in_csv = [h for h in header if h in res.state_names]
    assert states_in_csv == res.state_names
    assert len(res.state_names) == 8


def test_to_pandas_has_the_trajectory_columns():
    pd = pytest.importorskip("pandas")
    res = flexlink.Scenario.from_toml(REPO / "scenarios" / "paper_case1.toml").run()
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == len(res)
    assert list(df.columns[:5]) == ["t", "theta", "q", "theta_dot", "q_dot"]
    np.testing.assert_array_equal(df["u"].to_numpy(), res.u)


def test_to_pandas_without_pandas_says_what_to_install(monkeypatch):
    import sys

    res = flexlink.Scenario.from_toml(REPO / "scenarios" / "paper_case1.toml").run()
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="pip install pandas"):
        res.to_pandas()


def test_set_returns_a_new_validated_scenario(cli, tmp_path):
    base = flexlink.Scenario.from_toml(REPO / "scenarios" / "paper_case3.toml")
    short = base.set("ampc.np", 500).set("duration_s", 2.0)
    assert base.duration_s == 10.0 and short.duration_s == 2.0
    # The same as the CLI's --set on the same keys.
    out = tmp_path / "out"
    subprocess.run([cli, "sweep", str(REPO / "scenarios" / "paper_case3.toml"),
                    "--set", "ampc.np=500", "--set", "duration_s=2.0", "--out", str(out)],
                   check=True, capture_output=True)
    row = (out / "sweep.csv").read_text().splitlines()[1].split(",")
    m = short.run().metrics
    assert float(row[-2]) == m["max_abs_u"]


def rk4(plant, x, u, dt):
    k1 = plant.dynamics(x, u)
    k2 = plant.dynamics(x + 0.5 * dt * k1, u)
    k3 = plant.dynamics(x + 0.5 * dt * k2, u)
    k4 = plant.dynamics(x + dt * k3, u)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def test_a_closed_loop_written_in_python_reproduces_run():
    scn = flexlink.Scenario.from_toml(REPO / "scenarios" / "paper_case3.toml")
    plant = flexlink.Plant.from_scenario(scn)
    ctrl = flexlink.Controller.from_scenario(scn)
    dt, x = scn.step_s, np.array(scn.initial_state)
    theta, q = [], []
    for k in range(scn.n_steps + 1):
        theta.append(x[0])
        q.append(x[1])
        u = ctrl.step(k * dt, x)
        x = rk4(plant, x, u, dt)
    res = scn.run()
    # The same controller and integrator: only the rounding of the two RK4s differs.
    assert np.max(np.abs(np.array(theta) - res.theta)) < 1e-9
    assert np.max(np.abs(np.array(q) - res.q)) < 1e-9
    assert ctrl.last_command["u_ism"] == 0.0


@pytest.mark.parametrize("kind", ["lqr", "pd", "shaped-pd"])
def test_a_baseline_controller_in_a_python_loop_reproduces_run(kind):
    scn = flexlink.Scenario.from_toml(f'duration_s = 2.0\n[controller]\nkind = "{kind}"\n')
    plant = flexlink.Plant.from_scenario(scn)
    ctrl = flexlink.Controller.from_scenario(scn)
    dt, x = scn.step_s, np.array(scn.initial_state)
    theta = []
    for k in range(scn.n_steps + 1):
        theta.append(x[0])
        x = rk4(plant, x, ctrl.step(k * dt, x), dt)
    res = scn.run()
    assert np.max(np.abs(np.array(theta) - res.theta)) < 1e-9
    assert res.metrics["max_abs_tip_m"] > 0.0


def test_reset_starts_the_controller_over():
    scn = flexlink.Scenario.from_toml(REPO / "scenarios" / "robust_stismc_eq35.toml")
    ctrl = flexlink.Controller.from_scenario(scn)
    x = np.array(scn.initial_state)
    first = [ctrl.step(k * scn.step_s, x + 0.01 * k) for k in range(5)]
    ctrl.reset()
    again = [ctrl.step(k * scn.step_s, x + 0.01 * k) for k in range(5)]
    assert first == again
    assert set(ctrl.last_command) >= {"u_nom", "u_ism", "s"}


def test_dynamics_of_the_paper_preset_are_the_appendix_equations():
    xi = 0.045
    plant = flexlink.Plant.paper(damping_ratio=xi)
    rng = np.random.default_rng(7)
    alpha_m, k, m22, c = 0.95, 22.94, 0.2783, 0.1162
    omega = np.sqrt(k / m22)
    for _ in range(20):
        th, q, thd, qd = rng.uniform(-1, 1, 4) * [3.0, 0.1, 2.0, 1.0]
        u = rng.uniform(-2, 2)
        M = np.array([[0.13 + 0.2783 * q**2, c], [c, m22]])
        h = np.array([0.5566 * q * qd * thd, -0.2783 * q * thd**2])
        Hd = np.diag([alpha_m, 2 * xi * m22 * omega])
        K = np.diag([0.0, k])
        acc = np.linalg.solve(M, np.array([u, 0.0]) - Hd @ [thd, qd] - h - K @ [th, q])
        want = np.array([thd, qd, *acc])
        got = plant.dynamics([th, q, thd, qd], u)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("modes", [1, 3])
def test_linearize_matches_central_differences(modes):
    if modes == 1:
        plant = flexlink.Plant.paper()
    else:
        scn = flexlink.Scenario.from_toml('[plant]\npreset = "beam"\n[plant.beam]\nmodes = 3\n')
        plant = flexlink.Plant.from_scenario(scn)
    n = plant.n_states
    rng = np.random.default_rng(3)
    for _ in range(10):
        x = rng.uniform(-1, 1, n) * np.r_[1.0, [0.05] * (n // 2 - 1), 1.0, [0.5] * (n // 2 - 1)]
        u = rng.uniform(-2, 2)
        A, B = plant.linearize(x, u)
        assert A.shape == (n, n) and B.shape == (n, 1)
        h = 1e-6
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            fd = (plant.dynamics(x + e, u) - plant.dynamics(x - e, u)) / (2 * h)
            # Central differences: truncation h^2 |f'''| ~ 1e-12 and rounding eps |f| / h
            # ~ 1e-10 relative to the column's scale.
            scale = 1.0 + np.max(np.abs(A[:, j]))
            np.testing.assert_allclose(A[:, j], fd, atol=1e-7 * scale)
        fd_u = (plant.dynamics(x, u + 1e-6) - plant.dynamics(x, u - 1e-6)) / 2e-6
        np.testing.assert_allclose(B[:, 0], fd_u, atol=1e-7 * (1 + np.max(np.abs(B))))


def test_energy_and_tip_deflection():
    plant = flexlink.Plant.paper()
    x = np.array([0.3, 0.02, 0.0, 0.0])
    # At rest the energy is the elastic 1/2 k q^2.
    assert plant.energy(x) == pytest.approx(0.5 * 22.94 * 0.02**2, rel=1e-12)
    # One mode: w(L) = phi(L) q, and phi(L) follows from two points.
    assert plant.tip_deflection(2 * x) == pytest.approx(2 * plant.tip_deflection(x), rel=1e-15)
    assert plant.tip_deflection([0.3, 0.0, 0.0, 0.0]) == 0.0


def test_run_releases_the_gil():
    scn = flexlink.Scenario.from_toml(REPO / "scenarios" / "paper_case3.toml")
    counter = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            counter[0] += 1

    t = threading.Thread(target=spin)
    t.start()
    try:
        before = counter[0]
        scn.run()
        during = counter[0] - before
    finally:
        stop.set()
        t.join()
    # With the GIL held for the whole run the other thread could not count at all.
    assert during > 0


def test_type_stubs_describe_the_real_module():
    import ast
    import pathlib

    stub = pathlib.Path(flexlink.__file__).with_name("__init__.pyi")
    tree = ast.parse(stub.read_text())
    classes = [n for n in tree.body if isinstance(n, ast.ClassDef)]
    assert {c.name for c in classes} >= {"Scenario", "RunResult", "Plant", "Controller"}
    for c in classes:
        runtime = getattr(flexlink, c.name)
        for item in c.body:
            if isinstance(item, ast.FunctionDef):
                assert hasattr(runtime, item.name), f"{c.name}.{item.name} is in the stub only"
            if isinstance(item, ast.AnnAssign):
                continue
        assert runtime.__doc__, c.name
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert all(hasattr(flexlink, f) for f in functions)
