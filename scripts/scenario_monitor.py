#!/usr/bin/python3
"""Watches a running scenario: prints live progress and a final summary, optionally as JSON.

Subscribes to true_state, estimated_state, plant_simulator/clearance and
avoidance_controller/active_target, pairs the messages by stamp and computes
  - estimation tip error: |estimated tip - true tip| of the last segment [m] (all tips: max),
  - target error: |true tip - desired tip position| [m],
  - clearance: true body surface to obstacle surface [m] (<= 0 means a collision).
Private parameters: ~print_period [s of ROS time] (0 = quiet), ~summary_file (JSON path, optional),
~target_tolerance [m] (for the time to target, default 0.005).
The same ScenarioMonitor class is used by the rostests (test/ros/check_scenario.py).
"""
import json
import math
import sys
import threading

import rospy
from continuum_navigation.msg import TendonState
from geometry_msgs.msg import PointStamped
from std_msgs.msg import Float64


def _norm(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


class ScenarioMonitor:
    """Pairs true and estimated states by stamp and keeps the scenario's metrics."""

    def __init__(self, target_tolerance=0.005):
        self.lock = threading.Lock()
        self.target_tolerance = target_tolerance
        self.truth = {}        # stamp (ns) -> true tip positions (3N)
        self.targets = {}      # stamp (ns) -> desired tip position, until paired
        self.estimates = {}    # stamp (ns) -> (n, N, estimated tip positions), until paired
        self.latest_estimate = -1
        self.latest_state_error_stamp = -1
        self.state_error = float("nan")  # max |x_hat - x| over all tendons, latest stamp [m]
        self.start = None      # first stamp [s]
        self.t = 0.0           # latest scenario time of the true state [s]
        self.t_estimate = 0.0  # latest scenario time of the estimate [s]
        self.num_segments = 0
        self.active = 0
        self.epsilon = float("nan")
        self.full_activation_time = None
        self.estimate_count = 0
        self.true_count = 0
        self.clearance = float("inf")
        self.min_clearance = float("inf")
        self.min_clearance_time = None
        self.collision_steps = 0
        self.tip_error = float("nan")          # last-segment tip, estimated vs true [m]
        self.all_tips_error = float("nan")     # max over active tips [m]
        self.tip_errors_after_activation = []  # (t, error of all tips, max) after full activation
        self.estimate_times_after_activation = []  # t of every full estimate, paired or not
        self.target_error = float("nan")
        self.target_errors = []                # (t, error)
        self.nonfinite = 0

    def scenario_time(self, stamp):
        s = stamp.to_sec()
        if self.start is None:
            # tau = 0 is the plant's first frame (it sets ~scenario_start before publishing it),
            # whether or not this node was already listening then.
            self.start = rospy.get_param("plant_simulator/scenario_start", s)
        return s - self.start

    # rospy runs every subscriber in its own thread, so the true state, the estimate and the
    # target of one stamp arrive in any order: each is stored and paired when the last one comes.
    def on_true(self, msg):
        with self.lock:
            key = msg.header.stamp.to_nsec()
            self.truth[key] = (list(msg.tip_positions), list(msg.deviations))
            self.true_count += 1
            self.num_segments = msg.num_segments
            self.t = max(self.t, self.scenario_time(msg.header.stamp))
            self._pair_target(key)
            self._pair_estimate(key)
            _trim(self.truth)

    def on_target(self, msg):
        with self.lock:
            key = msg.header.stamp.to_nsec()
            self.targets[key] = (msg.point.x, msg.point.y, msg.point.z)
            self._pair_target(key)
            _trim(self.targets)

    def on_estimate(self, msg):
        values = list(msg.deviations) + list(msg.covariance) + list(msg.tip_positions)
        with self.lock:
            if not all(math.isfinite(v) for v in values) or not math.isfinite(msg.estimation_error):
                self.nonfinite += 1
                return
            self.estimate_count += 1
            key = msg.header.stamp.to_nsec()
            t = self.scenario_time(msg.header.stamp)
            self.t_estimate = max(self.t_estimate, t)
            if key >= self.latest_estimate:
                self.latest_estimate = key
                self.active = msg.active_segments
                self.num_segments = msg.num_segments
                self.epsilon = msg.estimation_error
            if msg.active_segments == msg.num_segments:
                if self.full_activation_time is None:
                    self.full_activation_time = t
                self.estimate_times_after_activation.append(t)
            self.estimates[key] = (msg.active_segments, msg.num_segments, list(msg.tip_positions),
                                   list(msg.deviations))
            self._pair_estimate(key)
            _trim(self.estimates)

    def _pair_target(self, key):
        if key in self.truth and key in self.targets:
            self.target_error = _norm(self.truth[key][0][-3:], self.targets.pop(key))
            self.target_errors.append((key * 1e-9 - self.start, self.target_error))

    def _pair_estimate(self, key):
        if key not in self.truth or key not in self.estimates:
            return
        n, total, tips, deviations = self.estimates.pop(key)
        truth, true_deviations = self.truth[key]
        errors = [_norm(tips[3 * i:3 * i + 3], truth[3 * i:3 * i + 3]) for i in range(n)]
        self.all_tips_error = max(errors)
        if n == total:
            self.tip_error = errors[-1]
            if key >= self.latest_state_error_stamp:
                self.latest_state_error_stamp = key
                self.state_error = max(abs(a - b) for a, b in zip(deviations, true_deviations))
            self.tip_errors_after_activation.append((key * 1e-9 - self.start, errors))

    def on_clearance(self, msg):
        with self.lock:
            self.clearance = msg.data
            if msg.data < self.min_clearance:
                self.min_clearance = msg.data
                self.min_clearance_time = self.t
            if msg.data <= 0.0:
                self.collision_steps += 1

    def subscribe(self):
        self.subscribers = [
            rospy.Subscriber("true_state", TendonState, self.on_true, queue_size=None,
                             tcp_nodelay=True),
            rospy.Subscriber("estimated_state", TendonState, self.on_estimate, queue_size=None,
                             tcp_nodelay=True),
            rospy.Subscriber("plant_simulator/clearance", Float64, self.on_clearance,
                             queue_size=None, tcp_nodelay=True),
            rospy.Subscriber("avoidance_controller/active_target", PointStamped, self.on_target,
                             queue_size=None, tcp_nodelay=True),
        ]

    def time_to_target(self):
        """First scenario time after which the target error stays below the tolerance [s]."""
        reached = None
        for t, e in sorted(self.target_errors):
            if e < self.target_tolerance:
                if reached is None:
                    reached = t
            else:
                reached = None
        return reached

    def progress_line(self):
        with self.lock:
            return ("t = %6.2f s  active %d/%d  epsilon %7.4f m  clearance %s  tip error %s  "
                    "target error %s" % (
                        self.t, self.active, self.num_segments, self.epsilon,
                        _mm(self.clearance), _mm(self.tip_error), _mm(self.target_error)))

    def summary(self):
        with self.lock:
            after = [e for _, e in self.tip_errors_after_activation]
            last_tip = [e[-1] for e in after]
            rmse = (math.sqrt(sum(x * x for e in after for x in e) / (len(after) * len(after[0])))
                    if after else None)
            return {
                "scenario_time_s": self.t,
                "true_states": self.true_count,
                "estimates": self.estimate_count,
                "non_finite_estimates": self.nonfinite,
                "active_segments": self.active,
                "num_segments": self.num_segments,
                "full_activation_time_s": self.full_activation_time,
                "epsilon_final_m": self.epsilon,
                "tip_error_final_m": self.tip_error,
                "state_error_max_final_m": self.state_error,
                "tip_error_max_last_second_m": _max_since(self.tip_errors_after_activation,
                                                          self.t - 1.0),
                "tip_rmse_after_activation_m": rmse,
                "last_tip_error_max_after_activation_m": max(last_tip) if last_tip else None,
                "min_clearance_m": None if math.isinf(self.min_clearance) else self.min_clearance,
                "min_clearance_time_s": self.min_clearance_time,
                "collision_steps": self.collision_steps,
                "target_error_final_m": self.target_error,
                "time_to_target_s": self.time_to_target(),
            }


def _trim(table, keep=8000):
    """Drops the oldest entries of a stamp-keyed table beyond `keep` (200 s of 40 Hz stamps).
    Generous on purpose: rospy runs each subscriber in its own thread, and under load one of them
    can fall seconds (of simulated time) behind another; an entry trimmed before its partner
    arrives is an estimate that is never paired (a CI run lost 8 of 80 with keep = 400)."""
    if len(table) > keep:
        for k in sorted(table)[:len(table) - keep // 2]:
            del table[k]


def _max_since(series, t0):
    values = [max(e) for t, e in series if t >= t0]
    return max(values) if values else None


def _mm(value):
    if value is None or not math.isfinite(value):
        return "    -   "
    return "%6.1f mm" % (1000.0 * value)


def main():
    rospy.init_node("scenario_monitor")
    period = rospy.get_param("~print_period", 1.0)
    summary_file = rospy.get_param("~summary_file", "")
    monitor = ScenarioMonitor(rospy.get_param("~target_tolerance", 0.005))
    monitor.subscribe()

    def report():
        summary = monitor.summary()
        lines = ["summary:"] + ["  %-36s %s" % (k, _fmt(v)) for k, v in summary.items()]
        print("\n".join(lines), flush=True)
        if summary_file:
            with open(summary_file, "w") as f:
                json.dump(summary, f, indent=2)
            print("summary written to %s" % summary_file, flush=True)

    rospy.on_shutdown(report)
    last = -1e9
    while not rospy.is_shutdown():
        if period > 0 and monitor.t - last >= period:
            last = monitor.t
            print(monitor.progress_line(), flush=True)
        rospy.rostime.wallsleep(0.05)  # wall time: the simulated clock may run fast or stop
    return 0


def _fmt(v):
    if isinstance(v, float):
        return "%.6g" % v
    return str(v)


if __name__ == "__main__":
    sys.exit(main())
