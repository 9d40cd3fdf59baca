"""Validation always ends at the FMI door (issue 38): for the units of every shipped
scenario, every Real parameter set to ±1e-300, ±1e300, ±f64::MAX and 5e-324 before
fmi2ExitInitializationMode comes back within the time limit — fmi2OK (and then a step
that returns a status), or fmi2Error with a logged reason that names the parameter (by
its FMI name, or the scenario key it stands for). One child process per unit, killed at
its limit, so that a hang is a failed test."""

import json
import pathlib
import subprocess
import sys
import textwrap

import pytest
from fmpy import read_model_description

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = sorted((REPO / "scenarios").glob("*.toml")) + [REPO / "scenarios/compare/base.toml"]
VALUES = [1e-300, -1e-300, 1e300, -1e300, sys.float_info.max, -sys.float_info.max, 5e-324]
LIMIT_S = 5.0  # per case, as the other doors' tests

CHILD = textwrap.dedent(
    """
    import json, sys, time
    from fmpy.fmi1 import FMICallException
    from ctypes import byref
    from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE,
                           fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE, free)

    directory, ident, guid, params, values, limit = json.loads(sys.argv[1])
    messages = []

    def logger(env, name, status, category, message):
        messages.append(message.decode(errors="replace"))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

    failures, refused, stepped = [], 0, 0
    for name, vr in params:
        for value in values:
            del messages[:]
            u = FMU2Slave(guid=guid, unzipDirectory=directory, modelIdentifier=ident,
                          instanceName="u")
            start = time.monotonic()
            u.instantiate(callbacks=callbacks)
            try:
                u.setupExperiment(startTime=0.0)
                u.enterInitializationMode()
                u.setReal([vr], [value])
                u.exitInitializationMode()
                try:
                    u.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
                except FMICallException:
                    pass  # a hostile parameter may fail its step, with a status
                stepped += 1
            except FMICallException:
                refused += 1
                said = " ".join(messages)
                if name not in said and name.rstrip("0123456789_") not in said:
                    failures.append(f"{name} = {value!r}: the refusal does not name it: {said}")
            elapsed = time.monotonic() - start
            if elapsed > limit:
                failures.append(f"{name} = {value!r}: took {elapsed:.1f} s")
            u.freeInstance()
    print(json.dumps({"failures": failures, "refused": refused, "stepped": stepped}))
    """
)


def real_parameters(fmu):
    md = read_model_description(fmu)
    params = [(v.name, v.valueReference) for v in md.modelVariables
              if v.causality == "parameter" and v.type == "Real"]
    return md, params


@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda p: p.name)
def test_every_hostile_parameter_is_refused_by_name_or_steps(scenario, cli, tmp_path):
    packed = subprocess.run([cli, "fmu", str(scenario), "--out", str(tmp_path / "fmu")],
                            capture_output=True, text=True)
    if packed.returncode == 2:
        # A scenario the FMI units cannot carry is refused at packing, by name.
        assert "fmu" in packed.stderr.lower() or "fmi" in packed.stderr.lower(), packed.stderr
        pytest.skip(f"not packable as FMI units: {packed.stderr.strip()[:200]}")
    assert packed.returncode == 0, packed.stderr
    totals = {"refused": 0, "stepped": 0}
    for unit in ["plant", "controller"]:
        fmu = tmp_path / "fmu" / f"flexlink_{unit}.fmu"
        md, params = real_parameters(str(fmu))
        directory = tmp_path / unit
        import shutil
        shutil.unpack_archive(str(fmu), directory, "zip")
        args = [str(directory), md.coSimulation.modelIdentifier, md.guid, params, VALUES, LIMIT_S]
        done = subprocess.run([sys.executable, "-c", CHILD, json.dumps(args)],
                              capture_output=True, text=True,
                              timeout=LIMIT_S * len(params) * len(VALUES) + 60)
        assert done.returncode == 0, done.stderr[-4000:]
        report = json.loads(done.stdout.strip().splitlines()[-1])
        assert report["failures"] == [], f"{unit}:\n" + "\n".join(report["failures"][:40])
        totals["refused"] += report["refused"]
        totals["stepped"] += report["stepped"]
    assert totals["refused"] > 0, totals
