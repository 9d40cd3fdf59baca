"""flexlink: robust predictive control of a flexible manipulator, from Python.

The plant (a nonlinear flexible link, assumed modes), the paper's controller (adaptive MPC
with in-loop linearization, plus a super-twisting integral sliding-mode layer and an
optional EKF) and its studies, computed by flexlink's Rust core: the same code, schema
and errors as the ``flexlink`` command line.

    >>> import flexlink
    >>> scn = flexlink.Scenario.from_toml("scenarios/paper_case3.toml")
    >>> res = scn.run()
    >>> res.metrics["settling_time_s"]
"""

import os

from ._core import Controller, Identification, Plant, RunError, RunResult, Scenario, __version__, kernel
from ._core import compare_csv as _compare_csv
from ._core import montecarlo_csv as _montecarlo_csv
from ._core import sweep_csv as _sweep_csv
from . import rig
from .identification import excite, identify
from .tuning import Tuned, tune

__all__ = [
    "Controller",
    "Identification",
    "Plant",
    "RunError",
    "RunResult",
    "Scenario",
    "compare",
    "excite",
    "identify",
    "kernel",
    "montecarlo",
    "rig",
    "sweep",
    "tune",
    "Tuned",
    "__version__",
]


def _axes(vary):
    """`vary` as the CLI's ``KEY=RANGE`` strings: a range is a pair ``(lo, hi)`` or the
    CLI's text, ``"lo..hi"`` or ``"center+-pct%"``."""
    if not isinstance(vary, dict) or not vary:
        raise ValueError("`vary` must be a non-empty dict {key: (lo, hi) or 'lo..hi' or 'c+-p%'}")
    axes = []
    for key, bounds in vary.items():
        if not isinstance(key, str):
            raise ValueError(f"`vary` keys are dotted scenario keys (str), got {key!r}")
        if isinstance(bounds, str):
            axes.append(f"{key}={bounds}")
            continue
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            raise ValueError(
                f"`vary[{key!r}]` must be a pair (lo, hi) of numbers, or a range as the CLI "
                "writes it ('0.12..0.14', '0.13+-20%')"
            ) from None
        axes.append(f"{key}={lo!r}..{hi!r}")
    return axes


