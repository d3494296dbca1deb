"""Shared fixtures: the repository, the rotorsim CLI (built in release if needed)."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo():
    return REPO


@pytest.fixture(scope="session")
def cli():
    """Path of the rotorsim command (ROTORSIM_BIN, or target/release/rotorsim built here)."""
    given = os.environ.get("ROTORSIM_BIN")
    if given:
        return given
    subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "rotorsim"], cwd=REPO, check=True)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return str(target / "release" / "rotorsim")
