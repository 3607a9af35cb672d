#!/usr/bin/python3
"""What happened to each obstacle of one obstacle trial, from `evaluate --timeseries` output.

For every obstacle: its smallest true clearance and when, the body point (PSP) the controller
pushed then, how close the obstacle's centre came to the base axis (the first --base-height of
the straight arm, which a body fixed at its base can hardly move), the tendons at their length
limits at the contact, and the largest tendon speed commanded in the --window seconds before it.

  evaluate --scenario obstacles_multi --trials 1 --timeseries /tmp/t.csv
  scripts/trial_report.py /tmp/t.csv
"""
import argparse
import math

from timeseries import config_value, load


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("timeseries", help="CSV of evaluate --timeseries")
    parser.add_argument("--base-height", type=float, default=0.05,
                        help="length of the base axis considered [m] (default 0.05)")
    parser.add_argument("--window", type=float, default=2.0,
                        help="seconds before the closest approach for the speed [s] (default 2)")
    parser.add_argument("--tendon-limit", type=float,
                        default=config_value("manipulator.yaml", "manipulator", "tendon_max"),
                        help="tendon length limit |l_ij| [m] (default: config/manipulator.yaml)")
    parser.add_argument("--margin", type=float, default=5e-4,
                        help="within this of the limit counts as at it [m] (default 5e-4)")
    args = parser.parse_args()
    ts = load(args.timeseries)
    rows = [{k: float(v[i]) for k, v in ts.items()} for i in range(len(ts["t"]))]
    if not rows:
        raise SystemExit("%s: no samples" % args.timeseries)
    tendon_names = [k[len("x_true_"):] for k in ts if k.startswith("x_true_")]
    tendons = len(tendon_names)
    obstacles = sum(1 for k in rows[0] if k.startswith("obstacle_") and k.endswith("_clearance"))
    print("%d samples, %d tendons, %d obstacles" % (len(rows), tendons, obstacles))
    for o in range(obstacles):
        placed = [r for r in rows if math.isfinite(r["obstacle_%d_clearance" % o])]
        if not placed:
            print("obstacle %d: never placed" % o)
            continue
        worst = min(placed, key=lambda r: r["obstacle_%d_clearance" % o])
        t = worst["t"]

        def base_distance(r):
            x, y, z = (r["obstacle_%d_%s" % (o, a)] for a in "xyz")
            h = min(max(z, 0.0), args.base_height)
            return math.sqrt(x * x + y * y + (z - h) ** 2), h

        near = min(placed, key=lambda r: base_distance(r)[0])
        d, h = base_distance(near)
        pinned = [j for j in tendon_names
                  if abs(worst["x_true_" + j]) >= args.tendon_limit - args.margin]
        before = [r for r in rows if t - args.window <= r["t"] <= t]
        speed = max(max(abs(r["u_" + j]) for j in tendon_names) for r in before)
        print("obstacle %d: min clearance %.1f mm at t = %.2f s (PSP %d); centre %.1f mm from "
              "the base axis at height %.1f mm (t = %.2f s); tendons within %.1f mm of their "
              "limits at the minimum: %s; max |u| over the %.1f s before: %.1f mm/s" % (
                  o, 1e3 * worst["obstacle_%d_clearance" % o], t,
                  int(worst["obstacle_%d_psp" % o]), 1e3 * d, 1e3 * h, near["t"], 1e3 * args.margin,
                  "%d of %d %s" % (len(pinned), tendons, pinned), args.window, 1e3 * speed))


if __name__ == "__main__":
    main()
