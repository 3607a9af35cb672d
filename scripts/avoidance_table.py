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
           ("priority", "priority, centering, unwinding, 1 s look-ahead"),
           ("no_lookahead", "default without the look-ahead"),
           ("no_lateral", "default without the sideways escape"),
           ("no_escape", "default without the escape from pinned poses"),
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
    directory = sys.argv[1] if len(sys.argv) > 1 else "output/avoidance"
    seeds = [k for k in range(1, 51) if load(directory, SCENARIOS[0][0], "default", k) is not None]
    run = "scripts/avoidance_table" if len(seeds) == 50 else "DEFAULT_SEEDS=%d scripts/avoidance_table" % len(seeds)
    print("Produced by `" + run + "`: each cell is `evaluate "
          "--scenario S --trials 1000 --seed K --json F [--set ...]`, the rows' `--set` options are "
          "in the script and in docs/avoidance.md; the JSON summaries go to output/avoidance/.")
    print()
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
          "Default on seeds %s. Not held out: seeds 1-10 were looked at to choose the look-ahead "
          "(0.5 s), the sideways escape (0.5) and the escape's 8 instants.")
    extra(directory, range(11, 51), "Default on seeds %s, held out for every parameter.")


def extra(directory, seeds, caption):
    """The default's table over the seeds that were run (caption: %s = their range)."""
    seeds = [seed for seed in seeds
             if any(load(directory, scenario, "default", seed) for scenario, _ in SCENARIOS)]
    if not seeds:
        return
    caption = caption % ("%d-%d" % (seeds[0], seeds[-1]))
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
