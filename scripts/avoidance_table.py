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
           ("no_lateral", "default without the sideways escape"),
           ("no_escape", "default without the escape from pinned poses (the default before it)"),
           ("default", "**default**: qp, centering, unwinding, 0.5 s look-ahead, sideways escape 0.5, "
            "escape from pinned poses 2 s")]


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
    extra(directory, range(4, 11),
          "Default on seeds 4-10. Not held out: seeds 1-10 were looked at (with intermediate "
          "versions) to choose the 0.5 s look-ahead over 1 s, the cells with a collision before "
          "the sideways escape (bottom seeds 3, 8; multi seeds 1, 2, 3, 7, 9) to choose its 0.5, "
          "and all of them to check the escape from pinned poses (its 8 instants were chosen on "
          "seed 1).")
    extra(directory, range(11, 21),
          "Default on seeds 11-20, held out for every parameter but the escape from pinned poses, "
          "which was made for the one collision they had without it: seed 18 trial 845 (-5.4 mm; "
          "docs/avoidance.md, \"Escape from pinned poses\"), tried on the first 846 trials of "
          "seed 18; with its narrowed test alone that trial collided again, which led to "
          "searching again while its obstacle is near. The escape's first version passed "
          "0.2 mm from a sphere in multi seed 14 (this one: 13.3 mm).")
    extra(directory, range(21, 31),
          "Default on seeds 21-30, held out: first run without the escape, when their one "
          "collision (seed 26 trial 940, -4.9 mm) was a sphere passing 19.6 mm from the base axis "
          "at 5 mm height, which touches the body whatever the tendons do; it led to the base "
          "keep-out rule of the scenarios (docs/avoidance.md). Run again with the escape's first "
          "version and with this one.")
    extra(directory, range(31, 41),
          "Default on seeds 31-40, held out: run once without the escape (0 collisions; smallest "
          "clearance 4.1 mm bottom, 20.6 mm middle, 3.4 mm multi), then with the escape's first "
          "version (0 collisions) and with this one.")
    extra(directory, range(41, 51),
          "Default on seeds 41-50, held out: first run with this version (the escape search only "
          "for pins by the length limits, kept while its obstacle is near).")


def extra(directory, seeds, caption):
    runs_by_scenario = [(label, [load(directory, scenario, "default", seed) for seed in seeds])
                        for scenario, label in SCENARIOS]
    if all(r is None for _, runs in runs_by_scenario for r in runs):
        return
    print()
    print(caption)
    print()
    print("| scenario | collisions per seed | total | min clearance p5 [mm], lowest | "
          "smallest clearance of any trial [mm] | final tip error p95 [mm], highest | "
          "steps that ran the escape search [%], highest |")
    print("|---|---|---|---|---|---|---|")
    for label, runs in runs_by_scenario:
        done = [r for r in runs if r is not None]
        if not done:
            continue
        searched = [r.get("escape_search_step_fraction") for r in done]
        print("| %s | %s | %d / %d | %.1f | %.1f | %.2f | %s |" % (
            label, joined(runs, "collisions", lambda v: "%d" % v),
            sum(r["collisions"] for r in done), 1000 * len(done),
            1e3 * min(r["min_clearance_p5"] for r in done),
            1e3 * min(r["min_clearance_min"] for r in done),
            1e3 * max(r["final_tip_error_p95"] for r in done),
            "-" if None in searched else "%.2f" % (100 * max(searched))))

if __name__ == "__main__":
    main()
