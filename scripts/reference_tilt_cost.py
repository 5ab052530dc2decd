#!/usr/bin/env python3
"""Independent reference for Method I tilt (crates/calib/tests/paper_scenario.rs), and the
solve time that docs/PERFORMANCE.md compares incal's with.

Reads a stand CSV (default: `incal simulate --positions 100 --seed 7`, the paper scenario's
tilt training set, the same positions as `cargo bench -p calib --bench methods --
solve/trr/tilt/100`) and minimises sum (T_i - T0_i)^2 over a symmetric Kg and Og with scipy's
least_squares(method='trf'), from Kg = 9.8 I, Og = 0.

    reference_tilt_cost.py [STAND.csv]              final cost 0.5 sum r^2 at tight tolerances
    reference_tilt_cost.py --time [R] [STAND.csv]   CPU time per solve, median of R (default
                                                    200) solves with scipy's defaults
                                                    (ftol = xtol = gtol = 1e-8, as incal's
                                                    Method I), 2-point and analytic Jacobians

Needs numpy and scipy (pip install numpy scipy); incal itself does not.
"""
import csv
import statistics
import sys
import time

import numpy as np
from scipy.optimize import least_squares


def load(path):
    rows = list(csv.DictReader(open(path)))
    g = np.array([[float(r["gx"]), float(r["gy"]), float(r["gz"])] for r in rows])
    t0 = np.radians([float(r["inc_deg"]) for r in rows])
    return g, t0


def gain(p):
    return np.array([[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]])


def problem(g, t0):
    def residuals(p):
        c = np.linalg.solve(gain(p), (g - p[6:9]).T).T
        return np.arctan2(np.hypot(c[:, 0], c[:, 1]), c[:, 2]) - t0

    # d c / d p: c = K^-1 (g - O), so dc = -K^-1 (dK c + dO)
    units = []
    for (a, b) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]:
        e = np.zeros((3, 3))
        e[a, b] = e[b, a] = 1.0
        units.append(e)

    def jacobian(p):
        kinv = np.linalg.inv(gain(p))
        c = (kinv @ (g - p[6:9]).T).T
        rho2 = c[:, 0] ** 2 + c[:, 1] ** 2
        rho = np.sqrt(rho2)
        r2 = rho2 + c[:, 2] ** 2
        # dT/dc for T = atan2(rho, cz)
        dt = np.stack([c[:, 0] * c[:, 2] / rho, c[:, 1] * c[:, 2] / rho, -rho], axis=1)
        dt /= r2[:, None]
        cols = [-(dt * (kinv @ (e @ c.T)).T).sum(axis=1) for e in units]
        cols += list((-(dt @ kinv)).T)
        return np.stack(cols, axis=1)

    return residuals, jacobian


X0 = np.array([9.8, 9.8, 9.8, 0, 0, 0, 0, 0, 0], dtype=float)


def cost(path):
    residuals, _ = problem(*load(path))
    res = least_squares(residuals, X0, method="trf", ftol=1e-15, xtol=1e-15, gtol=1e-15)
    print(f"{res.cost:.12e}  ({res.status}: {res.message}; nfev {res.nfev})")


def timing(path, repeat):
    residuals, jacobian = problem(*load(path))
    for name, jac in [("2-point", "2-point"), ("analytic", jacobian)]:
        times = []
        for _ in range(repeat):
            t = time.process_time()
            res = least_squares(residuals, X0, jac=jac, method="trf")
            times.append(time.process_time() - t)
        print(
            f"scipy trf, {name} Jacobian: {statistics.median(times) * 1e6:.0f} us CPU per solve "
            f"(median of {repeat}); cost {res.cost:.10e}, nfev {res.nfev}, njev {res.njev}"
        )


if __name__ == "__main__":
    args = sys.argv[1:]
    if args and args[0] == "--time":
        args = args[1:]
        repeat = int(args.pop(0)) if args and args[0].isdigit() else 200
        timing(args[0] if args else "train.csv", repeat)
    else:
        cost(args[0] if args else "train.csv")
