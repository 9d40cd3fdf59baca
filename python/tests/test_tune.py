"""flexlink.tune: a small search locally and on a Dask cluster gives the same history and
best bit for bit; the best meets its constraint when rerun; bad input is a clear error."""

import os

import pytest

import flexlink

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
CASE3 = os.path.abspath(os.path.join(ROOT, "scenarios", "paper_case3.toml"))

SPEC = f"""
scenario = {CASE3!r}
[[param]]
key = "ampc.q_weights[1]"
range = [10.0, 1e6]
scale = "log"
[[param]]
key = "ampc.r_weight"
range = [0.01, 100.0]
scale = "log"
[[objective]]
metric = "max_abs_tip_m"
over = "max"
[[constraint]]
metric = "overshoot_pct"
max = 1.0
[conditions]
builtin = ["nominal", "sine-disturbance"]
"""


def test_a_search_improves_and_its_best_meets_the_constraint_when_rerun(tmp_path):
    path = tmp_path / "tune.toml"
    path.write_text(SPEC)
    t = flexlink.tune(path, budget=12, seed=3)
    assert list(t.history.columns) == ["evaluation", "generation", "ampc.q_weights[1]",
                                       "ampc.r_weight", "objective", "feasible", "reason"]
    # 12 in whole generations of 4 + floor(3 ln 2) = 6.
    assert len(t.history) == 12 and list(t.history["generation"].unique()) == [0, 1]
    assert t.feasible and t.objective < t.start_objective
    assert t.objective == t.history["objective"].min()
    assert set(t.metrics) == {"nominal", "sine disturbance"}
    assert t.scenario.get("ampc.r_weight") == t.params["ampc.r_weight"]
    rerun = t.scenario.run().metrics
    assert rerun["overshoot_pct"] <= 1.0
    assert rerun["max_abs_tip_m"] == t.metrics["nominal"]["max_abs_tip_m"]
    assert "ampc" in t.to_toml()
    # The best re-judged beside it: a smooth problem, so as feasible there.
    assert t.nearby["points"] == 4 and t.nearby["feasible"] == 4, t.nearby
    assert t.nearby["objective_min"] == pytest.approx(t.objective, rel=1e-6)
    # The same text gives the same search; another seed another one.
    again = flexlink.tune(SPEC, budget=12, seed=3)
    assert again.history.equals(t.history)
    assert not flexlink.tune(SPEC, budget=12, seed=4).history.equals(t.history)


def test_a_dask_cluster_gives_the_identical_search():
    distributed = pytest.importorskip("distributed")
    import pandas as pd

    local = flexlink.tune(SPEC, budget=12, seed=5)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = flexlink.tune(SPEC, budget=12, seed=5, client=client)
    pd.testing.assert_frame_equal(remote.history, local.history, check_exact=True)
    assert remote.params == local.params and remote.objective == local.objective
    assert remote.metrics == local.metrics
    assert remote.to_toml() == local.to_toml()
    assert remote.nearby == local.nearby


class _Future:
    def __init__(self, value):
        self.value = value


class _Client:
    """A stand-in cluster that runs tasks locally, then damages what it returns."""

    def __init__(self, damage):
        self.damage = damage

    def map(self, fn, items, pure=True):
        return [_Future(fn(x)) for x in items]

    def gather(self, futures):
        return self.damage([f.value for f in futures])


def test_a_stand_in_cluster_is_the_local_search_and_a_lossy_one_is_caught():
    spec = SPEC.replace('builtin = ["nominal", "sine-disturbance"]', 'builtin = ["nominal"]')
    local = flexlink.tune(spec, budget=6, seed=2)
    same = flexlink.tune(spec, budget=6, seed=2, client=_Client(lambda r: r))
    assert same.history.equals(local.history)
    with pytest.raises(ValueError, match="results"):
        flexlink.tune(spec, budget=6, seed=2, client=_Client(lambda r: r[:-1]))
    with pytest.raises(ValueError, match="results"):
        flexlink.tune(spec, budget=6, seed=2, client=_Client(lambda r: [(1.0, None) for _ in r]))
    with pytest.raises(TypeError, match="map"):
        flexlink.tune(spec, budget=6, client=object())


@pytest.mark.parametrize("edit, match", [
    (("ampc.r_weight", "ampc.no_such_key"), "param\\[1\\].key"),
    (("range = [0.01, 100.0]", "range = [100.0, 0.01]"), "param\\[1\\].range"),
    (("range = [0.01, 100.0]", "range = [-1.0, 100.0]"), "log scale"),
    (('metric = "max_abs_tip_m"', 'metric = "tip_wobble"'), "objective\\[0\\].metric"),
    (('builtin = ["nominal", "sine-disturbance"]', 'builtin = ["windy"]'), "conditions.builtin"),
])
def test_a_bad_spec_is_a_value_error_naming_the_field(edit, match):
    with pytest.raises(ValueError, match=match):
        flexlink.tune(SPEC.replace(*edit), budget=6)


def test_bad_arguments_are_refused():
    for budget in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="budget"):
            flexlink.tune(SPEC, budget=budget)
    with pytest.raises(ValueError, match="budget"):
        flexlink.tune(SPEC, budget=10**9)
    with pytest.raises(TypeError, match="spec"):
        flexlink.tune(42)
    with pytest.raises(FileNotFoundError):
        flexlink.tune("no/such/tune.toml")
