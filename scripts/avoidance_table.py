#!/usr/bin/python3
"""Markdown table of the obstacle scenarios from the evaluator's JSON summaries.

usage: avoidance_table.py DIR   (DIR holds <scenario>_<config>_<seed>.json, see
scripts/avoidance_table)
"""
import json
import os
import sys

SCENARIOS = [("obstacle_bottom", "obstacle_bottom (Fig. 6a)"),
             ("obstacle_middle", "obstacle_middle (Fig. 6b)"),
             ("obstacles_multi", "obstacles_multi (3 spheres)")]
CONFIGS = [("paper", "paper: Eq. 14 sum, no centering, no look-ahead"),
           ("priority", "priority, centering, unwinding, 1 s look-ahead (the default before qp)"),
           ("no_lookahead", "default without the look-ahead"),
           ("default", "**default**: qp, centering, unwinding, 0.5 s look-ahead")]
HELD_OUT = range(4, 11)


def load(directory, scenario, config, seed):
    path = os.path.join(directory, "%s_%s_%d.json" % (scenario, config, seed))
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def joined(runs, key, fmt):
    return " / ".join("-" if r is None or r.get(key) is None else fmt(r[key]) for r in runs)


def main():
    directory = sys.argv[1] if len(sys.argv) > 1 else "docs/avoidance"
    print("| scenario | controller | collisions (seeds 1 / 2 / 3) | collisions, avoidance off "
          "(seed 1) | min clearance p5 [mm] | final tip error p95 [mm] | time to target p50 [s] |")
    print("|---|---|---|---|---|---|---|")
    for scenario, label in SCENARIOS:
        off = load(directory, scenario, "off", 1)
        for config, config_label in CONFIGS:
            runs = [load(directory, scenario, config, seed) for seed in (1, 2, 3)]
            if all(r is None for r in runs):
                continue
            print("| %s | %s | %s | %s | %s | %s | %s |" % (
                label, config_label, joined(runs, "collisions", lambda v: "%d" % v),
                "-" if off is None else "%d" % off["collisions"],
                joined(runs, "min_clearance_p5", lambda v: "%.1f" % (1e3 * v)),
                joined(runs, "final_tip_error_p95", lambda v: "%.2f" % (1e3 * v)),
                joined(runs, "time_to_target_p50", lambda v: "%.1f" % v)))
    print()
    print("Default on the held-out seeds %d-%d (not used to choose any parameter):" %
          (HELD_OUT[0], HELD_OUT[-1]))
    print()
    print("| scenario | collisions per seed | total | min clearance p5 [mm], lowest | "
          "final tip error p95 [mm], highest |")
    print("|---|---|---|---|---|")
    for scenario, label in SCENARIOS:
        runs = [load(directory, scenario, "default", seed) for seed in HELD_OUT]
        done = [r for r in runs if r is not None]
        if not done:
            continue
        print("| %s | %s | %d / %d | %.1f | %.2f |" % (
            label, joined(runs, "collisions", lambda v: "%d" % v),
            sum(r["collisions"] for r in done), 1000 * len(done),
            1e3 * min(r["min_clearance_p5"] for r in done),
            1e3 * max(r["final_tip_error_p95"] for r in done)))


if __name__ == "__main__":
    main()
