"""The examples run (the figure one only with matplotlib installed)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "python"


def test_compass_loo_runs() -> None:
    r = subprocess.run(
        [sys.executable, str(EXAMPLES / "compass_loo.py"), "--seed", "2"],
        capture_output=True, text=True, check=True,
    )
    assert "joint" in r.stdout and "LOO mean" in r.stdout


def test_compass_loo_reads_a_file(tmp_path: Path) -> None:
    import incal

    incal.simulate_shots(seed=5).save(tmp_path / "s.csv")
    r = subprocess.run(
        [sys.executable, str(EXAMPLES / "compass_loo.py"), str(tmp_path / "s.csv"), "--axis", "z"],
        capture_output=True, text=True, check=True,
    )
    assert "24 shots" in r.stdout


def test_paper_figure8_runs(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "fig8.png"
    r = subprocess.run(
        [sys.executable, str(EXAMPLES / "paper_figure8.py"), "--out", str(out)],
        capture_output=True, text=True, check=True,
    )
    assert out.stat().st_size > 1000 and "noisy test" in r.stdout
