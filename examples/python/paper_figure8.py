"""The paper's Figure 8 from Python: Method I on P_g (the tilt objective, least squares by
Trust-Region-Reflective), the inclination error of each test position, on a noisy test set
and on its clean twin (the figure ``incal reproduce`` draws as
``results/paper/fig8_inclination.svg``, here for one simulated stand).

    python examples/python/paper_figure8.py [--seed 7] [--out fig8.png]

Needs matplotlib (``pip install matplotlib``).
"""
from __future__ import annotations

import argparse

import numpy as np

import incal


def main() -> None:
    ap = argparse.ArgumentParser(description="Paper Figure 8 (Method I on P_g) from Python")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--out", default="fig8_inclination.png")
    args = ap.parse_args()

    train = incal.simulate(role="train", set="tilt", seed=args.seed)
    noisy = incal.simulate(role="test", set="tilt", seed=args.seed)
    clean = incal.simulate(role="test", set="tilt", seed=args.seed, noiseless=True)
    fit = incal.calibrate(train, method="trr", objective="tilt", param="symmetric",
                          algorithm="trf")
    e_noisy = fit.evaluate(noisy)
    e_clean = fit.evaluate(clean)
    assert e_noisy.inclination is not None and e_clean.inclination is not None
    print(f"{fit.label}: {fit.message}; cost {fit.cost:.6e}")
    print(f"mean |inclination error|: noisy test {e_noisy.inclination.mean:.4f} deg "
          f"(paper 0.039), clean test {e_clean.inclination.mean:.4f} deg")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    k = np.arange(1, len(noisy) + 1)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(k, e_noisy.inc_errors_deg, "-o", ms=4, label="noisy test")
    ax.plot(k, e_clean.inc_errors_deg, "s", ms=4, label="clean test")
    ax.axhline(0, color="grey", lw=0.5)
    ax.set_xlabel("test position")
    ax.set_ylabel("inclination error (deg)")
    ax.set_title("Method I on P_g (tilt objective): inclination error per test position")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
