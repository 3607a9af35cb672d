#!/usr/bin/python3
"""Plots one recorded scenario run (a bag from record:=) into a PNG.

  plot_run.py RUN.bag OUT.png

Panels: true vs estimated tendon deviations (Figs. 3-5 style), estimation error of every segment
tip |p_hat - p| with epsilon (Eq. 15), clearance of the true body to the obstacles (Fig. 6), and
the distance of the true tip to the target. Times are scenario time (0 = first tracker frame).
"""
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import rosbag  # noqa: E402


def main(bag_path, png_path):
    truth, estimate, target, clearance = {}, {}, {}, []
    with rosbag.Bag(bag_path) as bag:
        for topic, msg, t in bag.read_messages(topics=[
                "/true_state", "/estimated_state", "/avoidance_controller/active_target",
                "/plant_simulator/clearance"]):
            if topic == "/true_state":
                truth[msg.header.stamp.to_nsec()] = msg
            elif topic == "/estimated_state":
                estimate[msg.header.stamp.to_nsec()] = msg
            elif topic == "/avoidance_controller/active_target":
                target[msg.header.stamp.to_nsec()] = msg.point
            else:
                clearance.append(msg.data)
    if not truth:
        raise SystemExit("no /true_state in %s" % bag_path)
    start = min(truth) * 1e-9
    stamps = sorted(truth)
    n_total = truth[stamps[0]].num_segments

    fig, axes = plt.subplots(2, 2, figsize=(12, 8), constrained_layout=True)
    ax = axes[0][0]
    times = [k * 1e-9 - start for k in stamps]
    for j in range(3 * n_total):
        line, = ax.plot(times, [1e3 * truth[k].deviations[j] for k in stamps], lw=1.0)
        est = [(k * 1e-9 - start, 1e3 * estimate[k].deviations[j]) for k in stamps
               if k in estimate and len(estimate[k].deviations) > j]
        if est:
            ax.plot(*zip(*est), "--", lw=1.0, color=line.get_color())
    ax.set_title("tendon deviations l_ij: true (solid), estimated (dashed)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[mm]")

    ax = axes[0][1]
    for i in range(n_total):
        err = [(k * 1e-9 - start,
                1e3 * math.dist(estimate[k].tip_positions[3 * i:3 * i + 3],
                                truth[k].tip_positions[3 * i:3 * i + 3]))
               for k in stamps if k in estimate and estimate[k].active_segments > i]
        if err:
            ax.plot(*zip(*err), lw=1.0, label="tip %d" % (i + 1))
    eps = [(k * 1e-9 - start, 1e3 * estimate[k].estimation_error) for k in stamps if k in estimate]
    if eps:
        ax.plot(*zip(*eps), color="0.6", lw=0.8, label="epsilon (Eq. 15, vs noisy y)")
    ax.set_yscale("log")
    ax.set_title("estimation error |p_hat_i - p_i|")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[mm]")
    ax.legend(fontsize=8)

    ax = axes[1][0]
    if clearance:
        # Float64 has no stamp; the plant publishes one per step from tau = 0, in order.
        dt = (stamps[-1] - stamps[0]) * 1e-9 / max(len(stamps) - 1, 1)
        ax.plot([i * dt for i in range(len(clearance))], [1e3 * c for c in clearance], color="k")
        ax.axhline(0.0, color="r", lw=0.8)
        ax.set_title("clearance true body - obstacles (min %.1f mm)" % (1e3 * min(clearance)))
    else:
        ax.set_title("no obstacles")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[mm]")

    ax = axes[1][1]
    err = [(k * 1e-9 - start, 1e3 * math.dist(truth[k].tip_positions[-3:],
                                              (target[k].x, target[k].y, target[k].z)))
           for k in stamps if k in target]
    if err:
        ax.plot(*zip(*err), color="g")
        ax.axhline(5.0, color="0.5", lw=0.8, ls=":")
        ax.set_yscale("log")
        ax.set_title("true tip to target (final %.2f mm)" % err[-1][1])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[mm]")
    fig.savefig(png_path, dpi=110)
    print("figure written to %s" % png_path)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2])
