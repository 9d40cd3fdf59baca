"""Monte Carlo from Python: the CLI's table, and on a Dask cluster the same table."""

import subprocess

import pytest

import flexlink
from conftest import REPO

pd = pytest.importorskip("pandas")

VARY = {"plant.rigid_inertia": (0.12, 0.14), "ampc.np": (200, 600)}


def short_scenario():
    return flexlink.Scenario.from_toml(REPO / "scenarios" / "paper_case3.toml").set(
        "duration_s", 1.0)


def test_local_table_has_the_cli_columns_and_values(cli, tmp_path):
    scn = short_scenario()
    table = flexlink.montecarlo(scn, vary=VARY, samples=12, seed=1)
    path = tmp_path / "s.toml"
    path.write_text(scn.to_toml())
    out = tmp_path / "out"
    subprocess.run([cli, "montecarlo", str(path), "--vary", "plant.rigid_inertia=0.12..0.14",
                    "--vary", "ampc.np=200..600", "--samples", "12", "--seed", "1",
                    "--out", str(out)], check=True, capture_output=True)
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    want = pd.read_csv(out / "montecarlo.csv", **exact)
    assert list(table.columns) == list(want.columns)
    # The scenario column holds a file name in the CLI and the scenario's name here.
    pd.testing.assert_frame_equal(table.drop(columns="scenario"), want.drop(columns="scenario"),
                                  check_exact=True)
    assert (table["ampc.np"] == table["ampc.np"].round()).all()


def test_a_dask_cluster_gives_the_identical_table():
    distributed = pytest.importorskip("distributed")
    scn = short_scenario()
    local = flexlink.montecarlo(scn, vary=VARY, samples=16, seed=5)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = flexlink.montecarlo(scn, vary=VARY, samples=16, seed=5, client=client)
        uneven = flexlink.montecarlo(scn, vary=VARY, samples=16, seed=5, client=client,
                                     shards=5)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)
    pd.testing.assert_frame_equal(uneven, local, check_exact=True)
    # A different seed is a different study: the test can fail.
    other = flexlink.montecarlo(scn, vary=VARY, samples=16, seed=6)
    assert not other.equals(local)
