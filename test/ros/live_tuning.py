#!/usr/bin/python3
"""rostest node: the controller's and the estimator's gains change at run time through
dynamic_reconfigure, validated as at start-up, on the running circle scenario (lock step).

- The servers describe the live fields with Table I's defaults and report the start-up values.
- Accepted changes take effect: Omega = 1e-9 closes the gate of Eq. 15 (every command exactly
  zero, "gate closed" on /diagnostics), 0.06 opens it again; a larger Q widens the estimator's
  tip covariance. Each change is written back to the parameter server.
- Refused changes (out of range, against another field, an unknown choice, a start-up field)
  change nothing, and the diagnostics count them and name the parameter.
"""
import sys
import threading
import time
import unittest

import rospy
import rostest
from continuum_navigation.msg import TendonState, TendonVelocity
from diagnostic_msgs.msg import DiagnosticArray
from dynamic_reconfigure.client import Client
from dynamic_reconfigure.msg import Config, DoubleParameter, IntParameter
from dynamic_reconfigure.srv import Reconfigure

PKG = "continuum_navigation"
CONTROLLER = "/avoidance_controller"
ESTIMATOR = "/pose_estimator"
SETTLE = 1.0        # simulated time a change gets before its effect is checked [s]
WINDOW = 3.0        # simulated time after a change in which its effect must appear and hold [s]
WALL_TIMEOUT = 60.0  # wall time any wait may take [s]


