"""Reader of `evaluate --timeseries` CSV files, shared by every plotting script.

Every evaluator scenario writes the same columns (src/simulation/trial_loop.hpp): t,
active_segments, estimation_error, x_true_<i>_<j>, x_hat_<i>_<j>, u_<i>_<j>, y_meas_<i>_<axis>,
y_hat_<i>_<axis>, y_true_<i>_<axis>, tip_std_<i>; then the scenario's own (circle: tracking,
p_d_<axis>; obstacle scenarios: gate, escape flags, target, obstacle_<k>_*, body_<s>_*,
body_hat_<s>_*; src/simulation/obstacle_scenario.hpp).
"""
import csv
import os

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def load(path):
    """The columns of a time-series CSV by name, as float arrays (NaN where the file says nan)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return {name: data[:, i] for i, name in enumerate(header)}


def count(ts, prefix, suffix):
    """How many columns <prefix><k><suffix> there are, k = 0, 1, ..."""
    n = 0
    while f"{prefix}{n}{suffix}" in ts:
        n += 1
    return n


def segments(ts):
    """Number of segments N."""
    n = 0
    while "x_true_%d_1" % (n + 1) in ts:
        n += 1
    return n


def tip(ts, kind, segment=None):
    """Tip positions over time, shape (samples, 3) [m]; kind: true, hat or meas; segment 1..N
    (default: the last, the manipulator's tip)."""
    segment = segment or segments(ts)
    return np.stack([ts[f"y_{kind}_{segment}_{a}"] for a in "xyz"], axis=1)


def config_value(file_name, group, field):
    """A value of the package's config/<file_name> (the physical quantities' one home)."""
    import yaml
    with open(os.path.join(REPO, "config", file_name)) as f:
        return yaml.safe_load(f)[group][field]
