"""What a Method I tilt calibration of 100 positions costs from Python, against the same
fit in Rust and against scipy's least_squares on the same problem, in one process.

    python python/bench/bench_calibrate.py [--repeat 2000] [--rounds 15] [--scipy-repeat 100]

- Rust: ``incal._incal.bench_fit`` runs the exact pipeline of ``incal.calibrate`` (settings
  table -> plan -> fit -> parameter file, identifiability on) ``repeat`` times in a Rust
  loop: seconds per fit, no Python between fits.
- Python: ``incal.calibrate(data, objective="tilt", param="symmetric")``, per call.
- scipy: ``least_squares(method="trf")`` from the same start (Kg = 9.8 I, Og = 0), scipy's
  default tolerances and 2-point Jacobian, on the Method I tilt residuals in numpy.

CPU time of the calling thread (time.thread_time: the fits run on it, and unlike the wall
clock it does not count other processes' time on a shared machine); Rust and Python
interleaved round by round, medians over rounds; the overhead is Python minus Rust. scipy
is timed the same way (numpy's BLAS is single-threaded at these sizes).
"""
from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import incal
from incal import _incal

SETTINGS = {"objective": "tilt", "param": "symmetric"}


# CPU seconds of this thread: every fit runs on the calling thread (the GIL released, no
# other thread), and the CPU clock does not count the time other processes take the core
# (the wall clock of a shared machine does)
clock = time.thread_time


def batches(f, repeat: int, n_batches: int = 9) -> float:  # type: ignore[no-untyped-def]
    """Median over batches of the mean CPU seconds per call of ``f``."""
    per = []
    for _ in range(n_batches):
        t = clock()
        for _ in range(repeat):
            f()
        per.append((clock() - t) / repeat)
    return statistics.median(per)


def main() -> None:
    ap = argparse.ArgumentParser(description="Python vs Rust vs scipy, Method I tilt, N = 100")
    ap.add_argument("--repeat", type=int, default=500)
    ap.add_argument("--scipy-repeat", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=15)
    a = ap.parse_args()

    data = incal.simulate(role="train", set="tilt", seed=7, positions=100)
    incal.calibrate(data, **SETTINGS)  # warm up
    # interleaved rounds (the machine's load moves both alike): per round the mean of
    # `repeat` fits in a Rust loop, then of `repeat` calls from Python
    for identify in (True, False):
        rust_r, py_r = [], []
        for _ in range(a.rounds):
            t = clock()
            _incal.bench_fit(data, "trr", SETTINGS, a.repeat, identify)
            rust_r.append((clock() - t) / a.repeat)
            t = clock()
            for _ in range(a.repeat):
                incal.calibrate(data, identify=identify, **SETTINGS)
            py_r.append((clock() - t) / a.repeat)
        rust, py = statistics.median(rust_r), statistics.median(py_r)
        diffs = [p - r for p, r in zip(py_r, rust_r)]
        print(f"identifiability {'on (the default, as the CLI)' if identify else 'off (identify=False)'}:")
        print(f"  Rust, the same fit in a Rust loop:  {rust * 1e6:8.2f} us per fit (median of {a.rounds} rounds of {a.repeat})")
        print(f"  Python, incal.calibrate(...):        {py * 1e6:8.2f} us per call")
        print(f"  overhead of the Python call:         {(py - rust) * 1e6:8.2f} us "
              f"(per round: median {statistics.median(diffs) * 1e6:.2f}, "
              f"min {min(diffs) * 1e6:.2f}, max {max(diffs) * 1e6:.2f} us)")

    try:
        from scipy.optimize import least_squares
    except ImportError:
        print("scipy not installed: no comparison")
        return
    g, t0 = data.g, np.radians(data.inc_deg)

    def residuals(p: np.ndarray) -> np.ndarray:
        k = np.array([[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]])
        c = np.linalg.solve(k, (g - p[6:9]).T).T
        return np.arctan2(np.hypot(c[:, 0], c[:, 1]), c[:, 2]) - t0

    x0 = np.array([9.8, 9.8, 9.8, 0, 0, 0, 0, 0, 0], dtype=float)
    res = least_squares(residuals, x0, method="trf")
    sp = batches(lambda: least_squares(residuals, x0, method="trf"), a.scipy_repeat, 5)
    fit = incal.calibrate(data, **SETTINGS)
    py = batches(lambda: incal.calibrate(data, **SETTINGS), a.repeat)
    print(f"scipy least_squares(method='trf'):    {sp * 1e6:8.0f} us per solve "
          f"(cost {res.cost:.10e}, nfev {res.nfev})")
    print(f"incal cost {fit.cost:.10e} (relative difference {abs(fit.cost - res.cost) / res.cost:.1e})")
    print(f"scipy / incal.calibrate (identifiability on): {sp / py:6.1f}x")


if __name__ == "__main__":
    main()
