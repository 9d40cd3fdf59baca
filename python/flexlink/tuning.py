"""Tuning to a specification, as ``flexlink tune`` does it, from Python — on all local
cores, or on a Dask cluster.

    >>> import flexlink
    >>> t = flexlink.tune("scenarios/tune/tip_deflection.toml", budget=60, seed=1)
    >>> t.params, t.objective, t.feasible
    >>> t.history.head()          # one row per evaluation
    >>> t.scenario.run().metrics  # the tuned scenario
"""

import json
import os
from dataclasses import dataclass
from typing import Any, Dict, Optional

from ._core import Scenario
from ._core import tune_run as _tune_run
from ._core import tune_spec as _tune_spec

__all__ = ["Tuned", "tune"]


@dataclass(frozen=True)
class Tuned:
    """The outcome of :func:`tune`: the best candidate, the start, and every evaluation."""

    #: The scenario with the best parameters.
    scenario: Scenario
    #: The best parameters, by key (in the spec's ``[[param]]`` order).
    params: Dict[str, float]
    #: Its penalized objective (the spec's objective when feasible).
    objective: float
    #: Whether it ran under every condition and met every constraint.
    feasible: bool
    #: Its ``metrics.json`` per condition (None where the run failed).
    metrics: Dict[str, Optional[Dict[str, Any]]]
    #: The starting point's parameters (the scenario's own values, clamped).
    start_params: Dict[str, float]
    #: The starting point's objective.
    start_objective: float
    #: One row per evaluation in search order: ``evaluation``, ``generation``, the
    #: parameter keys, ``objective``, ``feasible``, ``reason`` (why not feasible: the
    #: failed run, missing metric or violated constraint, with its condition; None when
    #: feasible) — a DataFrame; a dict of columns without pandas.
    history: Any
    #: The best re-judged at points a few parts in a billion of each range beside it:
    #: ``points``, ``feasible`` (how many), ``objective_min``, ``objective_max``,
    #: ``reasons`` (why the infeasible ones are). Fewer feasible than points: the best's
    #: feasibility was partly a lucky run (metrics that scatter; docs/tune.md).
    nearby: Dict[str, Any]

    def to_toml(self) -> str:
        """The tuned scenario as TOML text (``tuned.toml``)."""
        return self.scenario.to_toml()


def _history(rows, keys, generation_size):
    cols = {"evaluation": list(range(len(rows)))}
    cols["generation"] = [i // generation_size for i in range(len(rows))]
    for i, k in enumerate(keys):
        cols[k] = [r[0][i][1] for r in rows]
    cols["objective"] = [r[1] for r in rows]
    cols["feasible"] = [r[2] for r in rows]
    cols["reason"] = [r[3] for r in rows]
    try:
        import pandas as pd
    except ImportError:
        return cols
    return pd.DataFrame(cols)


def _batch_on(client):
    for method in ("map", "gather"):
        if not callable(getattr(client, method, None)):
            raise TypeError(
                f"`client` must be a dask.distributed.Client (it has no {method}()), "
                f"got {type(client).__name__}"
            )

    def run_batch(texts):
        results = client.gather(client.map(_tune_run, texts, pure=False))
        # Trust nothing a cluster hands back: one result per run, each text or None.
        try:
            results = list(results)
        except TypeError:
            raise ValueError("`client.gather` returned no list of results") from None
        def well_formed(r):
            return (isinstance(r, tuple) and len(r) == 2
                    and all(x is None or isinstance(x, str) for x in r))

        if len(results) != len(texts) or not all(well_formed(r) for r in results):
            raise ValueError(f"the cluster returned {len(results)} results of the wrong kind "
                             f"for {len(texts)} runs")
        return results

    return run_batch


def tune(spec, budget=200, seed=1, client=None) -> Tuned:
    """Search the spec's ``[[param]]`` keys with CMA-ES for the smallest objective that
    meets its constraints under every condition — ``flexlink tune`` (see docs/tune.md).

    `spec` is a TUNE.toml path (its ``scenario`` and ``files`` relative to its folder)
    or TOML text (paths relative to the working folder). `budget` counts candidate
    evaluations, spent in whole CMA-ES generations. ``client=None`` judges a
    generation's candidates on all local cores; with a ``dask.distributed.Client``
    every generation's runs (candidates × conditions) go to the cluster as tasks. The
    result depends on `spec`, `budget` and `seed` only: local and Dask agree bit for
    bit. Raises ``ValueError`` naming the field on a bad spec.
    """
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
        raise ValueError(f"`budget` must be a positive int, got {budget!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**64:
        raise ValueError(f"`seed` must be an int in [0, 2**64), got {seed!r}")
    if not isinstance(spec, (str, os.PathLike)):
        raise TypeError(f"`spec` must be a path or TOML text, not {type(spec).__name__}")
    run_batch = None if client is None else _batch_on(client)
    table, best, start, history, nearby = _tune_spec(spec, budget, seed, run_batch)
    keys = [k for k, _ in best[0]]
    # CMA-ES's default population, 4 + floor(3 ln d): the history's generations.
    import math
    generation_size = 4 + int(math.floor(3 * math.log(len(keys))))
    return Tuned(
        scenario=Scenario.from_toml(table),
        params=dict(best[0]),
        objective=best[1],
        feasible=best[2],
        metrics={label: (None if m is None else json.loads(m)) for label, m in best[3]},
        start_params=dict(start[0]),
        start_objective=start[1],
        history=_history(history, keys, generation_size),
        nearby=dict(zip(("points", "feasible", "objective_min", "objective_max", "reasons"),
                        nearby)),
    )
