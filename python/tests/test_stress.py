"""Random probes of every public call, as a hostile user would make them: random types,
shapes, nesting and values, seeded so that a failure reproduces. They run in child
processes in batches; a batch must end by itself (no hang beyond its bound), with no
signal death, no Rust panic surfacing as `PanicException`, and no non-finite number
returned without an exception. The probe index is printed before each call, so that
a crash names the call that caused it. `FLEXLINK_FUZZ_SEED=N` shifts every seed by N, for
a fresh run beside CI's fixed one."""

import os
import subprocess
import sys
import textwrap

import pytest

from conftest import REPO

CASE3 = REPO / "scenarios" / "paper_case3.toml"
BATCHES = 8
SEED_OFFSET = int(os.environ.get("FLEXLINK_FUZZ_SEED", "0"))
PROBES = 60
# A probe is at most a short run (0.05 s simulated, ~10 ms) or a refused input; a batch
# of 60 takes a second or two. 120 s is a hang, on any machine.
BATCH_TIMEOUT_S = 120

CHILD = r"""
import math, random, sys
import numpy as np
import flexlink

rng = random.Random({seed})
short = flexlink.Scenario.from_toml({case!r}).set("duration_s", 0.05)
plant = flexlink.Plant.from_scenario(short)
ctrl = flexlink.Controller.from_scenario(short)

def selfref():
    l = [1.0]
    l.append(l)
    return l

def nested(depth):
    v = 1.0
    for _ in range(depth):
        v = [v] if rng.random() < 0.5 else {{"a": v}}
    return v

SCALARS = [None, True, False, 0, 1, -1, 2**70, -2**63, 0.5, -0.0, 1e-320, 1e308, -1e308,
           float("nan"), float("inf"), float("-inf"), 1 + 2j, "", "x", "1.0", "a.b", "[",
           "\n", b"bytes", object(), np.int64(7), np.float32(0.25), np.bool_(True),
           np.complex128(1j), np.float64("nan")]

def value(depth=0):
    r = rng.random()
    if r < 0.45 or depth > 3:
        return rng.choice(SCALARS)
    if r < 0.6:
        return [value(depth + 1) for _ in range(rng.randrange(0, 6))]
    if r < 0.7:
        return {{rng.choice(["a", "np", "kind", "", "theta_rad"]): value(depth + 1)
                for _ in range(rng.randrange(0, 4))}}
    if r < 0.8:
        shape = rng.choice([(), (0,), (4,), (3,), (5,), (2, 2), (4, 1), (1, 4)])
        dtype = rng.choice([np.float64, np.float32, np.int32, np.complex128, np.bool_, object])
        return np.zeros(shape, dtype=dtype) + rng.choice([0, 1, 1e308, float("nan")]) \
            if dtype is not object else np.empty(shape, dtype=object)
    if r < 0.85:
        return selfref()
    if r < 0.9:
        return nested(rng.randrange(10, 3000))
    if r < 0.95:
        return [rng.random() for _ in range(rng.choice([4, 100_000]))]
    return (value(depth + 1), value(depth + 1))

def key():
    return rng.choice(["ampc.np", "ampc.q_weights", "ampc.q_weights[1]", "plant.stiffness",
                       "reference.theta_rad", "duration_s", "estimator", "no.such", "", ".",
                       "a." * rng.randrange(1, 3000), "ampc.np[0]", "name", 7, None])

def state():
    return rng.choice([[0.0, 0.0, 0.0, 0.0], [0.1, 0.01, 0.0, 0.0], value()])

CALLS = [
    lambda: flexlink.Scenario.from_toml(value()),
    lambda: short.set(key(), value()),
    lambda: short.get(key()),
    lambda: short.set(key(), value()).run(),
    lambda: flexlink.Plant.paper(value()),
    lambda: plant.dynamics(state(), value()),
    lambda: plant.linearize(state(), value()),
    lambda: plant.energy(state()),
    lambda: plant.tip_deflection(state()),
    lambda: ctrl.step(value(), state()),
    lambda: ctrl.reset(),
    lambda: flexlink.Controller.from_scenario(value()),
    lambda: flexlink.montecarlo(short, value(), samples=rng.choice([1, 2, 0, -1, value()])),
    lambda: flexlink.sweep(short, set=value()),
    lambda: flexlink.compare(value(), value(), only=True),
]

def finite(result):
    if isinstance(result, float):
        return math.isfinite(result)
    if isinstance(result, np.ndarray) and result.dtype.kind == "f":
        return bool(np.isfinite(result).all())
    if isinstance(result, tuple):
        return all(finite(r) for r in result)
    return True

for i in range({probes}):
    call = rng.randrange(len(CALLS))
    print(f"probe {{i}} call {{call}}", flush=True)
    try:
        result = CALLS[call]()
    except Exception as e:
        if type(e).__name__ == "PanicException":
            print(f"PANIC in probe {{i}}: {{e}}", flush=True)
            sys.exit(3)
        continue
    if not finite(result):
        print(f"NON-FINITE result in probe {{i}}: {{result!r}}", flush=True)
        sys.exit(4)
print("all done", flush=True)
"""


@pytest.mark.parametrize("seed", range(SEED_OFFSET, SEED_OFFSET + BATCHES))
def test_random_probes_never_crash_hang_or_answer_non_finite(seed):
    code = CHILD.format(seed=seed, case=str(CASE3), probes=PROBES)
    try:
        p = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                           text=True, timeout=BATCH_TIMEOUT_S)
    except subprocess.TimeoutExpired as e:
        last = (e.stdout or b"").decode(errors="replace").strip().splitlines()[-1:]
        pytest.fail(f"seed {seed}: hung after {last}")
    last = p.stdout.strip().splitlines()[-1:] if p.stdout.strip() else []
    assert p.returncode == 0 and last == ["all done"], \
        f"seed {seed}: exit {p.returncode} after {last}\n{p.stderr[-2000:]}"
