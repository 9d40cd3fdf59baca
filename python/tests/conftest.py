"""Shared fixtures: the repository, the CLI binary the tests compare against."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))


def pytest_sessionstart(session):
    """With FLEXLINK_EXPECT_INSTALLED=1 (CI, against the wheel), refuse to test the
    source tree's package by mistake."""
    if os.environ.get("FLEXLINK_EXPECT_INSTALLED") == "1":
        import flexlink

        where = pathlib.Path(flexlink.__file__).resolve()
        assert REPO / "python" not in where.parents, f"flexlink imported from the checkout: {where}"


@pytest.fixture(scope="session")
def cli():
    """`flexlink` as built by `cargo build --release` (or FLEXLINK_BIN)."""
    path = pathlib.Path(os.environ.get("FLEXLINK_BIN", REPO / "target" / "release" / "flexlink"))
    if not path.exists():
        subprocess.run(["cargo", "build", "--release"], cwd=REPO, check=True)
    return str(path)
