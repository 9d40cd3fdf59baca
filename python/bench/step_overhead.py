"""The Python overhead of `Controller.step` at Np = 2000: the median time of a call from
Python minus the median time of the same step measured inside Rust, on the same
controller stack and the same closed-loop states, in one process.

    python python/bench/step_overhead.py [--json]
"""

import json
import pathlib
import statistics
import sys
import time

import numpy as np

import flexlink
from flexlink import _core

REPO = pathlib.Path(__file__).resolve().parents[2]


def main():
    scn = flexlink.Scenario.from_toml(REPO / "scenarios" / "paper_case3.toml")
    states = np.ascontiguousarray(scn.run().states[:3000])
    rows = [np.array(r) for r in states]
    rust, python = [], []
    for _ in range(5):
        rust.append(statistics.median(_core.time_steps_ns(scn, states)))
        ctrl = flexlink.Controller.from_scenario(scn)
        dt = scn.step_s
        times = []
        for k, x in enumerate(rows):
            t0 = time.perf_counter_ns()
            ctrl.step(k * dt, x)
            times.append(time.perf_counter_ns() - t0)
        python.append(statistics.median(times))
    rust_us, python_us = min(rust) / 1e3, min(python) / 1e3
    report = {
        "np": 2000,
        "rust_step_us": round(rust_us, 3),
        "python_step_us": round(python_us, 3),
        "python_overhead_us": round(python_us - rust_us, 3),
    }
    if "--json" in sys.argv:
        print(json.dumps(report))
    else:
        print(f"Controller.step at Np = 2000 (median over 3000 closed-loop states, best of 5):\n"
              f"  in Rust      {rust_us:.2f} µs\n  from Python  {python_us:.2f} µs\n"
              f"  overhead     {python_us - rust_us:.2f} µs")


if __name__ == "__main__":
    main()
