"""Hostile input at the Python door: each case once crashed, hung or answered wrongly
(issue "every door holds"); each is run where a crash cannot take pytest down with it."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import flexlink
from conftest import REPO

CASE3 = REPO / "scenarios" / "paper_case3.toml"
EQ34 = REPO / "scenarios" / "robust_stismc_eq34.toml"


def in_child(code, timeout=60):
    """Run `code` in a fresh interpreter; returns (exit code, stdout + stderr). A signal
    death is a negative exit code, a hang a TimeoutExpired."""
    p = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                       text=True, timeout=timeout)
    return p.returncode, p.stdout + p.stderr


@pytest.mark.parametrize("value", [
    "l = [1.0]; l.append(l); v = l",
    "v = [1.0]\nfor _ in range(10_000): v = [v]",
    "v = {}\nfor _ in range(100_000): v = {'a': v}",
])
def test_self_containing_and_deep_values_are_errors_not_crashes(value):
    code, out = in_child(f"""
        import flexlink
        scn = flexlink.Scenario.from_toml({str(CASE3)!r})
        exec({value!r})
        try:
            scn.set("ampc.q_weights", v)
        except ValueError as e:
            assert "nested deeper" in str(e), e
            print("refused")
    """)
    assert code == 0 and "refused" in out, (code, out)


def test_a_key_of_a_hundred_thousand_parts_is_refused():
    code, out = in_child(f"""
        import flexlink
        scn = flexlink.Scenario.from_toml({str(CASE3)!r})
        try:
            scn.set("a." * 100_000 + "b", 1.0)
        except ValueError as e:
            assert "longer than" in str(e) and len(str(e)) < 400, e
            print("refused")
    """)
    assert code == 0 and "refused" in out, (code, out)


def test_a_fifo_is_refused_at_once(tmp_path):
    fifo = tmp_path / "scenario.toml"
    os.mkfifo(fifo)
    code, out = in_child(f"""
        import flexlink
        try:
            flexlink.Scenario.from_toml({str(fifo)!r})
        except ValueError as e:
            assert "not a regular file" in str(e), e
            print("refused")
    """, timeout=20)
    assert code == 0 and "refused" in out, (code, out)


def test_the_cli_refuses_a_fifo_at_once(cli, tmp_path):
    fifo = tmp_path / "scenario.toml"
    os.mkfifo(fifo)
    for args in (["check", str(fifo)], ["run", str(fifo)], ["fmu", str(fifo), "--out",
                                                               str(tmp_path / "fmus")]):
        p = subprocess.run([cli, *args], capture_output=True, text=True, timeout=20,
                           cwd=tmp_path)
        assert p.returncode == 2 and "not a regular file" in p.stderr, (args, p.stderr)


def test_a_failed_step_refuses_every_step_until_reset():
    # Case 3's controller at an absurd state fails; before, the next sane step returned
    # 1.16e12 N m from the corrupted state.
    scn = flexlink.Scenario.from_toml(CASE3)
    ctrl = flexlink.Controller.from_scenario(scn)
    sane = [0.1, 0.0, 0.0, 0.0]
    fresh = flexlink.Controller.from_scenario(scn).step(0.0, sane)
    with pytest.raises(flexlink.RunError):
        ctrl.step(0.0, [0.0, 1e150, 1e150, 0.0])
    with pytest.raises(flexlink.RunError, match="reset"):
        ctrl.step(0.001, sane)
    ctrl.reset()
    assert ctrl.step(0.0, sane) == fresh


def test_a_failed_sliding_mode_step_refuses_too():
    scn = flexlink.Scenario.from_toml(EQ34)
    ctrl = flexlink.Controller.from_scenario(scn)
    with pytest.raises(flexlink.RunError):
        ctrl.step(0.0, [0.0, 1e150, 1e150, 1e150])
    with pytest.raises(flexlink.RunError, match="reset"):
        ctrl.step(0.001, [0.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("call", [
    lambda p: p.dynamics([0, 0, 0, 0], 1e308),
    lambda p: p.linearize([0, 0, 1e160, 0], 0),
    lambda p: p.energy([0, 1e300, 0, 0]),
    lambda p: p.tip_deflection([0, 1e308, 0, 0]) * 0 + p.energy([0, 0, 1e300, 1e300]),
])
def test_an_overflowing_result_is_an_error_not_inf(call):
    plant = flexlink.Plant.paper()
    with pytest.raises(ValueError, match="not finite|inf|nan|beyond"):
        call(plant)


def test_an_overflowing_damping_ratio_is_refused():
    with pytest.raises(ValueError, match="damping_ratio"):
        flexlink.Plant.paper(1e308)


def test_complex_input_is_refused():
    plant = flexlink.Plant.paper()
    with pytest.raises(ValueError, match="real"):
        plant.dynamics(np.array([0, 0, 0, 0], dtype=complex) + 1j, 0.0)
    with pytest.raises(ValueError, match="real"):
        plant.dynamics([0, 0, 1j, 0], 0.0)
    scn = flexlink.Scenario.from_toml(CASE3)
    with pytest.raises(ValueError, match="complex"):
        scn.set("ampc.r_weight", 1 + 2j)
    with pytest.raises(ValueError, match="complex"):
        scn.set("ampc.r_weight", np.complex128(1.0))


def test_numpy_scalars_are_the_python_values_they_stand_for():
    scn = flexlink.Scenario.from_toml(CASE3)
    assert scn.set("ampc.np", np.int64(500)).get("ampc.np") == 500
    assert scn.set("ampc.np", np.int32(500)).get("ampc.np") == 500
    assert scn.set("duration_s", np.float64(2.0)).get("duration_s") == 2.0
    with_bool = scn.set("ampc.constraint", [{"output": "tip", "max": 0.1, "soft": np.bool_(True)}])
    assert with_bool.get("ampc.constraint")[0]["soft"] is True


INTERRUPT_CHILD = """
import os, signal, sys, threading, time
# Python installs its KeyboardInterrupt handler only when SIGINT is not ignored at
# start-up; a child of a background job inherits it ignored. Ctrl-C at a terminal is
# what is being tested: restore it.
signal.signal(signal.SIGINT, signal.default_int_handler)
import flexlink
scn = flexlink.Scenario.from_toml({case!r}).set("duration_s", 3600.0)
sent = []
def interrupt():
    time.sleep(1.0)
    sent.append(time.monotonic())
    os.kill(os.getpid(), signal.SIGINT)
