#!/usr/bin/python3
"""Figures of the obstacle-avoidance scenarios from `evaluate --timeseries` output.

Fig. 6-like 3D snapshots (true body, estimated body, obstacles, target) at several instants, and
the clearance over time (true body surface to obstacle surface; the controller's rho on the
estimated body; optionally a run without avoidance for comparison).

  scripts/plot_avoidance.py --input bottom.csv [--compare bottom_eta0.csv] \
      --title "obstacle_bottom" --output docs/avoidance_bottom
writes docs/avoidance_bottom_snapshots.png and docs/avoidance_bottom_clearance.png. Steps in
which the controller ran its escape search (timeseries column escape_searched) are shaded.
"""
import argparse
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from timeseries import config_value, count, load, tip  # noqa: E402

RHO0 = config_value("avoidance.yaml", "avoidance", "rho0")  # drawn as the range of influence [m]


def body(ts, k, hat):
    prefix = "body_hat_" if hat else "body_"
    m = count(ts, prefix, "_x")
    return np.array([[ts[f"{prefix}{j}_{a}"][k] for a in "xyz"] for j in range(m)])


def sphere(ax, centre, radius, color):
    u, v = np.mgrid[0:2 * np.pi:16j, 0:np.pi:9j]
    ax.plot_surface(centre[0] + radius * np.cos(u) * np.sin(v),
                    centre[1] + radius * np.sin(u) * np.sin(v),
                    centre[2] + radius * np.cos(v), color=color, linewidth=0, alpha=0.9)


def clearance(ts):
    n = count(ts, "obstacle_", "_clearance")
    c = np.array([ts[f"obstacle_{i}_clearance"] for i in range(n)])
    with np.errstate(invalid="ignore"):
        return np.nanmin(np.where(np.isnan(c), np.inf, c), axis=0), n


def snapshots(ts, title, path, radius, body_radius):
    t = ts["t"]
    c, n = clearance(ts)
    k_min = int(np.argmin(c))
    present = np.where(np.isfinite(c))[0]
    k0 = present[0] if len(present) else 0
    picks = sorted({k0, (k0 + k_min) // 2, k_min, min(len(t) - 1, k_min + (k_min - k0) // 2),
                    len(t) - 1})
    fig = plt.figure(figsize=(4 * len(picks), 4.6))
    target = np.array([ts[f"target_{a}"][0] for a in "xyz"])
    for s, k in enumerate(picks):
        ax = fig.add_subplot(1, len(picks), s + 1, projection="3d")
        b = body(ts, k, False)
        bh = body(ts, k, True)
        ax.plot(b[:, 0], b[:, 1], b[:, 2], color="tab:red", linewidth=6, alpha=0.5,
                label="true body")
        ax.plot(bh[:, 0], bh[:, 1], bh[:, 2], color="tab:blue", linewidth=1.5, linestyle="--",
                label="estimated body")
        for i in range(n):
            path_xyz = np.array([ts[f"obstacle_{i}_{a}"] for a in "xyz"])
            ok = np.isfinite(path_xyz[0])
            ax.plot(path_xyz[0][ok], path_xyz[1][ok], path_xyz[2][ok], color="grey",
                    linewidth=0.8, linestyle=":")
            centre = path_xyz[:, k]
            if np.all(np.isfinite(centre)):
                sphere(ax, centre, radius, "black")
        ax.scatter([target[0]], [target[1]], [target[2]], color="red", s=25, label="target")
        ax.set_xlim(-0.15, 0.15)
        ax.set_ylim(-0.15, 0.15)
        ax.set_zlim(0.0, 0.36)
        ax.set_box_aspect((1, 1, 1.2))
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        cl = c[k]
        label = f"clearance {1000 * cl:.1f} mm" if math.isfinite(cl) else "no obstacle yet"
        ax.set_title(f"t = {t[k]:.1f} s\n{label}", fontsize=10)
        if s == 0:
            ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(f"{title}: true body (red, drawn thick; capsule radius {1000 * body_radius:.0f}"
                 f" mm), estimate (blue), obstacle (black), target (red dot)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.9))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def shade_steps(ax, t, flags, color, label):
    """Shades the time spans in which flags (one per sample, 0/1) is set."""
    on = np.asarray(flags) > 0.5
    if not on.any():
        return
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    starts = np.where(on & ~np.r_[False, on[:-1]])[0]
    ends = np.where(on & ~np.r_[on[1:], False])[0]
    for k, (a, b) in enumerate(zip(starts, ends)):
        ax.axvspan(t[a] - dt, t[b], color=color, alpha=0.25, linewidth=0,
                   label=label if k == 0 else None)


def clearance_plot(ts, compare, title, path, compare_label):
    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True,
                           gridspec_kw={"height_ratios": [3, 1]})
    t = ts["t"]
    n = count(ts, "obstacle_", "_clearance")
    for i in range(n):
        ax[0].plot(t, 1000 * ts[f"obstacle_{i}_clearance"], label=f"obstacle {i}: true body")
        ax[0].plot(t, 1000 * ts[f"obstacle_{i}_rho_hat"], linestyle="--", linewidth=0.8,
                   label=f"obstacle {i}: controller's rho (estimate, look-ahead)")
    if compare is not None:
        for i in range(count(compare, "obstacle_", "_clearance")):
            ax[0].plot(compare["t"], 1000 * compare[f"obstacle_{i}_clearance"], color="grey",
                       linestyle=":", label=f"obstacle {i}: true body, {compare_label}")
    if "escape_searched" in ts:
        shade_steps(ax[0], t, ts["escape_searched"], "tab:olive", "escape search ran")
    ax[0].axhline(0.0, color="black", linewidth=0.8)
    ax[0].axhline(1000 * RHO0, color="tab:green", linewidth=0.8, linestyle="-.",
                  label="rho0 (range of influence)")
    ax[0].set_ylabel("clearance [mm]")
    ax[0].set_ylim(-30, 100)
    ax[0].legend(fontsize=7, loc="upper right")
    ax[0].set_title(f"{title}: body surface to obstacle surface")
    target = np.stack([ts[f"target_{a}"] for a in "xyz"], axis=1)
    tip_error = np.linalg.norm(tip(ts, "true") - target, axis=1)
    ax[1].plot(t, 1000 * tip_error, color="tab:purple", label="true tip error")
    ax[1].plot(t, 5 * ts["gate"], color="tab:orange", label="gate w x 5")
    ax[1].set_ylim(0, 20)
    ax[1].set_ylabel("[mm]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--input", required=True, help="evaluate --timeseries CSV")
    parser.add_argument("--compare", help="same trial with avoidance off (eta = 0)")
    parser.add_argument("--compare-label", default="avoidance off (eta = 0)",
                        help="legend text of the --compare run")
    parser.add_argument("--title", default="")
    parser.add_argument("--output", required=True, help="prefix of the PNG files")
    parser.add_argument("--obstacle-radius", type=float, default=0.01)
    parser.add_argument("--body-radius", type=float,
                        default=config_value("manipulator.yaml", "manipulator", "body_radius"))
    args = parser.parse_args()
    ts = load(args.input)
    compare = load(args.compare) if args.compare else None
    snapshots(ts, args.title, args.output + "_snapshots.png", args.obstacle_radius,
              args.body_radius)
    clearance_plot(ts, compare, args.title, args.output + "_clearance.png", args.compare_label)
    print(f"wrote {args.output}_snapshots.png and {args.output}_clearance.png")


if __name__ == "__main__":
    main()
