"""Shared fixtures: the repository, the CLI binary (built once if missing), stand data."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path
from typing import Iterator

import pytest

import incal

REPO = Path(__file__).resolve().parents[2]


def _target_dir() -> Path:
    t = os.environ.get("CARGO_TARGET_DIR")
    return Path(t) if t else REPO / "target"


def _find_cli() -> Path | None:
    if os.environ.get("INCAL_BIN"):
        return Path(os.environ["INCAL_BIN"])
    for profile in ("debug", "release"):
        p = _target_dir() / profile / "incal"
        if p.is_file():
            return p
    return None


@pytest.fixture(scope="session")
def cli() -> Path:
    """The ``incal`` binary: $INCAL_BIN, target/debug/incal or target/release/incal, else
    built with ``cargo build -p incal`` (skips, with the reason, when that fails)."""
    p = _find_cli()
    if p is not None:
        return p
    if shutil.which("cargo") is None:
        pytest.skip("no incal binary and no cargo to build it (set INCAL_BIN)")
    r = subprocess.run(
        ["cargo", "build", "-p", "incal"], cwd=REPO, capture_output=True, text=True
    )
    p = _find_cli()
    if r.returncode != 0 or p is None:
        pytest.skip(f"`cargo build -p incal` failed: {r.stderr[-2000:]}")
    return p


def normalise(text: str) -> str:
    """A parameter file with its wall times (the only field that differs between two runs of
    the same fit) replaced by 0."""
    return re.sub(r'"time_s": [0-9.eE+-]+', '"time_s": 0', text)


@pytest.fixture(scope="session")
def train() -> incal.StandData:
    """100 tilt training positions of the paper scenario, seed 7."""
    return incal.simulate(role="train", set="tilt", seed=7, positions=100)


@pytest.fixture(scope="session")
def train_az() -> incal.StandData:
    """100 azimuth training positions of the paper scenario, seed 7."""
    return incal.simulate(role="train", set="azimuth", seed=7, positions=100)


@pytest.fixture(scope="session")
def test_set() -> incal.StandData:
    """25 tilt test positions of the paper scenario, seed 7."""
    return incal.simulate(role="test", set="tilt", seed=7)


@pytest.fixture()
def tmp(tmp_path: Path) -> Iterator[Path]:
    yield tmp_path
