"""Bad input is a named Python exception; the interpreter survives every one of them."""

import numpy as np
import pytest

import flexlink
from conftest import REPO

PAPER = REPO / "scenarios" / "paper_case3.toml"


@pytest.fixture
def scn():
    return flexlink.Scenario.from_toml(PAPER)


def test_invalid_scenarios_name_the_field():
    cases = [
        ("[ampc]\nnp = 1\nnc = 2\n", "ampc.np"),
        ("[ampc]\nbogus = 1\n", "bogus"),
        ("duration_s = [1.0\n", "line"),
        ("[plant]\nmodal_mass = -0.3\n", "plant.modal_mass"),
        ('[[ampc.constraint]]\noutput = "tip"\nmin = 1.0\nmax = 0.0\n', "ampc.constraint[0].min"),
        ('[controller]\nkind = "mpc"\n', "controller.kind"),
        ('[controller]\nkind = "lqr"\nkp = 1.0\n', "controller.kp"),
    ]
    for text, field in cases:
        with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
            flexlink.Scenario.from_toml(text)
    # A missing file is Python's own FileNotFoundError (with the path); a directory is
    # no scenario (ValueError).
    with pytest.raises(FileNotFoundError, match="no-such-file.toml"):
        flexlink.Scenario.from_toml(REPO / "no-such-file.toml")
    with pytest.raises(ValueError, match="not a regular file"):
        flexlink.Scenario.from_toml(REPO / "scenarios")


def test_set_refuses_unknown_keys_and_wrong_types(scn):
    with pytest.raises(ValueError, match="dampng_ratio"):
        scn.set("plant.dampng_ratio", 0.1)
    with pytest.raises(ValueError, match="np"):
        scn.set("ampc.np", 100.5)
    with pytest.raises(ValueError, match="np"):
        scn.set("ampc.np", "many")
    with pytest.raises(ValueError, match="type object is not a scenario value"):
        scn.set("ampc.np", object())
    with pytest.raises(ValueError, match="out of range"):
        scn.set("ampc.np", 2**80)


def test_arrays_are_checked_for_shape_and_finiteness(scn):
    plant = flexlink.Plant.from_scenario(scn)
    ctrl = flexlink.Controller.from_scenario(scn)
    bad_states = [
        [0.0, 0.0, 0.0],
        np.zeros((2, 2)),
        np.zeros(5),
        [0.0, np.nan, 0.0, 0.0],
        [0.0, 0.0, np.inf, 0.0],
        "abcd",
        None,
    ]
    for x in bad_states:
        with pytest.raises(ValueError, match="x"):
            plant.dynamics(x, 0.0)
        with pytest.raises(ValueError, match="x"):
            ctrl.step(0.0, x)
        with pytest.raises(ValueError, match="x"):
            plant.linearize(x, 0.0)
    with pytest.raises(ValueError, match="u"):
        plant.dynamics(np.zeros(4), float("nan"))
    with pytest.raises(ValueError, match="t"):
        ctrl.step(float("inf"), np.zeros(4))
    with pytest.raises(TypeError):
        plant.dynamics(np.zeros(4), "one")
    # Other dtypes and lists are converted, not refused.
    assert plant.dynamics(np.zeros(4, dtype=np.int32), 1.0).shape == (4,)
    assert ctrl.step(0.0, [0, 0, 0, 0]) == ctrl.last_command["u_nom"]
    # Non-contiguous views are read correctly.
    big = np.zeros((4, 2))
    assert plant.dynamics(big[:, 0], 1.0)[2] == plant.dynamics(np.zeros(4), 1.0)[2]


def test_a_failed_run_is_a_run_error_with_time_and_reason(scn):
    diverging = scn.set("plant.viscous_friction", 1e308)
    with pytest.raises(flexlink.RunError) as info:
        diverging.run()
    assert info.value.t_s == 0.0
    assert "t = 0" in str(info.value) and info.value.reason
    # The interpreter and the library still work.
    assert scn.set("duration_s", 0.1).run().metrics["max_abs_u"] > 0


def test_montecarlo_arguments_are_checked(scn):
    with pytest.raises(ValueError, match="vary"):
        flexlink.montecarlo(scn, vary={}, samples=2)
    with pytest.raises(ValueError, match="vary"):
        flexlink.montecarlo(scn, vary={"plant.rigid_inertia": 0.1}, samples=2)
    with pytest.raises(ValueError, match="samples"):
        flexlink.montecarlo(scn, vary={"plant.rigid_inertia": (0.1, 0.2)}, samples=0)
    with pytest.raises(ValueError, match="rigid_inertya"):
        flexlink.montecarlo(scn, vary={"plant.rigid_inertya": (0.1, 0.2)}, samples=2)
    with pytest.raises(ValueError, match="limit"):
        flexlink.montecarlo(scn, vary={"plant.rigid_inertia": (0.1, 0.2)}, samples=10**9)


def test_the_kernel_is_reported_and_a_malformed_pin_fails_the_import():
    import os
    import subprocess
    import sys

    assert flexlink.kernel() in ("avx2+fma", "portable")
    probe = "import flexlink; print(flexlink.kernel())"
    env = dict(os.environ, FLEXLINK_KERNEL="portable")
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "portable", out.stderr
    env["FLEXLINK_KERNEL"] = "turbo"
    out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True)
    assert out.returncode != 0
    assert "ValueError" in out.stderr and "FLEXLINK_KERNEL" in out.stderr
