"""The field parameter file (``incal-field/1``): Python's ``FieldResult.save`` writes the
file ``incal calibrate-field`` writes for the same shots and settings, byte for byte;
``incal.field.load`` reads it back to the angles ``incal angles-field`` prints; a bad file
raises ``incal.InputError`` naming the key."""
from __future__ import annotations

import json
import subprocess
from pathlib import Path
from typing import List

import numpy as np
import pytest

import incal

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(
    "flags,settings",
    [
        ([], {}),
        (["--stage", "aligned"], {"stage": "aligned"}),
        (["--nonlinear", "auto"], {"nonlinear": "auto"}),
        (["--dip-deg", "60"], {"dip_deg": 60.0}),
    ],
    ids=["joint", "aligned", "auto", "dip-known"],
)
def test_save_writes_the_clis_file(cli: Path, tmp: Path, flags: List[str], settings: dict) -> None:
    shots = tmp / "shots.csv"
    r = subprocess.run(
        [str(cli), "simulate-shots", "--experiment", str(REPO / "experiments/field.toml"),
         "--seed", "4", "--out", str(shots)],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    r = subprocess.run(
        [str(cli), "calibrate-field", "--shots", str(shots), "--axis", "z", *flags,
         "--out", str(tmp / "cli.json")],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    fit = incal.field.calibrate(incal.read_shots(shots), "z", **settings)
    fit.save(tmp / "py.json")
    assert (tmp / "py.json").read_text() == (tmp / "cli.json").read_text()

    p = incal.field.load(tmp / "py.json")
    assert p.axis == "z" and p.stage == fit.stage
    assert p.dip_deg == fit.dip_deg
    np.testing.assert_array_equal(p.Km, fit.Km)
    r = subprocess.run(
        [str(cli), "angles-field", "--shots", str(shots), "--params", str(tmp / "cli.json"),
         "--json"],
        capture_output=True, text=True,
    )
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    a = p.angles(incal.read_shots(shots))
    # the same arithmetic in Rust on both paths: equal to the last bit
    np.testing.assert_array_equal(a.inc_deg, [x["inc_deg"] for x in rows])
    np.testing.assert_array_equal(a.az_deg, [x["az_deg"] for x in rows])
    assert p.to_dict()["format"] == "incal-field/1"


def test_a_bad_file_names_the_key(tmp: Path) -> None:
    good = (REPO / "crates/formats/tests/fixtures/field.json").read_text()
    bad = good.replace('"stage": "joint"', '"stage": "bogus"', 1)
    (tmp / "bad.json").write_text(bad)
    with pytest.raises(incal.InputError, match="at `stage`"):
        incal.field.load(tmp / "bad.json")
    bad = good.replace('"dip_deg": 59.95092395917706', '"dip_deg": 500', 1)
    (tmp / "bad.json").write_text(bad)
    with pytest.raises(incal.InputError, match="at `dip_deg`"):
        incal.field.load(tmp / "bad.json")