def _shards(samples, n):
    """`n` contiguous, non-empty ranges covering 0..samples."""
    n = max(1, min(n, samples))
    bounds = [samples * i // n for i in range(n + 1)]
    return [(bounds[i], bounds[i + 1]) for i in range(n)]


def _frame(csv_text):
    import io

    try:
        import pandas as pd
    except ImportError:
        raise ImportError("flexlink returns studies as pandas DataFrames: pip install pandas") from None
    # Exactly the floats the Rust core wrote: round-trip parsing (the default from
    # pandas 3 on, which deprecates the argument).
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    return pd.read_csv(io.StringIO(csv_text), **exact)


def montecarlo(scn, vary, samples=200, seed=1, client=None, shards=None):
    """A Monte Carlo robustness study of `scn`, one row per draw, the columns of
    ``flexlink montecarlo``'s ``montecarlo.csv``, as a pandas DataFrame.

    `vary` maps dotted scenario keys to ranges, e.g. ``{"plant.rigid_inertia": (0.12,
    0.14)}``, or to the CLI's range text, ``"0.12..0.14"`` or ``"0.13+-20%"``; each draw sets every key uniformly in its range (integer keys as
    integers) on the true plant while the controller's model stays nominal. Draw ``i``
    comes from its own random stream of `seed`, so the table does not depend on where
    or in which order draws run.

    ``client=None`` runs locally in parallel (all cores). With a
    ``dask.distributed.Client`` the draws run as tasks on that cluster, in `shards`
    contiguous parts (default: 4 per worker), and the table is identical, bit for bit,
    to the local one.
    """
    if not isinstance(scn, Scenario):
        raise TypeError("`scn` must be a flexlink.Scenario")
    axes = _axes(vary)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ValueError(f"`samples` must be a positive int, got {samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
        raise ValueError(f"`seed` must be an int in [0, 2**64), got {seed!r}")
    args = (scn.name, scn.to_toml(), axes, samples, seed)
    if client is None:
        return _frame(_montecarlo_csv(*args, 0, samples)[2])
    for method in ("submit", "gather"):
        if not callable(getattr(client, method, None)):
            raise TypeError(
                f"`client` must be a dask.distributed.Client (it has no {method}()), "
                f"got {type(client).__name__}"
            )
    if shards is None:
        try:
            workers = len(client.scheduler_info().get("workers", {})) or 1
        except Exception as e:  # a client whose scheduler cannot be asked
            raise TypeError(f"`client`: cannot ask its scheduler for workers ({e})") from None
        shards = 4 * workers
    if isinstance(shards, bool) or not isinstance(shards, int) or shards < 1:
        raise ValueError(f"`shards` must be a positive int, got {shards!r}")
    parts = _shards(samples, shards)
    futures = [client.submit(_montecarlo_csv, *args, lo, hi, pure=False) for lo, hi in parts]
    results = client.gather(futures)
    # Trust nothing a cluster hands back: every shard, in order, with all its rows.
    try:
        results = list(results)
    except TypeError:
        raise ValueError("`client.gather` returned no list of shards") from None
    if len(results) != len(parts):
        raise ValueError(f"the cluster returned {len(results)} of {len(parts)} shards")
    texts = []
    for (lo, hi), result in zip(parts, results):
        if not (isinstance(result, tuple) and len(result) == 3 and tuple(result[:2]) == (lo, hi)):
            raise ValueError(f"the cluster returned a shard out of order where draws {lo}..{hi} belong")
        rows = result[2].count("\n") - 1
        if rows != hi - lo:
            raise ValueError(f"shard {lo}..{hi} came back with {rows} rows, not {hi - lo}")
        texts.append(result[2])
    header, _, _ = texts[0].partition("\n")
    body = "".join(t.partition("\n")[2] for t in texts)
    return _frame(header + "\n" + body)


def compare(controllers=(), conditions=(), only=False):
    """``flexlink compare`` as a pandas DataFrame: one row per controller × condition,
    the columns of ``compare.csv`` (``controller`` = the kind, ``label``, ``condition``,
    the metrics, ``error``).

    `controllers` and `conditions` add scenario files (paths or TOML text) to the
    built-in matrix (the paper's AMPC + STISMC, the same retuned by ``flexlink tune``,
    the AMPC, LQR, PD + strain and a shaped PD; six conditions); ``only=True`` keeps just the given ones on each side that has
    some. Every cell is ``scenarios/compare/base.toml`` with the condition merged over
    it, then the controller.
    """
    for name, value in (("controllers", controllers), ("conditions", conditions)):
        if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
            raise ValueError(f"`{name}` must be a list of paths or TOML texts, got {value!r}")
    if not isinstance(only, bool):
        raise ValueError(f"`only` must be a bool, got {only!r}")
    return _frame(_compare_csv(list(controllers), list(conditions), only))


def sweep(scenarios, set):
    """``flexlink sweep`` as a pandas DataFrame: every scenario at every point of the grid
    of `set`, one row per run, the columns of ``sweep.csv``.

    `scenarios` is a ``Scenario``, a path, TOML text, or a list of them; `set` maps dotted
    scenario keys to the values they take, e.g. ``{"plant.damping_ratio": [0, 0.02,
    0.045]}`` (or the CLI's text ``"0,0.02,0.045"``); several keys make a grid.
    """
    if isinstance(scenarios, (Scenario, str)) or not hasattr(scenarios, "__iter__"):
        scenarios = [scenarios]
    named = []
    for s in scenarios:
        if isinstance(s, Scenario):
            named.append((s.name, s.to_toml()))
        else:
            one = Scenario.from_toml(s)
            # Rows name a file by its path (as the CLI does), text by the scenario's name.
            is_file = isinstance(s, (str, os.PathLike)) and os.path.isfile(s)
            named.append((os.fspath(s) if is_file else one.name, one.to_toml()))
    if not named:
        raise ValueError("`scenarios` must name at least one scenario")
    if not isinstance(set, dict) or not set:
        raise ValueError("`set` must be a non-empty dict {key: [values]}")
    axes = []
    for key, values in set.items():
        if not isinstance(key, str):
            raise ValueError(f"`set` keys are dotted scenario keys (str), got {key!r}")
        if not isinstance(values, str):
            try:
                values = list(values)
            except TypeError:
                raise ValueError(f"`set[{key!r}]` must be a list of values, got {values!r}") from None
        axes.append((key, values))
    return _frame(_sweep_csv(named, axes))

