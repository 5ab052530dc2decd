"""simulate, run, bound, the field calibration, and Ctrl-C."""
from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import incal

REPO = Path(__file__).resolve().parents[2]

SMALL = """
name = "small"
seed = 3
trials = 3
[scenario]
train_positions = 30
test_positions = 10
[[methods]]
method = "trr"
objective = "tilt"
[[methods]]
method = "vector"
"""


def test_simulate_is_seeded() -> None:
    a = incal.simulate(seed=1, positions=10)
    b = incal.simulate(seed=1, positions=10)
    c = incal.simulate(seed=2, positions=10)
    assert np.array_equal(a.g, b.g) and not np.array_equal(a.g, c.g)
    assert a.tf_deg is not None and len(a) == 10
    clean = incal.simulate(seed=1, positions=10, noiseless=True)
    assert np.array_equal(clean.inc_deg, a.inc_deg) and not np.array_equal(clean.g, a.g)
    assert len(incal.simulate(REPO / "experiments" / "paper.toml", role="test")) == 25


def test_simulate_from_toml_text() -> None:
    s = incal.simulate(SMALL)
    assert len(s) == 30


def test_read_stand_round_trip(tmp: Path) -> None:
    a = incal.simulate(seed=4, positions=10)
    a.save(tmp / "a.csv")
    b = incal.read_stand(tmp / "a.csv")
    for k in ["g", "m", "inc_deg", "az_deg", "tf_deg"]:
        assert np.array_equal(getattr(a, k), getattr(b, k))
    s = incal.simulate_shots(seed=4)
    s.save(tmp / "s.csv")
    t = incal.read_shots(tmp / "s.csv")
    assert np.array_equal(s.g, t.g) and np.array_equal(s.group, t.group)


def test_run_returns_records_and_summary(tmp: Path) -> None:
    r = incal.run(SMALL, as_frame=False)
    assert r.name == "small" and r.kind == "stand" and r.trials == 3 and r.cells == 1
    assert r.rows == ("trr tilt symmetric", "vector symmetric")
    assert len(r.records["trial"]) == 6
    assert set(r.records["method"]) == set(r.rows)
    assert r.threads >= 1 and r.out is None
    assert len(r.summary["method"]) == 2
    # the seed and trials overrides, and the same records for the same seed
    r2 = incal.run(SMALL, trials=2, seed=3, out=tmp / "o", as_frame=False)
    assert len(r2.records["trial"]) == 4 and (tmp / "o" / "summary.md").exists()
    for k in r2.records:
        a, b = r.records[k][:4], r2.records[k]
        if a.dtype == object:
            assert list(a) == list(b)
        elif not k.endswith("_s"):
            assert np.array_equal(a, b, equal_nan=True), k


def test_run_gives_a_dataframe_with_pandas() -> None:
    pd = pytest.importorskip("pandas")
    r = incal.run(SMALL, trials=1)
    assert isinstance(r.records, pd.DataFrame)


def test_run_stops_on_ctrl_c() -> None:
    big = SMALL.replace("trials = 3", "trials = 100000")
    t = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.monotonic()
    t.start()
    with pytest.raises(KeyboardInterrupt):
        incal.run(big)
    assert time.monotonic() - start < 30


def test_bound() -> None:
    b = incal.bound(trials=2, as_frame=False)
    assert list(b["data"])[:2] == ["tilt", "azimuth"] or len(b["data"]) >= 2
    assert np.all(b["inc_clean_deg"][np.isfinite(b["inc_clean_deg"])] > 0)
    assert b["cell"].dtype == np.int64


