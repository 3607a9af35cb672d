#!/usr/bin/python3
"""rostest node: watches one simulated scenario to its end and checks its outcome.

Private parameters (each check runs only if its parameter is set):
  ~until [s]                 scenario time at which to evaluate (simulated time)
  ~max_tip_error [m]         every estimated tip within this of the true tip over the last
                             ~error_window seconds, with all segments active
  ~min_clearance [m]         true body never closer than this to an obstacle (0 = no contact)
  ~clearance_below [m]       ... and at some time closer than this (an obstacle that must count,
                             such as the workspace's plate near the base)
  ~max_target_error [m]      true tip within this of the target at ~until
  ~check_frames (bool)       every backbone sample frame of both trees resolvable from `world`
  ~min_gated_outliers        the estimator's diagnostics count at least this many outlier tips
                             dropped by its gate
  ~expect_status             list of "task|LEVEL|text": some /diagnostics status of that task
                             (OK, WARN or ERROR) whose message contains text, during the run
  ~forbid_status             list of texts no /diagnostics status message may contain
  ~max_nominal_mode_probability  with estimator/process_noise_modes > 1: the last probability
                             the estimator's diagnostics give its first mode (the configured Q)
                             is below this
  ~max_hold_commands         the controller's diagnostics never count more hold commands (u = 0
                             for a missing, stale or mis-stamped input) than this
  ~max_command_reversal_fraction  the controller's commands on tendon_velocity: at most this
                             fraction turns by more than 120 degrees from the one before, both at
                             least a tenth of the velocity limit (the plant's
                             manipulator/tendon_velocity_max) on some tendon, as the evaluator's
                             command_reversals count
  ~expect_nodelets           {"manager": name, "nodelets": [names]}: the manager runs these
                             nodelets (asked before the run starts: the plant waits for this
                             node's subscription, and its end shuts the manager down); in
                             simulated time the manager, and none of its `nodelet load`
                             processes, subscribes to /clock
  ~wall_timeout [s]          give up after this much wall time
"""
import math
import os
import sys
import time
import unittest

import rospy
import rostest
import tf2_ros
from continuum_navigation.msg import TendonState, TendonVelocity
from diagnostic_msgs.msg import DiagnosticArray

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from scenario_monitor import ScenarioMonitor  # noqa: E402

PKG = "continuum_navigation"


def sample_frames(prefix, count):
    width = max(2, len(str(count - 1)))
    return ["%s/sample_%0*d" % (prefix, width, i) for i in range(count)]


class ScenarioTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.until = rospy.get_param("~until")
        cls.loaded_nodelets = cls.list_nodelets()
        cls.monitor = ScenarioMonitor()
        cls.monitor.subscribe()
        cls.last_estimate = None
        rospy.Subscriber("estimated_state", TendonState, cls.on_estimate, queue_size=10)
        cls.commands = 0
        cls.reversals = 0
        cls.last_command = None
        cls.reversal_speed = 0.1 * rospy.get_param(
            "/plant_simulator/manipulator/tendon_velocity_max", 0.05)
        rospy.Subscriber("tendon_velocity", TendonVelocity, cls.on_command, queue_size=None)
        cls.gated_outliers = None
        cls.mode_probabilities = None
        cls.hold_commands = -1  # none reported yet
        cls.statuses = set()  # (task, level, message) seen on /diagnostics
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls.on_diagnostics, queue_size=100)
        deadline = time.time() + rospy.get_param("~wall_timeout", 60.0)
        while (min(cls.monitor.t, cls.monitor.t_estimate) < cls.until and time.time() < deadline
               and not rospy.is_shutdown()):
            time.sleep(0.02)
        cls.summary = cls.monitor.summary()
        cls.frames_ok, cls.frames_error = cls.resolve_frames()
        print("scenario summary: %s" % cls.summary)

    @classmethod
    def list_nodelets(cls):
        expected = rospy.get_param("~expect_nodelets", None)
        if not expected:
            return None
        from nodelet.srv import NodeletList
        service = "/%s/list" % expected["manager"]
        rospy.wait_for_service(service, timeout=30.0)
        nodelets = rospy.ServiceProxy(service, NodeletList)().nodelets
        cls.clock_subscribers = cls.subscribers_of("/clock")
        return nodelets

    @staticmethod
    def subscribers_of(topic):
        import rosgraph
        _, subscribers, _ = rosgraph.Master(rospy.get_name()).getSystemState()
        return next((nodes for name, nodes in subscribers if name == topic), [])

    @classmethod
    def resolve_frames(cls):
        if not rospy.get_param("~check_frames", False):
            return False, "not checked"
        segments = rospy.get_param("/plant_simulator/manipulator/num_segments", 3)
        per_segment = rospy.get_param("/plant_simulator/manipulator/samples_per_segment", 10)
        count = 1 + segments * per_segment
        # Listen only now: tf at many times real time would keep this Python node too busy to
        # follow the scenario topics. The plant keeps running (duration 0), so frames keep coming.
        buffer = tf2_ros.Buffer(cache_time=rospy.Duration(10.0))
        cls.tf_listener = tf2_ros.TransformListener(buffer)
        missing = []
        deadline = time.time() + 20.0  # wall time: simulated time may run far faster
        for frame in sample_frames("true", count) + sample_frames("estimated", count):
            while (not buffer.can_transform("world", frame, rospy.Time(0)) and
                   time.time() < deadline):
                time.sleep(0.05)
            try:
                buffer.lookup_transform("world", frame, rospy.Time(0))
            except tf2_ros.TransformException as e:
                missing.append("%s (%s)" % (frame, e))
        return not missing, "; ".join(missing)

    def test_reached_end(self):
        reached = min(self.monitor.t, self.monitor.t_estimate)
        self.assertGreaterEqual(reached, self.until - 1e-6,
                                "the scenario stopped at t = %.3f s" % reached)
        self.assertEqual(self.summary["non_finite_estimates"], 0)
        # The plant waits for this node (wait_for_subscribers) before its first step, so every
        # step from the start is seen.
        dt = rospy.get_param("/plant_simulator/manipulator/dt", 0.025)
        self.assertGreaterEqual(self.summary["true_states"], int(self.until / dt),
                                "true states from the start were missed (the plant started "
                                "before this node subscribed)")

    @classmethod
    def on_estimate(cls, msg):
        cls.last_estimate = msg

    @classmethod
    def on_command(cls, msg):
        u = list(msg.velocities)
        fast = bool(u) and max(abs(v) for v in u) >= cls.reversal_speed
        last = cls.last_command
        if fast and last is not None and len(last) == len(u):
            dot = sum(a * b for a, b in zip(u, last))
            norms = math.sqrt(sum(a * a for a in u) * sum(b * b for b in last))
            if dot < -0.5 * norms:
                cls.reversals += 1
        cls.commands += 1
        cls.last_command = u if fast else None

    @classmethod
    def on_diagnostics(cls, msg):
        for status in msg.status:
            cls.statuses.add((status.name.split(": ", 1)[-1], status.level, status.message))
            for value in status.values:
                if value.key == "outlier tips (gated)":
                    cls.gated_outliers = int(value.value)
                if value.key.startswith("process noise mode probabilities"):
                    cls.mode_probabilities = [float(p) for p in value.value.split()]
                if value.key.startswith("hold commands"):
                    cls.hold_commands = max(cls.hold_commands, int(value.value))

    def test_estimation(self):
        limit = rospy.get_param("~max_tip_error")
        # The covariance of the whole estimated body: one 3 x 3 block per backbone sample of the
        # active segments (base included), symmetric with a non-negative diagonal.
        msg = self.last_estimate
        self.assertIsNotNone(msg, "no estimate received")
        per_segment = rospy.get_param("/plant_simulator/manipulator/samples_per_segment", 10)
        samples = per_segment * msg.active_segments + 1
        self.assertEqual(len(msg.sample_covariance), 9 * samples)
        for k in range(samples):
            c = msg.sample_covariance[9 * k:9 * k + 9]
            self.assertTrue(all(c[4 * a] >= 0.0 for a in range(3)))
            self.assertAlmostEqual(c[1], c[3], delta=1e-15)
        window = rospy.get_param("~error_window", 2.0)
        self.assertEqual(self.summary["active_segments"], self.summary["num_segments"],
                         "not all segments active")
        errors = [max(e) for t, e in self.monitor.tip_errors_after_activation
                  if t >= self.until - window]
        received = [t for t in self.monitor.estimate_times_after_activation
                    if t >= self.until - window]
        self.assertGreater(len(errors), 0.9 * window / 0.025,
                           "too few paired estimates: %d, of %d estimates received"
                           % (len(errors), len(received)))
        self.assertLess(max(errors), limit,
                        "tip error %.2f mm over the last %.1f s" % (1e3 * max(errors), window))

    def test_collision_free(self):
        limit = rospy.get_param("~min_clearance")
        self.assertIsNotNone(self.summary["min_clearance_m"], "no clearance received")
        self.assertGreater(self.summary["min_clearance_m"], limit,
                           "clearance %.2f mm at t = %s s" % (1e3 * self.summary["min_clearance_m"],
                                                              self.summary["min_clearance_time_s"]))
        self.assertEqual(self.summary["collision_steps"], 0)

    def test_clearance_reaches_below(self):
        limit = rospy.get_param("~clearance_below")
        self.assertIsNotNone(self.summary["min_clearance_m"], "no clearance received")
        self.assertLess(self.summary["min_clearance_m"], limit,
                        "clearance never below %.2f mm" % (1e3 * limit))

    def test_target_reached(self):
        limit = rospy.get_param("~max_target_error")
        error = self.summary["target_error_final_m"]
        self.assertTrue(math.isfinite(error), "no target error")
        self.assertLess(error, limit, "tip %.2f mm from the target" % (1e3 * error))

    def test_nodelets(self):
        expected = rospy.get_param("~expect_nodelets")
        self.assertEqual(sorted(self.loaded_nodelets),
                         sorted("/" + name for name in expected["nodelets"]))
        if rospy.get_param("/use_sim_time", False):
            # The manager takes /clock for all its nodelets; the `nodelet load` processes (named
            # after the nodelets) hold only a bond and must not take /clock at every step.
            self.assertIn("/" + expected["manager"], self.clock_subscribers)
            loaders = set("/" + name for name in expected["nodelets"])
            self.assertFalse(loaders & set(self.clock_subscribers),
                             "/clock subscribers: %s" % self.clock_subscribers)

    def test_frames(self):
        self.assertTrue(self.frames_ok, self.frames_error)

    def test_outliers_gated(self):
        wanted = rospy.get_param("~min_gated_outliers")
        self.assertIsNotNone(self.gated_outliers, "no estimator diagnostics received")
        self.assertGreaterEqual(self.gated_outliers, wanted,
                                "%d outlier tips gated, expected >= %d" % (self.gated_outliers,
                                                                           wanted))

    def test_nominal_mode_probability(self):
        limit = rospy.get_param("~max_nominal_mode_probability")
        self.assertIsNotNone(self.mode_probabilities, "no process-noise mode probabilities in the"
                             " estimator's diagnostics")
        self.assertAlmostEqual(sum(self.mode_probabilities), 1.0, delta=1e-4)
        self.assertLess(self.mode_probabilities[0], limit,
                        "mode probabilities %s" % self.mode_probabilities)

    def test_expected_status(self):
        levels = {"OK": 0, "WARN": 1, "ERROR": 2}
        for expectation in rospy.get_param("~expect_status"):
            task, level, text = expectation.split("|", 2)
            found = [s for s in self.statuses
                     if s[0] == task and s[1] == levels[level] and text in s[2]]
            self.assertTrue(found, "no %s status of '%s' containing '%s'; seen: %s" % (
                level, task, text, sorted(m for t, _, m in self.statuses if t == task)[:20]))

    def test_forbidden_status(self):
        for text in rospy.get_param("~forbid_status"):
            found = sorted(set(m for _, _, m in self.statuses if text in m))
            self.assertEqual(found, [], "status containing '%s'" % text)

    def test_command_reversals(self):
        limit = rospy.get_param("~max_command_reversal_fraction")
        self.assertGreater(self.commands, 100, "too few commands on tendon_velocity")
        fraction = float(self.reversals) / self.commands
        print("commands reversed at speed: %d of %d" % (self.reversals, self.commands))
        self.assertLessEqual(fraction, limit, "%d of %d commands reversed at speed" % (
            self.reversals, self.commands))

    def test_hold_commands(self):
        # In lock step every input arrives in time, whatever the load: no step may be held.
        self.assertGreaterEqual(self.hold_commands, 0, "no controller diagnostics received")
        self.assertLessEqual(self.hold_commands, rospy.get_param("~max_hold_commands"),
                             "the controller held (u = 0) for missing or mis-stamped inputs")


# Each check exists only when its parameter is set, so that no check passes by doing nothing.
CHECKS = {"test_estimation": "~max_tip_error", "test_collision_free": "~min_clearance",
          "test_clearance_reaches_below": "~clearance_below",
          "test_target_reached": "~max_target_error", "test_frames": "~check_frames",
          "test_outliers_gated": "~min_gated_outliers",
          "test_nominal_mode_probability": "~max_nominal_mode_probability",
          "test_expected_status": "~expect_status",
          "test_forbidden_status": "~forbid_status",
          "test_hold_commands": "~max_hold_commands",
          "test_command_reversals": "~max_command_reversal_fraction",
          "test_nodelets": "~expect_nodelets"}

if __name__ == "__main__":
    rospy.init_node("check_scenario")
    for method, parameter in CHECKS.items():
        if not rospy.has_param(parameter) or rospy.get_param(parameter) is False:
            delattr(ScenarioTest, method)
    rostest.rosrun(PKG, "check_scenario", ScenarioTest, sys.argv)
