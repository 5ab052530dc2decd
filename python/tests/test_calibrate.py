"""incal.calibrate and its result: scipy's names, incal's, the file round trip."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import incal

from conftest import normalise


def test_result_has_scipys_names(train: incal.StandData) -> None:
    r = incal.calibrate(train, method="trr", objective="tilt", param="symmetric")
    assert r.success is True
    assert r.status in {"gtol", "ftol", "xtol", "ftol_xtol"}
    assert "tilt:" in r.message
    assert r.nit > 0 and r.nfev >= r.nit and r.njev > 0
    assert 0 < r.cost < 1e-3
    assert r.x.shape == (9,) and len(r.x_names) == 9
    assert r["x"] is r.x and r["success"] is True
    with pytest.raises(KeyError):
        r["nope"]
    assert "CalibrationResult('trr tilt symmetric')" in repr(r)


def test_result_is_frozen(train: incal.StandData) -> None:
    r = incal.calibrate(train, objective="tilt")
    with pytest.raises(AttributeError):
        r.success = False  # type: ignore[misc]
    with pytest.raises(ValueError):
        r.x[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.params.Kg = None  # type: ignore[misc]


def test_params_are_row_major_as_in_the_file(train_az: incal.StandData) -> None:
    import json

    r = incal.calibrate(train_az, objective="joint", param="full", accept_degenerate=True)
    p = r.params
    assert p.kind == "sensor" and p.parameterisation == "full"
    assert p.Kg is not None and p.Kg.shape == (3, 3) and p.Og is not None and p.Og.shape == (3,)
    assert p.Km is not None and p.Om is not None
    doc = json.loads(r.to_json())["calibration"]
    assert p.Kg.tolist() == doc["acc"]["Kg_row_major"]
    assert p.Om.tolist() == doc["mag"]["Om"]
    assert p.temperature is None
    # the unweighted joint objective: the sandwich; 24 parameters of `full`, its rotation
    # about the probe axis at the minimum-norm choice (named in the warnings)
    assert r.covariance is not None and r.covariance.shape == (24, 24)
    assert r.covariance_estimator == "sandwich"
    assert any("no convention of the file fixes" in w for w in r.warnings)


def test_tilt_fit_has_no_magnetometer(train: incal.StandData) -> None:
    r = incal.calibrate(train, objective="tilt")
    assert r.params.Km is None and r.params.Om is None
    a = r.angles(train)
    assert a.az_deg is None and a.inc_deg.shape == (100,) and a.tf_deg is not None
    assert np.max(np.abs(a.inc_deg - train.inc_deg)) < 0.5


def test_identifiability_names_the_valley(train_az: incal.StandData) -> None:
    r = incal.calibrate(train_az, objective="azimuth", accept_degenerate=True)
    ident = r.identifiability
    assert ident is not None
    assert ident.singular_values.shape == (ident.n_params,)
    assert ident.rank < ident.n_params
    assert len(ident.null_directions) >= 2  # the scales of Kg and Km
    names = {n for d in ident.directions for n in d.components}
    assert "Og_z" in names and "Om_z" in names


def test_evaluate_and_angles(
    train: incal.StandData, train_az: incal.StandData, test_set: incal.StandData
) -> None:
    r = incal.calibrate(train, objective="joint", azimuth_data=train_az)
    ev = r.evaluate(test_set)
    assert ev.inclination is not None and ev.inclination.n == 25
    assert ev.azimuth is not None and ev.azimuth.n == ev.azimuth_positions
    assert ev.inc_errors_deg.shape == (25,)
    assert ev.inclination.mean == pytest.approx(np.mean(np.abs(ev.inc_errors_deg)))
    a = r.angles(test_set)
    assert a.az_deg is not None and np.all((a.az_deg >= 0) & (a.az_deg < 360))
    assert r.train_inclination is not None and r.train_azimuth is not None


def test_save_load_round_trip(tmp: Path, train: incal.StandData) -> None:
    r = incal.calibrate(train, objective="tilt")
    r.save(tmp / "p.json")
    back = incal.load(tmp / "p.json")
    assert back.to_json() == r.to_json()
    assert np.array_equal(back.x, r.x) and back.x_names == r.x_names
    assert back.label == ""
    assert back.evaluate(train).inclination == r.evaluate(train).inclination


def test_to_dict_holds_everything(train: incal.StandData) -> None:
    d = incal.calibrate(train, objective="tilt").to_dict()
    for k in ["success", "status", "message", "nit", "nfev", "njev", "cost", "x", "x_names",
              "params", "covariance", "identifiability", "label", "warnings", "report"]:
        assert k in d
    assert d["covariance"].shape == (9, 9)
    assert d["covariance_names"] == d["x_names"]
    assert d["covariance_estimator"] == "sandwich"
    assert d["identifiability"]["rank"] == 8  # 9 parameters, the scale of Kg unseen


def test_settings_reach_the_method(train: incal.StandData) -> None:
    r = incal.calibrate(train, objective="tilt", algorithm="trf", max_nfev=500, tol=1e-10)
    assert r.report["stages"][0]["solver"] == "trf"  # the algorithm asked for is the one that ran
    auto = incal.calibrate(train, objective="tilt")
    assert auto.report["stages"][0]["solver"] == "lm"  # "auto" runs Levenberg-Marquardt unbounded
    r2 = incal.calibrate(train, objective="tilt", initial={"kg": 9.0, "km": 0.6})
    assert "9" in r2.report["start"]


def test_rbf_has_no_matrices(train_az: incal.StandData) -> None:
    r = incal.calibrate(train_az, method="rbf", rbf_input="angles")
    assert r.params.kind == "rbf" and r.params.Kg is None
    assert r.identifiability is None


def test_not_converged_is_raised_with_the_result(train: incal.StandData) -> None:
    with pytest.raises(incal.NotConverged) as e:
        incal.calibrate(train, objective="tilt", max_nfev=2)
    assert isinstance(e.value, RuntimeError) and isinstance(e.value, incal.CalibrationError)
    assert "did not converge" in str(e.value) and "accept_degenerate=True" in str(e.value)
    res = e.value.result
    assert isinstance(res, incal.CalibrationResult) and res.success is False
    assert res.status == "max_nfev"
    r = incal.calibrate(train, objective="tilt", max_nfev=2, accept_degenerate=True)
    assert r.success is False and normalise(r.to_json()) == normalise(res.to_json())


def test_not_determined_is_raised(train: incal.StandData) -> None:
    # every position at one attitude: the tilt objective sees almost nothing
    one = incal.StandData(
        g=np.repeat(train.g[:1], 20, axis=0) + 1e-9 * np.arange(60).reshape(20, 3),
        m=np.repeat(train.m[:1], 20, axis=0),
        inc_deg=np.repeat(train.inc_deg[:1], 20),
        az_deg=np.repeat(train.az_deg[:1], 20),
    )
    with pytest.raises((incal.NotDetermined, incal.NotConverged)) as e:
        incal.calibrate(one, objective="tilt")
    assert e.value.result is not None


def test_drop_near_vertical(train: incal.StandData) -> None:
    with pytest.raises(incal.InputError, match="drop_near_vertical=True"):
        incal.calibrate(train, objective="joint")
    r = incal.calibrate(train, objective="joint", drop_near_vertical=True)
    assert any("dropped" in w for w in r.warnings)


def test_identify_false_skips_the_report(train: incal.StandData) -> None:
    a = incal.calibrate(train, objective="tilt", identify=False)
    b = incal.calibrate(train, objective="tilt")
    assert a.identifiability is None and b.identifiability is not None
    assert a.cost == b.cost and a.x.tolist() == b.x.tolist()


def test_covariance_round_trips_and_names_its_estimator(
    train: incal.StandData, tmp_path: Path
) -> None:
    tmp = tmp_path
    r = incal.calibrate(train, method="vector")
    c = r.covariance
    assert c is not None and c.shape == (18, 18) and not c.flags.writeable
    assert r.covariance_estimator == "gauss-newton"
    assert r.covariance_names is not None and r.covariance_names[0] == "Kg_xx"
    assert np.allclose(c, c.T, rtol=0, atol=0) and np.all(np.diag(c) > 0)
    r.save(tmp / "v.json")
    back = incal.load(tmp / "v.json")
    assert back.covariance_estimator == "gauss-newton"
    assert back.covariance_names == r.covariance_names
    assert np.array_equal(back.covariance, c)
    # RBF compensation has no sensor parameters: no covariance
    rbf = incal.calibrate(train, method="rbf", drop_near_vertical=True)
    assert rbf.covariance is None and rbf.covariance_estimator is None
