#!/usr/bin/python3
"""Markdown results table from the evaluator's JSON summaries (output/estimation/*.json).

usage: estimation_table.py DIR   (prints the table; see scripts/make_estimation_figures)
"""
import json
import os
import sys

ROWS = [
    # file stem, scenario, estimator, update
    ("zero_input_normalised_innovation", "zero_input",
     "staged, normalised innovation (default)", "iterated (5)"),
    ("zero_input_staged", "zero_input", "staged, filtered residual", "iterated (5)"),
    ("zero_input_paper", "zero_input", "paper (single-sample test)", "iterated (5)"),
    ("zero_input_standard", "zero_input", "standard (all N from start)", "iterated (5)"),
    ("zero_input_normalised_innovation_ekf1", "zero_input", "staged, normalised innovation",
     "plain EKF (1)"),
    ("zero_input_staged_ekf1", "zero_input", "staged, filtered residual", "plain EKF (1)"),
    ("zero_input_paper_ekf1", "zero_input", "paper (single-sample test)", "plain EKF (1)"),
    ("zero_input_standard_ekf1", "zero_input", "standard (all N from start)", "plain EKF (1)"),
    ("circle_normalised_innovation", "circle", "staged, normalised innovation (default)",
     "iterated (5)"),
    ("circle_staged", "circle", "staged, filtered residual", "iterated (5)"),
    ("circle_paper", "circle", "paper (single-sample test)", "iterated (5)"),
    ("circle_standard", "circle", "standard (all N from start)", "iterated (5)"),
]


def mm(v):
    return "n/a" if v is None else "%.2f" % (1e3 * v)


def frac(v):
    return "n/a" if v is None else "%.3f" % v


def sec(v):
    return "never" if v is None else "%.2f" % v


def main():
    directory = sys.argv[1] if len(sys.argv) > 1 else "docs/estimation"
    print("| scenario | estimator | update | trials | converged_fraction | state_error_max p50 / "
          "p95 [mm] | tip_rmse [mm] | circle: tip_rmse_tracking [mm] | "
          "time_to_full_activation p50 [s] | impossible_state_fraction | "
          "wrong_state_converged_tip_fraction | premature_activation_fraction | wall_time_s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for stem, scenario, estimator, update in ROWS:
        path = os.path.join(directory, stem + ".json")
        if not os.path.exists(path):
            continue
        with open(path) as f:
            j = json.load(f)
        print("| %s | %s | %s | %d | %s | %s / %s | %s | %s | %s | %s | %s | %s | %.1f |" % (
            scenario, estimator, update, j["trials"], frac(j["converged_fraction"]),
            mm(j["state_error_max_p50"]), mm(j["state_error_max_p95"]), mm(j["tip_rmse"]),
            mm(j.get("tip_rmse_tracking")) if scenario == "circle" else "",
            sec(j["time_to_full_activation_p50"]), frac(j["impossible_state_fraction"]),
            frac(j["wrong_state_converged_tip_fraction"]),
            frac(j["premature_activation_fraction"]), j["wall_time_s"]))


if __name__ == "__main__":
    main()
