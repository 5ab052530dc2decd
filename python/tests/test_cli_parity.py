"""The Python and CLI paths give the same parameter file for the same data and settings
(byte for byte, once the wall times, which differ between any two runs, are set to 0), the
same simulated stand, and the same error texts."""
from __future__ import annotations

import subprocess
from pathlib import Path
from typing import Any, Dict, List

import pytest

import incal

from conftest import normalise

CASES: List[Dict[str, Any]] = [
    {"method": "trr", "objective": "tilt", "param": "symmetric"},
    {"method": "trr", "objective": "joint", "param": "symmetric"},
    {"method": "trr", "objective": "two-stage", "param": "full", "max_nfev": 400},
    {"method": "sqp", "objective": "tilt"},
    {"method": "vector"},
    {"method": "invariant"},
    {"method": "trr", "objective": "joint", "magnitude_weight": 1.0, "dip_weight": 1.0},
    {"method": "trr", "objective": "tilt", "loss": "soft-l1", "f_scale_deg": 0.05},
    {"method": "rbf", "rbf_input": "angles"},
]


def flags(settings: Dict[str, Any]) -> List[str]:
    out: List[str] = []
    for k, v in settings.items():
        out += [f"--{k.replace('_', '-')}", str(v)]
    return out


@pytest.mark.parametrize("settings", CASES, ids=lambda s: " ".join(map(str, s.values())))
def test_parameter_file_is_the_clis(
    cli: Path, tmp: Path, train: incal.StandData, train_az: incal.StandData,
    settings: Dict[str, Any],
) -> None:
    train.save(tmp / "train.csv")
    train_az.save(tmp / "train_az.csv")
    r = subprocess.run(
        [str(cli), "calibrate", *flags(settings), "--data", str(tmp / "train.csv"),
         "--azimuth-data", str(tmp / "train_az.csv"), "--out", str(tmp / "cli.json"),
         "--accept-degenerate"],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    s = dict(settings)
    method = s.pop("method")
    fit = incal.calibrate(
        incal.read_stand(tmp / "train.csv"), method,
        azimuth_data=incal.read_stand(tmp / "train_az.csv"), accept_degenerate=True, **s,
    )
    fit.save(tmp / "py.json")
    cli_text = (tmp / "cli.json").read_text()
    py_text = (tmp / "py.json").read_text()
    assert normalise(py_text) == normalise(cli_text)
    assert py_text == fit.to_json()


def test_simulated_stand_is_the_clis(cli: Path, tmp: Path) -> None:
    for role, set_ in [("train", "tilt"), ("test", "azimuth")]:
        out = tmp / f"{role}_{set_}.csv"
        subprocess.run(
            [str(cli), "simulate", "--role", role, "--set", set_, "--seed", "11",
             "--positions", "30", "--out", str(out)],
            check=True, capture_output=True, cwd=Path(__file__).resolve().parents[2],
        )
        incal.simulate(role=role, set=set_, seed=11, positions=30).save(tmp / "py.csv")
        assert (tmp / "py.csv").read_bytes() == out.read_bytes()


def test_simulated_shots_are_the_clis(cli: Path, tmp: Path) -> None:
    out = tmp / "cli_shots.csv"
    subprocess.run(
        [str(cli), "simulate-shots", "--seed", "3", "--out", str(out)],
        check=True, capture_output=True, cwd=Path(__file__).resolve().parents[2],
    )
    incal.simulate_shots(seed=3).save(tmp / "py_shots.csv")
    assert (tmp / "py_shots.csv").read_bytes() == out.read_bytes()


def test_error_text_is_the_clis(cli: Path, tmp: Path, train: incal.StandData) -> None:
    few = incal.StandData(
        g=train.g[:5], m=train.m[:5], inc_deg=train.inc_deg[:5], az_deg=train.az_deg[:5]
    )
    few.save(tmp / "few.csv")
    r = subprocess.run(
        [str(cli), "calibrate", "--objective", "tilt", "--data", str(tmp / "few.csv"),
         "--out", str(tmp / "x.json")],
        capture_output=True, text=True,
    )
    assert r.returncode == 1
    with pytest.raises(incal.InputError) as e:
        incal.calibrate(few, objective="tilt")
    assert str(e.value) in r.stderr
    assert "5 residuals" in str(e.value)


def test_file_error_text_is_the_clis(cli: Path, tmp: Path) -> None:
    bad = tmp / "bad.csv"
    bad.write_text("gx,gy,gz,mx,my,mz,inc_deg,az_deg\n1,2,3,4,5,6,200,10\n")
    r = subprocess.run(
        [str(cli), "calibrate", "--data", str(bad), "--out", str(tmp / "x.json")],
        capture_output=True, text=True,
    )
    with pytest.raises(incal.InputError) as e:
        incal.read_stand(bad)
    assert str(e.value) in r.stderr
    assert "line 2" in str(e.value)


def test_evaluate_matches_the_clis_json(
    cli: Path, tmp: Path, train: incal.StandData, test_set: incal.StandData
) -> None:
    import json

    fit = incal.calibrate(train, objective="tilt")
    fit.save(tmp / "p.json")
    test_set.save(tmp / "test.csv")
    r = subprocess.run(
        [str(cli), "evaluate", "--params", str(tmp / "p.json"), "--data", str(tmp / "test.csv"),
         "--json"],
        capture_output=True, text=True, check=True,
    )
    want = json.loads(r.stdout)
    got = fit.evaluate(test_set)
    assert got.inclination is not None
    assert got.inclination.mean == want["inclination"]["mean"]
    assert got.inclination.p95 == want["inclination"]["p95"]
    assert got.positions == want["positions"]
    assert got.azimuth is None and want["azimuth"] is None
