"""The baseline comparison from Python: the CLI's compare.csv, the same values."""

import subprocess

import pytest

import flexlink

pd = pytest.importorskip("pandas")

SHORT = 'name = "short"\nduration_s = 1.0\n'
LQR = 'name = "lqr, integral"\n[controller]\nkind = "lqr"\nintegral = true\n'


def test_compare_equals_the_cli_table(cli, tmp_path):
    condition = tmp_path / "short.toml"
    condition.write_text(SHORT)
    table = flexlink.compare(controllers=[LQR], conditions=[condition])
    out = tmp_path / "out"
    controller = tmp_path / "lqr.toml"
    controller.write_text(LQR)
    subprocess.run([cli, "compare", "--controller", str(controller), "--condition",
                    str(condition), "--out", str(out), "--no-plots"], check=True,
                   capture_output=True)
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    want = pd.read_csv(out / "compare.csv", **exact)
    pd.testing.assert_frame_equal(table, want, check_exact=True)
    # 7 built-in controllers and the given one, 6 built-in conditions and the given one.
    assert len(table) == 8 * 7
    assert set(table["controller"]) == {"ampc", "lqr", "pd", "shaped-pd"}


def test_only_the_given_entries_and_bad_input():
    table = flexlink.compare(controllers=[LQR], conditions=[SHORT], only=True)
    assert list(table["label"]) == ["lqr, integral"]
    assert list(table["condition"]) == ["short"]
    with pytest.raises(ValueError, match="controller.kind"):
        flexlink.compare(controllers=['[controller]\nkind = "mpc"\n'], conditions=[SHORT],
                         only=True)
    with pytest.raises(ValueError, match="list of paths"):
        flexlink.compare(controllers=LQR)
