#!/usr/bin/python3
"""The scaling benchmarks (bench/scaling.cpp) as a table and a log-log figure.

Runs `bench_scaling` (median of 3 repetitions, CPU time) unless --json names an earlier run's
output, then writes
  docs/benchmarks_scaling.md   the times per N (and per M), the fitted growth exponents, the goals
  docs/benchmarks_scaling.png  time against N (M = 1) and against M (N = 3, 10), log-log
A growth exponent is the slope of a least-squares line through log(time) against log(N) or
log(M): 1 = linear, 2 = quadratic.

usage: scripts/plot_scaling.py [--json FILE] [--docs DIR]
(build first: scripts/run_tests or build_package; Google Benchmark must be installed)
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BENCH = os.path.join(REPO, ".catkin_ws", "devel", "lib", "continuum_navigation", "bench_scaling")
SEGMENTS = [1, 2, 3, 4, 6, 8, 10]
OBSTACLES = [1, 3, 10, 30, 100]


def run_benchmarks(path):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    subprocess.run([BENCH, "--benchmark_repetitions=3", "--benchmark_report_aggregates_only=true",
                    "--benchmark_out=" + path, "--benchmark_out_format=json"], check=True,
                   stdout=subprocess.DEVNULL)


def medians(path):
    """{(benchmark, args tuple): median CPU time [us]}."""
    with open(path) as f:
        data = json.load(f)
    times = {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        match = re.match(r"BM_Scaling(\w+?)/([\d/]+)_median", b["name"])
        if not match:
            continue
        scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3}[b["time_unit"]]
        args = tuple(int(a) for a in match.group(2).split("/"))
        times[(match.group(1), args)] = b["cpu_time"] * scale
    return times, data.get("context", {})


def exponent(xs, ys):
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


def fmt(us):
    return "%.3g us" % us if us < 1000 else "%.3g ms" % (us / 1000.0)


def table(times, context, load):
    lines = []
    lines.append("Measured by `scripts/plot_scaling.py` (`bench_scaling`, median of 3 repetitions, "
                 "CPU time; machine load: %s; %s CPUs at %s MHz)." %
                 (load, context.get("num_cpus", "?"), context.get("mhz_per_cpu", "?")))
    lines.append("")
    lines.append("| N | kinematics (tips + PSP Jacobians) | staged EKF step | control step, M = 1 | "
                 "full cycle, M = 1 |")
    lines.append("|---|---|---|---|---|")
    for n in SEGMENTS:
        lines.append("| %d | %s | %s | %s | %s |" % (
            n, fmt(times[("Kinematics", (n,))]), fmt(times[("EstimatorStep", (n,))]),
            fmt(times[("ControlStep", (n, 1))]), fmt(times[("FullCycle", (n, 1))])))
    lines.append("| growth in N | N^%.2f | N^%.2f | N^%.2f | N^%.2f |" % tuple(
        exponent(SEGMENTS, [times[(name, args(n))] for n in SEGMENTS])
        for name, args in [("Kinematics", lambda n: (n,)), ("EstimatorStep", lambda n: (n,)),
                           ("ControlStep", lambda n: (n, 1)), ("FullCycle", lambda n: (n, 1))]))
    lines.append("")
    lines.append("Full cycle (EKF step + control step) by N and M obstacles (a tenth of them, at "
                 "least one, within rho0):")
    lines.append("")
    lines.append("| N \\ M | " + " | ".join(str(m) for m in OBSTACLES) + " | growth in M |")
    lines.append("|---|" + "---|" * (len(OBSTACLES) + 1))
    for n in SEGMENTS:
        row = [times[("FullCycle", (n, m))] for m in OBSTACLES]
        lines.append("| %d | %s | M^%.2f |" % (n, " | ".join(fmt(t) for t in row),
                                               exponent(OBSTACLES, row)))
    lines.append("")
    goals = [
        ("full cycle N = 3, M = 1 <= 20 us", times[("FullCycle", (3, 1))], 20.0),
        ("full cycle N = 10, M = 100 (10 within rho0) <= 0.5 ms", times[("FullCycle", (10, 100))],
         500.0),
    ]
    lines.append("| goal | measured | met? |")
    lines.append("|---|---|---|")
    for what, measured, limit in goals:
        lines.append("| %s | %s | %s |" % (what, fmt(measured), "yes" if measured <= limit else
                                           "**no** (%.1fx over)" % (measured / limit)))
    return "\n".join(lines) + "\n"


def figure(times, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, args, label in [("Kinematics", lambda n: (n,), "kinematics"),
                              ("EstimatorStep", lambda n: (n,), "staged EKF step"),
                              ("ControlStep", lambda n: (n, 1), "control step, M = 1"),
                              ("FullCycle", lambda n: (n, 1), "full cycle, M = 1")]:
        ys = [times[(name, args(n))] for n in SEGMENTS]
        left.loglog(SEGMENTS, ys, "o-", label="%s (N^%.2f)" % (label, exponent(SEGMENTS, ys)))
    left.set_xlabel("segments N")
    left.set_ylabel("CPU time per call [us]")
    left.set_title("time against the arm's length")
    for n in (3, 10):
        for name, label in [("ControlStep", "control step"), ("FullCycle", "full cycle")]:
            ys = [times[(name, (n, m))] for m in OBSTACLES]
            right.loglog(OBSTACLES, ys, "o-" if name == "FullCycle" else "s--",
                         label="%s, N = %d (M^%.2f)" % (label, n, exponent(OBSTACLES, ys)))
    right.set_xlabel("obstacles M (a tenth within rho0)")
    right.set_title("time against the scene's size")
    for axis in (left, right):
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", help="an earlier run's --benchmark_out JSON (default: run now)")
    parser.add_argument("--docs", default=os.path.join(REPO, "docs"))
    args = parser.parse_args()
    path = args.json
    with open("/proc/loadavg") as f:
        load_before = f.read().split()[0]
    if not path:
        path = os.path.join(REPO, "output", "scaling", "bench_scaling.json")
        run_benchmarks(path)
    with open("/proc/loadavg") as f:
        load_after = f.read().split()[0]
    times, context = medians(path)
    load = ("1-minute load average %s before, %s after" % (load_before, load_after)
            if not args.json else "see the run that wrote " + os.path.relpath(path, REPO))
    with open(os.path.join(args.docs, "benchmarks_scaling.md"), "w") as f:
        f.write("# Scaling benchmarks\n\n" + table(times, context, load))
    figure(times, os.path.join(args.docs, "benchmarks_scaling.png"))
    sys.stdout.write(table(times, context, load))


if __name__ == "__main__":
    main()
