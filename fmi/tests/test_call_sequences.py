"""Random legal and illegal orders of the FMI entry points, with wrong arguments, called
through ctypes as a careless importer would: every call returns a defined status, an
fmi2Error comes with a logged reason, and the host process never crashes. Seeded; each
batch runs in a child process so that a crash fails the test instead of pytest.
`FLEXLINK_FUZZ_SEED=N` shifts every seed by N, for a fresh run beside CI's fixed one."""

import os
import shutil
import subprocess
import sys
import textwrap

import pytest
from fmpy import read_model_description

BATCHES = 6
SEED_OFFSET = int(os.environ.get("FLEXLINK_FUZZ_SEED", "0"))
CALLS = 400

CHILD = r"""
import ctypes, math, pathlib, random, sys

rng = random.Random({seed})
directory = pathlib.Path({directory!r})
lib = ctypes.CDLL(str(next(directory.glob("binaries/*/*.so"))))
GUID = {guid!r}.encode()
URI = (directory / "resources").as_uri().encode()
N_VARS = {n_vars}

LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int,
                          ctypes.c_char_p, ctypes.c_char_p)
messages = []
@LOGGER
def logger(env, name, status, category, message):
    messages.append((status, message.decode(errors="replace")))

class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocate", ctypes.c_void_p), ("free", ctypes.c_void_p),
                ("step_finished", ctypes.c_void_p), ("env", ctypes.c_void_p)]
callbacks = Callbacks(logger, None, None, None, None)

lib.fmi2Instantiate.restype = ctypes.c_void_p
lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                ctypes.c_char_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
for name in ["fmi2SetupExperiment", "fmi2EnterInitializationMode",
             "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2DoStep",
             "fmi2GetReal", "fmi2SetReal", "fmi2GetInteger", "fmi2SetInteger"]:
    getattr(lib, name).restype = ctypes.c_int
lib.fmi2SetupExperiment.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_double,
                                    ctypes.c_double, ctypes.c_int, ctypes.c_double]
lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
for name in ["fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
             "fmi2Reset"]:
    getattr(lib, name).argtypes = [ctypes.c_void_p]
lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
lib.fmi2FreeInstance.restype = None
for name in ["fmi2GetReal", "fmi2SetReal", "fmi2GetInteger", "fmi2SetInteger"]:
    getattr(lib, name).argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                                   ctypes.c_void_p]

VALUES = [0.0, 1e-3, 1.0, -1.0, 0.13, 1e300, -1e300, float("nan"), float("inf"), 5.0]
instances, freed = [], []

def component():
    pool = instances + freed + [None]
    return rng.choice(pool) if pool else None

def vrs():
    n = rng.choice([0, 1, 2, 3])
    refs = (ctypes.c_uint * max(n, 1))(*[rng.choice([0, 1, 5, N_VARS - 1, N_VARS, 10**6])
                                          for _ in range(max(n, 1))])
    return refs, n

def real_values(n):
    return (ctypes.c_double * max(n, 1))(*[rng.choice(VALUES) for _ in range(max(n, 1))])

def call():
    c = component()
    live = c in instances
    k = rng.randrange(12)
    if k == 0 and len(instances) < 4:
        guid = rng.choice([GUID, GUID, b"{{00000000-0000-0000-0000-000000000000}}", None])
        cb = rng.choice([ctypes.addressof(callbacks), ctypes.addressof(callbacks), None])
        new = lib.fmi2Instantiate(b"u", rng.choice([1, 1, 0, 7]), guid, URI, cb, 0, 0)
        if new:
            instances.append(new)
        return "instantiate", None, live
    if k == 1:
        return "setup", lib.fmi2SetupExperiment(c, 0, 0.0, rng.choice([0.0, 0.0, 1.0]), 0, 0.0), live
    if k == 2:
        return "enter", lib.fmi2EnterInitializationMode(c), live
    if k == 3:
        return "exit", lib.fmi2ExitInitializationMode(c), live
    if k == 4:
        t = rng.choice([0.0, 0.001, 0.002, 5.0, -3.0, float("nan")])
        return "step", lib.fmi2DoStep(c, t, rng.choice([0.001, 0.002, 0.0, -1.0, 1e9]), 1), live
    if k == 5:
        refs, n = vrs()
        out = (ctypes.c_double * max(n, 1))()
        return "getReal", lib.fmi2GetReal(c, refs if rng.random() < 0.9 else None, n, out), live
    if k == 6:
        refs, n = vrs()
        return "setReal", lib.fmi2SetReal(c, refs, n, real_values(n)), live
    if k == 7:
        refs, n = vrs()
        out = (ctypes.c_int * max(n, 1))()
        return "getInteger", lib.fmi2GetInteger(c, refs, n, out), live
    if k == 8:
        refs, n = vrs()
        vals = (ctypes.c_int * max(n, 1))(*[rng.choice([0, 1, -1, 10**9]) for _ in range(max(n, 1))])
        return "setInteger", lib.fmi2SetInteger(c, refs, n, vals), live
    if k == 9:
        return "terminate", lib.fmi2Terminate(c), live
    if k == 10:
        return "reset", lib.fmi2Reset(c), live
    if c is not None and rng.random() < 0.5:
        lib.fmi2FreeInstance(c)          # freed, and maybe again later
        if c in instances:
            instances.remove(c)
            freed.append(c)
    return "free", None, live

for i in range({calls}):
    before = len(messages)
    what, status, live = call()
    if status is None:
        continue
    if status not in (0, 1, 3):
        print(f"call {{i}} {{what}}: undefined status {{status}}"); sys.exit(3)
    # An error of a live instance says why (a freed or unknown one has no logger left).
    if status == 3 and live and len(messages) == before:
        print(f"call {{i}} {{what}}: fmi2Error without a logged reason"); sys.exit(4)
print(f"done {{len(messages)}} messages", flush=True)
"""


def test_random_call_orders_never_crash_the_host(units, tmp_path):
    for b in range(BATCHES):
        fmu = units[b % 2]
        directory = tmp_path / f"u{b}"
        shutil.unpack_archive(fmu, directory, "zip")
        md = read_model_description(fmu)
        code = CHILD.format(seed=SEED_OFFSET + b, directory=str(directory), guid=md.guid,
                            n_vars=len(md.modelVariables), calls=CALLS)
        p = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                           text=True, timeout=120)
        assert p.returncode == 0 and "done" in p.stdout, \
            f"batch {b} (seed {SEED_OFFSET + b}): exit {p.returncode}\n{p.stdout[-1500:]}\n{p.stderr[-1500:]}"
