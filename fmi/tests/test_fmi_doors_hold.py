"""Calls the FMI standard leaves undefined, made safe anyway (as the Reference FMUs do):
each case once crashed the host, hung, or answered fmi2OK; each runs in a child
process, so that a crash is a failed test, not a dead pytest."""

import shutil
import subprocess
import sys
import textwrap

import pytest
from fmpy import read_model_description


def unpacked(fmu, tmp_path, name):
    target = tmp_path / name
    shutil.unpack_archive(fmu, target, "zip")
    md = read_model_description(fmu)
    return str(target), md.guid, md.coSimulation.modelIdentifier


def in_child(code, timeout=60):
    p = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                       text=True, timeout=timeout)
    return p.returncode, p.stdout + p.stderr


PRELUDE = """
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave
    def unit(guid):
        return FMU2Slave(guid=guid, unzipDirectory={dir!r}, modelIdentifier={ident!r},
                         instanceName="u")
    def start(u):                            # through initialization: ready to step
        u.setupExperiment(startTime=0.0)
        u.enterInitializationMode()
        u.exitInitializationMode()
    def refused(call):
        try:
            call()
        except Exception:                    # FMICallException, or instantiate's own
            return True
        return False
"""


def run(fmu, tmp_path, body, name="u"):
    directory, guid, ident = unpacked(fmu, tmp_path, name)
    code = textwrap.dedent(PRELUDE.format(dir=directory, ident=ident)) + \
        f"GUID = {guid!r}\n" + textwrap.dedent(body)
    return in_child(code)


def test_a_wrong_guid_is_refused_with_the_reason(units, tmp_path):
    for wrong in ["{00000000-0000-0000-0000-000000000000}", "other"]:
        code, out = run(units[0], tmp_path, f"""
            u = unit({wrong!r})
            assert refused(u.instantiate)
            print("refused")
        """, name=f"g{len(wrong)}")
        assert code == 0 and "refused" in out, out
        assert "fmuGUID" in out, out
    # The other unit's GUID is another description: refused too.
    other = read_model_description(units[1]).guid
    code, out = run(units[0], tmp_path, f"""
        u = unit({other!r})
        assert refused(u.instantiate)
        print("refused")
    """, name="other")
    assert code == 0 and "refused" in out, out


def test_freeing_twice_and_calls_after_free_do_not_crash(units, tmp_path):
    code, out = run(units[0], tmp_path, """
        u = unit(GUID)
        u.instantiate()
        start(u)
        component = u.component
        u.fmi2FreeInstance(component)
        u.fmi2FreeInstance(component)              # a double free: ignored
        assert refused(lambda: u.fmi2DoStep(component, 0.0, 0.001, 1))   # a freed instance
        assert refused(lambda: u.fmi2Terminate(component))
        u.freeLibrary()
        print("survived")
    """)
    assert code == 0 and "survived" in out, (code, out)


def test_an_error_leaves_only_reset_terminate_or_free(units, tmp_path):
    code, out = run(units[1], tmp_path, """
        u = unit(GUID)
        u.instantiate()
        start(u)
        assert refused(lambda: u.doStep(0.0, 0.002))      # not the controller's step
        # Failed: the next (legal-looking) step is refused too, not computed from a
        # half-done one.
        assert refused(lambda: u.doStep(0.0, 0.001))
        u.reset()
        start(u)
        u.doStep(0.0, 0.001)
        u.terminate()
        u.freeInstance()
        print("ok")
    """)
    assert code == 0 and "ok" in out, (code, out)


def test_the_communication_point_must_follow_the_last_step(units, tmp_path):
    code, out = run(units[0], tmp_path, """
        u = unit(GUID)
        u.instantiate()
        start(u)
        u.doStep(0.0, 0.001)
        u.doStep(0.001, 0.001)
        assert refused(lambda: u.doStep(5.0, 0.001))       # a jump ahead
        u.reset()
        start(u)
        assert refused(lambda: u.doStep(-3.0, 0.001))      # back in time
        u.freeInstance()
        print("ok")
    """)
    assert code == 0 and "ok" in out, (code, out)
    assert "currentCommunicationPoint" in out, out


def test_null_callbacks_are_refused(units, tmp_path):
    directory, guid, ident = unpacked(units[0], tmp_path, "null")
    code, out = in_child(f"""
        import ctypes, pathlib
        lib = ctypes.CDLL(str(next(pathlib.Path({directory!r}).glob("binaries/*/*.so"))))
        lib.fmi2Instantiate.restype = ctypes.c_void_p
        uri = pathlib.Path({directory!r}, "resources").as_uri().encode()
        c = lib.fmi2Instantiate(b"u", 1, {guid.encode()!r}, uri, None, 0, 0)
        assert c is None, c
        print("refused")
    """)
    assert code == 0 and "refused" in out, (code, out)
