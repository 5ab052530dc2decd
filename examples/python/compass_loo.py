"""Score a compass-and-clinometer's calibration by leave-one-out, without a stand.

Each grouped shot is held out, the device recalibrated on the rest, and the angle between
the held-out shot's pointing direction and the mean of the rest of its group is its
error; the mean over grouped shots is the LOO accuracy DistoX users quote. The script
compares the three stages of the field calibration (ellipsoid only, aligned, joint) on a
shots file, or on the shots of a simulated low-cost MEMS device.

    python examples/python/compass_loo.py [SHOTS.csv] [--axis y] [--seed 1]

SHOTS.csv: ``gx,gy,gz,mx,my,mz,group[,temp_c]``, group -1 for a free shot.
"""
from __future__ import annotations

import argparse

import incal


def main() -> None:
    ap = argparse.ArgumentParser(description="Leave-one-out scores of a field calibration")
    ap.add_argument("shots", nargs="?", help="shots CSV (default: simulated)")
    ap.add_argument("--axis", default=None, help="pointing axis: z (probe), y (DistoX)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()

    if args.shots:
        shots = incal.read_shots(args.shots)
        axis = args.axis or "y"
    else:
        shots = incal.simulate_shots(seed=args.seed)
        axis = args.axis or "z"
    print(f"{shots!r}, pointing axis {axis}")
    print(f"{'stage':<10} {'LOO mean':>9} {'LOO rms':>8} {'LOO max':>8} {'spread':>8}  (deg)")
    for stage in ["ellipsoid", "aligned", "joint"]:
        cal = incal.field.calibrate(shots, axis=axis, stage=stage)
        loo = incal.field.loo(shots, axis=axis, stage=stage)
        ev = cal.evaluate(shots)
        print(f"{stage:<10} {loo.accuracy_deg:>9.3f} {loo.rms_deg:>8.3f} {loo.max_deg:>8.3f} "
              f"{ev.group_spread_deg:>8.3f}")
    cal = incal.field.calibrate(shots, axis=axis)
    worst = int(loo.index[loo.error_deg.argmax()])
    print(f"joint: dip {cal.dip_deg:.2f} deg, pointing axis {cal.axis_misalignment_deg:.2f} deg "
          f"off {axis}; worst held-out shot: row {worst} ({loo.error_deg.max():.3f} deg)")


if __name__ == "__main__":
    main()
