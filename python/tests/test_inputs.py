"""Bad inputs raise the named exceptions, with messages naming the argument."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import incal


def stand(**kw: Any) -> incal.StandData:
    n = 12
    rng = np.random.default_rng(0)
    args: dict[str, Any] = dict(
        g=rng.normal(size=(n, 3)), m=rng.normal(size=(n, 3)),
        inc_deg=np.full(n, 45.0), az_deg=np.full(n, 10.0),
    )
    args.update(kw)
    return incal.StandData(**args)


def test_input_error_is_a_value_error() -> None:
    assert issubclass(incal.InputError, ValueError)
    assert issubclass(incal.InputError, incal.IncalError)
    assert issubclass(incal.CalibrationError, RuntimeError)
    assert issubclass(incal.NotConverged, incal.CalibrationError)
    assert issubclass(incal.NotDetermined, incal.CalibrationError)


@pytest.mark.parametrize(
    "kw, words",
    [
        ({"g": np.zeros((12, 2))}, ["g:", "shape (N, 3)", "(12, 2)"]),
        ({"m": np.zeros(12)}, ["m:", "shape (N, 3)"]),
        ({"m": np.zeros((11, 3))}, ["m:", "11 readings", "12"]),
        ({"g": np.full((12, 3), np.nan)}, ["g[0, 0]", "NaN", "finite"]),
        ({"m": np.full((12, 3), np.inf)}, ["m[0, 0]", "inf"]),
        ({"inc_deg": np.full(12, 200.0)}, ["inc_deg[0]", "200", "[0, 180]"]),
        ({"inc_deg": np.zeros(5)}, ["inc_deg:", "(12,)", "(5,)"]),
        ({"az_deg": np.full(12, 800.0)}, ["az_deg[0]", "800"]),
        ({"az_deg": np.full(12, np.nan)}, ["az_deg[0]", "NaN"]),
        ({"tf_deg": np.full(12, np.inf)}, ["tf_deg[0]", "inf"]),
        ({"temp_c": np.full(12, -300.0)}, ["temp_c[0]", "-300"]),
        ({"g": "abc"}, ["g:", "float64"]),
        ({"g": [[1, 2, 3]] * 12}, []),  # lists of ints are converted
    ],
)
def test_stand_data_is_checked(kw: dict[str, Any], words: list[str]) -> None:
    if not words:
        assert len(stand(**kw)) == 12
        return
    with pytest.raises(incal.InputError) as e:
        stand(**kw)
    for w in words:
        assert w in str(e.value)


def test_missing_values_are_nan() -> None:
    t = np.full(12, 20.0)
    t[3] = np.nan
    s = stand(temp_c=t)
    assert s.temp_c is not None and np.isnan(s.temp_c[3]) and s.temp_c[0] == 20.0
    assert s.tf_deg is None
    assert "12 positions" in repr(s)


def test_azimuth_is_wrapped() -> None:
    s = stand(az_deg=np.full(12, -10.0))
    assert s.az_deg[0] == 350.0


def test_shots_are_checked() -> None:
    g = np.zeros((4, 3))
    with pytest.raises(incal.InputError, match=r"group\[1\] is 0.5"):
        incal.Shots(g=g, m=g, group=[-1, 0.5, 0, 0])
    with pytest.raises(incal.InputError, match=r"group\[0\] is -2"):
        incal.Shots(g=g, m=g, group=[-2, 0, 0, 0])
    with pytest.raises(incal.InputError, match="group:"):
        incal.Shots(g=g, m=g, group=[0, 0])
    s = incal.Shots(g=g, m=g, group=[-1, 0, 1, 1])
    assert s.group.tolist() == [-1, 0, 1, 1] and s.group.dtype == np.int64
    assert "1 free, 3 grouped" in repr(s)


def test_settings_are_checked(train: incal.StandData) -> None:
    with pytest.raises(incal.InputError, match="unknown key `rbf_input`.*for method `trr`"):
        incal.calibrate(train, objective="tilt", rbf_input="angles")
    # a wrong value names its key
    with pytest.raises(incal.InputError, match=r"calibrate\(\)\.objective: unknown variant `sideways`"):
        incal.calibrate(train, objective="sideways")
    with pytest.raises(incal.InputError, match=r"calibrate\(\)\.tol: must be a positive number, got -1"):
        incal.calibrate(train, tol=-1.0)
    with pytest.raises(incal.InputError, match="method"):
        incal.calibrate(train, method="magic")
    with pytest.raises(incal.InputError, match="setting `objective`"):
        incal.calibrate(train, objective=object())
    with pytest.raises(incal.InputError, match="data: expected incal.StandData"):
        incal.calibrate(np.zeros((3, 3)))  # type: ignore[arg-type]
    with pytest.raises(incal.InputError, match="incal.field.calibrate"):
        incal.calibrate(incal.simulate_shots(seed=1))  # type: ignore[arg-type]


def test_files_are_checked(tmp: Path) -> None:
    with pytest.raises(incal.InputError, match="nope.csv"):
        incal.read_stand(tmp / "nope.csv")
    (tmp / "s.csv").write_text("gx,gy,gz,mx,my,mz,group\n1,2,3,4,5,x,0\n")
    with pytest.raises(incal.InputError, match="line 2"):
        incal.read_shots(tmp / "s.csv")
    (tmp / "p.json").write_text("{}")
    with pytest.raises(incal.InputError, match="p.json"):
        incal.load(tmp / "p.json")


def test_experiment_errors_are_input_errors() -> None:
    with pytest.raises(incal.InputError, match="role"):
        incal.simulate(role="dev")
    with pytest.raises(incal.InputError, match="set"):
        incal.simulate(set="roll")
    with pytest.raises(incal.InputError, match="positions"):
        incal.simulate(positions=0)
    with pytest.raises(incal.InputError):
        incal.run('name = "x"\nbogus = 1\n')
    with pytest.raises(incal.InputError, match="no-such.toml"):
        incal.run("no-such.toml")
    with pytest.raises(incal.InputError, match="trials"):
        incal.bound(trials=0)


def test_field_errors_are_input_errors() -> None:
    shots = incal.simulate_shots(seed=1)
    with pytest.raises(incal.InputError, match="axis"):
        incal.field.calibrate(shots, axis="w")
    with pytest.raises(incal.InputError, match="stage"):
        incal.field.calibrate(shots, axis="z", stage="nope")
    with pytest.raises(incal.InputError, match='needs stage="joint"'):
        incal.field.calibrate(shots, axis="z", stage="aligned", nonlinear=1)
    with pytest.raises(incal.InputError, match="shots: expected incal.Shots"):
        incal.field.loo(np.zeros(3), axis="z")  # type: ignore[arg-type]
    few = incal.Shots(g=shots.g[:3], m=shots.m[:3], group=shots.group[:3])
    with pytest.raises(incal.InputError, match="field calibration"):
        incal.field.calibrate(few, axis="z")