def test_field_calibration_and_loo() -> None:
    shots = incal.simulate_shots(seed=1)
    assert len(shots) == 24
    cal = incal.field.calibrate(shots, axis="z")
    assert cal.success and cal.stage == "joint" and cal.axis == "z"
    assert cal.Kg.shape == (3, 3) and cal.Om.shape == (3,)
    assert abs(np.linalg.norm(cal.pointing_axis) - 1) < 1e-12
    assert len(cal.groups) == 2 and cal.groups[0].shots == 8
    assert cal.solve is not None and cal.solve["converged"]
    a = cal.angles(shots)
    assert a.inc_deg.shape == (24,) and a.az_deg is not None
    ev = cal.evaluate(shots)
    assert ev.group_spread_deg > 0 and len(ev.groups) == 2
    loo = incal.field.loo(shots, axis="z")
    assert 0 < loo.accuracy_deg < 2 and loo.error_deg.shape == (16,)
    assert loo.accuracy_deg == pytest.approx(float(np.mean(loo.error_deg)))
    again = cal.loo(shots)
    assert again.accuracy_deg == pytest.approx(loo.accuracy_deg, rel=1e-3)
    assert "FieldResult(axis='z'" in repr(cal)
    assert "acc" in cal.to_dict()
    auto = incal.field.calibrate(shots, axis="z", nonlinear="auto")
    assert auto.selection is not None and cal.selection is None


def test_field_on_a_stand_through_calibrate(train: incal.StandData) -> None:
    r = incal.calibrate(train, method="field", accept_degenerate=True)
    assert r.params.Km is not None


SITE = (
    "latitude_deg = 60\ng_m_s2 = 9.80665\nb_nt = 50000\ndip_deg = 72\n"
    'declination_deg = -4\nconvergence_deg = 0\ndepth_unit = "m"\nazimuth_reference = "true"\n'
)


def test_survey(tmp: Path) -> None:
    src = REPO / "crates" / "survey" / "tests" / "data" / "well1_wellpath.csv"
    (tmp / "site.toml").write_text(SITE)
    s = incal.survey(src, tmp / "site.toml", as_frame=False)
    assert s.summary["stations"] == 268
    assert abs(s.summary["semi_axes_hla_m"][1] - 95.258) < 1e-3
    assert len(s.tables["stations"]["md"]) == 268
    s3 = incal.survey(src, tmp / "site.toml", sigma=3.0, out=tmp / "o", as_frame=False)
    assert abs(s3.summary["semi_axes_hla_m"][1] - 3 * s.summary["semi_axes_hla_m"][1]) < 1e-9
    assert (tmp / "o" / "summary.json").exists()
    with pytest.raises(incal.InputError, match="sigma"):
        incal.survey(src, tmp / "site.toml", sigma=-1.0)
    with pytest.raises(incal.InputError, match="nope.toml"):
        incal.survey(src, tmp / "nope.toml")


def test_survey_with_a_saved_calibration(tmp: Path) -> None:
    """A calibration saved from Python carries its covariance into ``incal.survey``: its
    terms replace the tool model's sensor terms; a file without one is an InputError
    saying how to get one."""
    import json

    src = REPO / "crates" / "survey" / "tests" / "data" / "well1_wellpath.csv"
    (tmp / "site.toml").write_text(SITE)
    train = incal.simulate(role="train", set="tilt", seed=7)
    az = incal.simulate(role="train", set="azimuth", seed=7)
    fit = incal.calibrate(train, method="vector", azimuth_data=az)
    fit.save(tmp / "pv.json")
    s = incal.survey(src, tmp / "site.toml", params=tmp / "pv.json", as_frame=False)
    assert "sensor terms from the calibration" in s.summary["tool_model"]
    sources = s.tables["sources"]["source"]
    assert any(str(c).startswith("CAL-E") for c in sources)
    assert not any(str(c) == "ABZ" for c in sources)
    doc = json.loads((tmp / "pv.json").read_text())
    del doc["report"]["covariance"]
    (tmp / "nocov.json").write_text(json.dumps(doc))
    with pytest.raises(incal.InputError, match="no parameter covariance"):
        incal.survey(src, tmp / "site.toml", params=tmp / "nocov.json")
