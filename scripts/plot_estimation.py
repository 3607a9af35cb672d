#!/usr/bin/python3
"""Turns an `evaluate --timeseries` CSV into a figure like Figs. 3-5 of Ataka et al. (IROS 2016).

(a) true (red) vs estimated (blue) tendon deviations l_ij, one panel per tendon;
(b) noisy measured (red) vs estimated (blue) tip positions, one panel per tip and axis
    (true tip position dashed black). Shaded: segment inactive (estimate = InitState).
For the circle scenario a third panel shows the tip path seen from above.

usage: plot_estimation.py TIMESERIES.csv OUTPUT.png [--title TEXT]
"""
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from timeseries import load, segments  # noqa: E402


def shade_inactive(ax, t, active, segment):
    """Grey span while the segment is inactive (active_segments never decreases)."""
    inactive = np.nonzero(active < segment)[0]
    if inactive.size:
        dt = t[1] - t[0] if t.size > 1 else 0.0
        ax.axvspan(t[0] - dt, t[inactive[-1]], color="0.9", linewidth=0, zorder=0)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("timeseries")
    parser.add_argument("output")
    parser.add_argument("--title", default="")
    args = parser.parse_args()

    ts = load(args.timeseries)
    t = ts["t"]
    active = ts["active_segments"]
    n = segments(ts)
    circle = "p_d_x" in ts
    fig = plt.figure(figsize=(13, 6.2 * (2 if not circle else 2.6)), constrained_layout=True)
    parts = fig.subfigures(3 if circle else 2, 1,
                           height_ratios=[1, 1, 0.9] if circle else [1, 1])
    if args.title:
        fig.suptitle(args.title, fontsize=14)

    axes = parts[0].subplots(n, 3, sharex=True, squeeze=False)
    parts[0].suptitle("(a) tendon deviations: true (red) vs estimated (blue) [mm]")
    for i in range(n):
        for j in range(3):
            ax = axes[i][j]
            key = "%d_%d" % (i + 1, j + 1)
            shade_inactive(ax, t, active, i + 1)
            ax.plot(t, 1e3 * ts["x_true_" + key], "r", linewidth=1.6, label="true")
            ax.plot(t, 1e3 * ts["x_hat_" + key], "b", linewidth=1.2, label="estimated")
            ax.set_ylabel("$l_{%d%d}$ [mm]" % (i + 1, j + 1))
            ax.grid(alpha=0.3)
            if i == n - 1:
                ax.set_xlabel("t [s]")
    axes[0][0].legend(loc="best", fontsize=8)

    axes = parts[1].subplots(n, 3, sharex=True, squeeze=False)
    parts[1].suptitle("(b) tip positions: measured with noise (red) vs estimated (blue), "
                      "true (black dashed) [mm]")
    for i in range(n):
        for a, axis in enumerate("xyz"):
            ax = axes[i][a]
            key = "%d_%s" % (i + 1, axis)
            shade_inactive(ax, t, active, i + 1)
            ax.plot(t, 1e3 * ts["y_meas_" + key], "r", linewidth=0.6, alpha=0.8, label="measured")
            ax.plot(t, 1e3 * ts["y_hat_" + key], "b", linewidth=1.3, label="estimated")
            ax.plot(t, 1e3 * ts["y_true_" + key], "k--", linewidth=0.9, label="true")
            ax.set_ylabel("tip %d %s [mm]" % (i + 1, axis))
            ax.grid(alpha=0.3)
            if i == n - 1:
                ax.set_xlabel("t [s]")
    axes[0][0].legend(loc="best", fontsize=8)

    if circle:
        ax_path, ax_err = parts[2].subplots(1, 2)
        parts[2].suptitle("(c) last tip seen from above while tracking, and tip estimation errors")
        last = "%d" % n
        tracking = ts["tracking"] > 0.5
        ax_path.plot(1e3 * ts["y_meas_%s_x" % last][tracking],
                     1e3 * ts["y_meas_%s_y" % last][tracking], "r.", markersize=2, alpha=0.5,
                     label="measured")
        ax_path.plot(1e3 * ts["y_true_%s_x" % last][tracking],
                     1e3 * ts["y_true_%s_y" % last][tracking], "k--", linewidth=1, label="true")
        ax_path.plot(1e3 * ts["y_hat_%s_x" % last][tracking],
                     1e3 * ts["y_hat_%s_y" % last][tracking], "b", linewidth=1.2,
                     label="estimated")
        ax_path.plot(1e3 * ts["p_d_x"], 1e3 * ts["p_d_y"], "g", linewidth=1, label="desired")
        ax_path.set_aspect("equal", adjustable="datalim")
        ax_path.set_xlabel("x [mm]")
        ax_path.set_ylabel("y [mm]")
        ax_path.grid(alpha=0.3)
        ax_path.legend(fontsize=8)
        for i in range(n):
            err = np.sqrt(sum((ts["y_hat_%d_%s" % (i + 1, a)] - ts["y_true_%d_%s" % (i + 1, a)]) ** 2
                              for a in "xyz"))
            ax_err.semilogy(t, 1e3 * err, label="tip %d" % (i + 1))
        ax_err.axhline(5.0, color="r", linestyle=":", label="sensor sigma")
        ax_err.set_xlabel("t [s]")
        ax_err.set_ylabel("|y_hat - y_true| [mm]")
        ax_err.grid(alpha=0.3, which="both")
        ax_err.legend(fontsize=8)

    fig.savefig(args.output, dpi=90)
    print("wrote %s" % args.output)


if __name__ == "__main__":
    main()
