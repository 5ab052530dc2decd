"""An independent check: scipy's least_squares on the Method I tilt objective, written here
in numpy, reaches the same cost from the same start (Kg = 9.8 I, Og = 0)."""
from __future__ import annotations

import numpy as np
import pytest

import incal

scipy_optimize = pytest.importorskip("scipy.optimize")


def tilt_problem(data: incal.StandData):  # type: ignore[no-untyped-def]
    g, t0 = data.g, np.radians(data.inc_deg)

    def residuals(p: np.ndarray) -> np.ndarray:
        k = np.array([[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]])
        c = np.linalg.solve(k, (g - p[6:9]).T).T
        return np.arctan2(np.hypot(c[:, 0], c[:, 1]), c[:, 2]) - t0

    return residuals


X0 = np.array([9.8, 9.8, 9.8, 0, 0, 0, 0, 0, 0], dtype=float)


@pytest.mark.parametrize("seed", [7, 8])
def test_same_cost_as_scipy(seed: int) -> None:
    data = incal.simulate(seed=seed, positions=100)
    ref = scipy_optimize.least_squares(
        tilt_problem(data), X0, method="trf", ftol=1e-15, xtol=1e-15, gtol=1e-15
    )
    for algorithm in ["auto", "trf"]:
        r = incal.calibrate(data, objective="tilt", param="symmetric", algorithm=algorithm)
        assert r.cost == pytest.approx(ref.cost, rel=1e-8)
        # the same minimum: the residuals of incal's parameters give its cost
        p = dict(zip(r.x_names, r.x))
        x = np.array([p[n] for n in ["Kg_xx", "Kg_yy", "Kg_zz", "Kg_xy", "Kg_xz", "Kg_yz",
                                     "Og_x", "Og_y", "Og_z"]])
        assert 0.5 * np.sum(tilt_problem(data)(x) ** 2) == pytest.approx(r.cost, rel=1e-8)