threading.Thread(target=interrupt, daemon=True).start()
try:
    {call}
    print("finished without interruption")
except KeyboardInterrupt:
    print(f"interrupted after {{time.monotonic() - sent[0]:.3f}} s")
"""


@pytest.mark.parametrize("call", [
    "scn.run()",
    'flexlink.montecarlo(scn, {"plant.rigid_inertia": "0.13+-10%"}, samples=8)',
])
def test_ctrl_c_stops_a_long_call(call):
    # A poll every 50 ms plus one step make 0.1 s; 2 s leaves room for a loaded machine
    # and is still far from the hour the call would take.
    code, out = in_child(INTERRUPT_CHILD.format(case=str(CASE3), call=call), timeout=60)
    assert code == 0 and "interrupted after" in out, (code, out)
    assert float(out.split("interrupted after ")[1].split()[0]) < 2.0, out


def test_a_forked_child_runs_studies_after_the_parent_did():
    code, out = in_child(f"""
        import multiprocessing as mp
        import flexlink
        scn = flexlink.Scenario.from_toml({str(CASE3)!r}).set("duration_s", 0.2)
        vary = {{"plant.rigid_inertia": (0.12, 0.14)}}
        parent = flexlink.montecarlo(scn, vary, samples=4)
        def child(q):
            q.put(flexlink.montecarlo(scn, vary, samples=4).equals(parent))
        ctx = mp.get_context("fork")
        q = ctx.Queue()
        p = ctx.Process(target=child, args=(q,))
        p.start()
        p.join(30)
        assert p.exitcode == 0 and q.get(timeout=1), p.exitcode
        print("forked ok")
    """, timeout=90)
    assert code == 0 and "forked ok" in out, (code, out)


class _Future:
    def __init__(self, value):
        self.value = value


class _Client:
    """A stand-in cluster that runs shards locally, then damages what it returns."""

    def __init__(self, damage):
        self.damage = damage

    def scheduler_info(self):
        return {"workers": {"a": {}, "b": {}}}

    def submit(self, fn, *args, pure=True):
        return _Future(fn(*args))

    def gather(self, futures):
        return self.damage([f.value for f in futures])


@pytest.mark.parametrize("damage, match", [
    (lambda parts: parts[:-1], "of"),
    (lambda parts: parts[::-1], "out of order"),
    (lambda parts: [(lo, hi, t.rsplit("\n", 2)[0] + "\n") for lo, hi, t in parts], "rows"),
])
def test_a_cluster_that_loses_or_reorders_shards_is_caught(damage, match):
    scn = flexlink.Scenario.from_toml(CASE3).set("duration_s", 0.1)
    vary = {"plant.rigid_inertia": (0.12, 0.14)}
    good = flexlink.montecarlo(scn, vary, samples=8, client=_Client(lambda p: p))
    assert good.equals(flexlink.montecarlo(scn, vary, samples=8))
    with pytest.raises(ValueError, match=match):
        flexlink.montecarlo(scn, vary, samples=8, client=_Client(damage))


def test_a_bad_client_or_shards_is_named():
    scn = flexlink.Scenario.from_toml(CASE3).set("duration_s", 0.1)
    vary = {"plant.rigid_inertia": (0.12, 0.14)}
    with pytest.raises(TypeError, match="client"):
        flexlink.montecarlo(scn, vary, samples=2, client=object())
    for shards in [0, -1, 1.5, "4", True]:
        with pytest.raises(ValueError, match="shards"):
            flexlink.montecarlo(scn, vary, samples=2, client=_Client(lambda p: p), shards=shards)