class Recorder(object):
    """Commands, estimates and diagnostics as they arrive (stamps in simulated seconds)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.commands = []   # (stamp, max |u|)
        self.estimates = []  # (stamp, active segments, trace of the last tip's covariance)
        self.status = {}     # diagnostic name -> (message, {key: value})
        self.subscribers = [
            rospy.Subscriber("/tendon_velocity", TendonVelocity, self.on_command,
                             queue_size=100000),
            rospy.Subscriber("/estimated_state", TendonState, self.on_estimate,
                             queue_size=100000),
            rospy.Subscriber("/true_state", TendonState, lambda msg: None, queue_size=1),
            rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics,
                             queue_size=1000)]

    def on_command(self, msg):
        with self.lock:
            self.commands.append((msg.header.stamp.to_sec(),
                                  max(abs(v) for v in msg.velocities)))

    def on_estimate(self, msg):
        n = msg.active_segments
        trace = 0.0
        if msg.tip_covariance:
            last = msg.tip_covariance[9 * (n - 1):9 * n]
            trace = last[0] + last[4] + last[8]
        with self.lock:
            self.estimates.append((msg.header.stamp.to_sec(), n, trace))

    def on_diagnostics(self, msg):
        with self.lock:
            for s in msg.status:
                self.status[s.name] = (s.message, {kv.key: kv.value for kv in s.values})

    def latest_stamp(self):
        with self.lock:
            return self.estimates[-1][0] if self.estimates else 0.0

    def diagnostic(self, suffix):
        with self.lock:
            for name, value in self.status.items():
                if name.endswith(suffix):
                    return value
        return None


def wait_for(condition, what):
    deadline = time.time() + WALL_TIMEOUT
    while not condition():
        if time.time() > deadline or rospy.is_shutdown():
            raise AssertionError("timed out waiting for " + what)
        time.sleep(0.02)


class LiveTuning(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("live_tuning_test")
        cls.recorder = Recorder()
        cls.controller = Client(CONTROLLER, timeout=WALL_TIMEOUT)
        cls.estimator = Client(ESTIMATOR, timeout=WALL_TIMEOUT)
        # Every segment active: the controller commands and the gate can open.
        wait_for(lambda: any(e[1] == 3 for e in cls.recorder.estimates), "a full estimate")

    def after_change(self):
        """Simulated time from which a change made now has taken effect."""
        start = self.recorder.latest_stamp() + 0.1
        wait_for(lambda: self.recorder.latest_stamp() > start + SETTLE, "simulated time to pass")
        return start

    def window(self, values, start):
        """The values stamped in [start, start + WINDOW] once that much simulated time has
        passed: the recorder's queue may hold stamps from before a change made at start (it
        lags the pipeline), so a check looks for the effect inside the window and then requires
        it to hold to the window's end."""
        wait_for(lambda: self.recorder.latest_stamp() > start + WINDOW, "simulated time to pass")
        with self.recorder.lock:
            return [v for v in values if start <= v[0] <= start + WINDOW]

    def wait_for_counts(self, suffix, key, count):
        def reached():
            d = self.recorder.diagnostic(suffix)
            return d is not None and int(d[1].get(key, "-1")) >= count
        wait_for(reached, "%s: %s = %d" % (suffix, key, count))
        return self.recorder.diagnostic(suffix)

    def test_1_descriptions_and_start_values(self):
        described = {p["name"]: p for p in self.controller.get_parameter_descriptions()}
        for name, default in [("eta", 2e-7), ("rho0", 0.07), ("c", 2.0), ("omega", 0.06)]:
            self.assertAlmostEqual(described[name]["default"], default, delta=1e-12 + 1e-9 * default)
        self.assertNotIn("body_radius", described)  # a shared physical quantity: start-up only
        self.assertNotIn("dt", described)
        config = self.controller.get_configuration(timeout=WALL_TIMEOUT)
        self.assertAlmostEqual(config["eta"], 3e-7, delta=1e-15)  # the launch file's value
        estimator = {p["name"]: p for p in self.estimator.get_parameter_descriptions()}
        self.assertAlmostEqual(estimator["process_noise"]["default"], 1e-10, delta=1e-20)
        self.assertAlmostEqual(estimator["measurement_noise"]["default"], 2.5e-5, delta=1e-15)
        self.assertNotIn("activation_window", estimator)

    def test_2_gate_closes_and_opens(self):
        start = self.recorder.latest_stamp()
        result = self.controller.update_configuration({"omega": 1e-9})
        self.assertAlmostEqual(result["omega"], 1e-9, delta=1e-18)
        self.assertAlmostEqual(rospy.get_param(CONTROLLER + "/avoidance/omega"), 1e-9,
                               delta=1e-18)
        commands = [u for _, u in self.window(self.recorder.commands, start)]
        self.assertIn(0.0, commands, "the gate of Eq. 15 closes: u = 0")
        closed = commands[commands.index(0.0):]
        self.assertGreater(len(closed), 20)
        self.assertEqual(max(closed), 0.0, "the gate of Eq. 15 stays closed: u = 0")
        self.wait_for_counts("avoidance controller", "live tuning changes", 1)
        wait_for(lambda: "gate closed" in self.recorder.diagnostic("avoidance controller")[0],
                 "'gate closed' on /diagnostics")

        self.controller.update_configuration({"omega": 0.06})
        start = self.after_change()
        with self.recorder.lock:
            opened = [u for stamp, u in self.recorder.commands if stamp > start]
        self.assertGreater(max(opened), 1e-4, "the tip follows the circle again")

    def test_3_refused_changes_keep_every_value(self):
        before = dict(self.controller.get_configuration(timeout=WALL_TIMEOUT))
        refusals = [({"rho0": -1.0}, "avoidance.rho0"),
                    ({"rho0": 0.0005}, "avoidance.min_distance"),  # must stay below rho0
                    ({"eta": 5e-7, "lateral_escape": 2.0}, "avoidance.lateral_escape"),
                    ({"combination": "fastest"}, "avoidance.combination")]
        for count, (change, named) in enumerate(refusals, start=1):
            after = self.controller.update_configuration(change)
            for name in change:
                self.assertEqual(after[name], before[name], "%s changed by %s" % (name, change))
            diag = self.wait_for_counts("avoidance controller", "live tuning refusals", count)
            self.assertIn(named, diag[1]["last refused live tuning"])
        self.assertEqual(dict(self.controller.get_configuration(timeout=WALL_TIMEOUT))["eta"],
                         before["eta"], "a refused request is applied as a whole or not at all")
        self.assertAlmostEqual(rospy.get_param(CONTROLLER + "/avoidance/rho0"), 0.07, delta=1e-12)

        # A start-up field, sent the way a hand-made client would.
        rospy.wait_for_service(CONTROLLER + "/set_parameters", WALL_TIMEOUT)
        service = rospy.ServiceProxy(CONTROLLER + "/set_parameters", Reconfigure)
        response = service(Config(doubles=[DoubleParameter("dt", 0.01)]))
        self.assertNotIn("dt", [d.name for d in response.config.doubles])
        diag = self.wait_for_counts("avoidance controller", "live tuning refusals",
                                    len(refusals) + 1)
        self.assertIn("avoidance.dt", diag[1]["last refused live tuning"])

    def test_4_estimator_noise_and_gates(self):
        wait_for(lambda: self.recorder.diagnostic("pose estimation") is not None,
                 "estimator diagnostics")
        start = self.after_change()
        with self.recorder.lock:
            low = [t for stamp, n, t in self.recorder.estimates if stamp > start and n == 3]
        start = self.recorder.latest_stamp()
        self.estimator.update_configuration({"process_noise": 1e-6})
        traces = [t for _, n, t in self.window(self.recorder.estimates, start) if n == 3]
        widened = [k for k, t in enumerate(traces) if t > 5.0 * max(low)]
        self.assertTrue(widened, "Q 1e-10 -> 1e-6 m^2 widens the tip covariance more than 5x "
                        "(before: %g m^2, largest after: %g m^2)" % (max(low), max(traces)))
        high = traces[widened[0]:]
        self.assertGreater(len(high), 20)
        self.assertGreater(min(high), 5.0 * max(low), "Q 1e-10 -> 1e-6 m^2 keeps the tip "
                           "covariance wide: %g m^2 after, %g m^2 before" % (min(high), max(low)))
        self.assertEqual(max(n for _, n, _ in self.recorder.estimates[-10:]), 3,
                         "the stage is kept")
        self.assertAlmostEqual(rospy.get_param(ESTIMATOR + "/estimator/process_noise"), 1e-6,
                               delta=1e-15)
        self.wait_for_counts("pose estimation", "live tuning changes", 1)

        before = self.estimator.get_configuration(timeout=WALL_TIMEOUT)
        after = self.estimator.update_configuration({"activation_confidence": 0.3})
        self.assertEqual(after["activation_confidence"], before["activation_confidence"])
        diag = self.wait_for_counts("pose estimation", "live tuning refusals", 1)
        self.assertIn("estimator.activation_confidence", diag[1]["last refused live tuning"])
        service = rospy.ServiceProxy(ESTIMATOR + "/set_parameters", Reconfigure)
        service(Config(ints=[IntParameter("activation_window", 5)]))
        diag = self.wait_for_counts("pose estimation", "live tuning refusals", 2)
        self.assertIn("estimator.activation_window", diag[1]["last refused live tuning"])

        after = self.estimator.update_configuration({"outlier_gate_confidence": 0.0,
                                                     "process_noise": 1e-10})
        self.assertEqual(after["outlier_gate_confidence"], 0.0)
        self.wait_for_counts("pose estimation", "live tuning changes", 2)


if __name__ == "__main__":
    rostest.rosrun(PKG, "live_tuning", LiveTuning, sys.argv)
