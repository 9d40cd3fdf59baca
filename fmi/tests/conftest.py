"""Fixtures: the CLI and the two units, built by the packager from the scenario given."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
RELEASE = REPO / "target" / "release"


def _built(name):
    path = RELEASE / name
    if not path.exists():
        subprocess.run(["cargo", "build", "--release", "-p", "flexlink-fmi", "-p", "flexlink-cli"],
                       cwd=REPO, check=True)
    return str(path)


@pytest.fixture(scope="session")
def cli():
    return os.environ.get("FLEXLINK_BIN") or _built("flexlink")


@pytest.fixture(scope="session")
def packager():
    return _built("flexlink-fmu")


@pytest.fixture(scope="session")
def units(packager, tmp_path_factory):
    """(plant.fmu, controller.fmu) for the paper's case 3 (the packager's default)."""
    out = tmp_path_factory.mktemp("fmus") / "out"
    subprocess.run([packager, "--out", str(out)], check=True, capture_output=True)
    return str(out / "flexlink_plant.fmu"), str(out / "flexlink_controller.fmu")
