#!/usr/bin/python3
"""rostest node: NaN and wrong-size inputs are dropped and every output stays finite.

While the middle-segment avoidance scenario runs, this node keeps sending into the pipeline:
NaN and wrong-size tendon velocity commands (plant simulator and estimator), tracker frames with
NaN positions flagged valid and with the wrong sensor count (estimator), a NaN estimated state
(controller) and a NaN target (controller). It checks that the true state, the estimate, the
command and the controller's markers stay finite, that the scenario keeps advancing, and that the
nodes' diagnostics count the rejected inputs.
"""
import math
import sys
import time
import unittest

import rospy
import rostest
from continuum_navigation.msg import TendonState, TendonVelocity, TipPositions
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, PointStamped
from visualization_msgs.msg import MarkerArray

PKG = "continuum_navigation"
NAN = float("nan")


def finite(values):
    return all(math.isfinite(v) for v in values)


class NanInputTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.nonfinite = []
        cls.counts = {"true_state": 0, "estimated_state": 0, "tendon_velocity": 0, "markers": 0}
        cls.diagnostics = {}
        cls.last_stamp = 0.0
        subscribers = [
            rospy.Subscriber("true_state", TendonState, cls.on_state, "true_state",
                             queue_size=1000),
            rospy.Subscriber("estimated_state", TendonState, cls.on_state, "estimated_state",
                             queue_size=1000),
            rospy.Subscriber("tendon_velocity", TendonVelocity, cls.on_command, queue_size=1000),
            rospy.Subscriber("avoidance_controller/markers", MarkerArray, cls.on_markers,
                             queue_size=100),
            rospy.Subscriber("/diagnostics", DiagnosticArray, cls.on_diagnostics, queue_size=100),
        ]
        command = rospy.Publisher("tendon_velocity", TendonVelocity, queue_size=100)
        tracker = rospy.Publisher("tracker/tip_positions", TipPositions, queue_size=100)
        estimate = rospy.Publisher("estimated_state", TendonState, queue_size=100)
        target = rospy.Publisher("target", PointStamped, queue_size=100)

        deadline = time.time() + 60.0
        while cls.counts["estimated_state"] == 0 and time.time() < deadline:
            time.sleep(0.05)
        cls.injected = 0
        cls.start_count = cls.counts["true_state"]
        until = rospy.get_param("~until", 10.0)
        while cls.last_stamp < until and time.time() < deadline and not rospy.is_shutdown():
            now = rospy.Time.now()
            between = now + rospy.Duration(0.0125)  # between two frames: reaches the EKF step
            command.publish(TendonVelocity(velocities=[NAN] * 9, gate=1.0,
                                           header=_header(now)))
            command.publish(TendonVelocity(velocities=[0.01] * 4, gate=1.0,
                                           header=_header(now)))
            tracker.publish(TipPositions(positions=[Point(NAN, 0.0, NAN)] * 3,
                                         valid=[True] * 3, header=_header(between)))
            tracker.publish(TipPositions(positions=[Point()] * 2, valid=[True] * 2,
                                         header=_header(now)))
            estimate.publish(TendonState(num_segments=3, active_segments=3,
                                         deviations=[NAN] * 9, tip_positions=[0.0] * 9,
                                         header=_header(now)))
            target.publish(PointStamped(point=Point(NAN, NAN, NAN), header=_header(now)))
            cls.injected += 1
            time.sleep(0.02)
        cls.end_count = cls.counts["true_state"]
        time.sleep(2.0)  # one diagnostics period
        for s in subscribers:
            s.unregister()

    @classmethod
    def on_state(cls, msg, topic):
        cls.counts[topic] += 1
        if topic == "true_state" and msg.header.stamp.to_sec() > 0:
            start = rospy.get_param("plant_simulator/scenario_start", 1.0)
            cls.last_stamp = max(cls.last_stamp, msg.header.stamp.to_sec() - start)
        values = list(msg.deviations) + list(msg.covariance) + list(msg.tip_positions) + list(
            msg.tip_covariance) + [msg.estimation_error]
        if not finite(values):
            # The NaN estimates this node injects itself come back to it: skip those.
            if msg._connection_header.get("callerid") != rospy.get_name():
                cls.nonfinite.append(topic)

    @classmethod
    def on_command(cls, msg):
        if msg._connection_header.get("callerid") == rospy.get_name():
            return
        cls.counts["tendon_velocity"] += 1
        if not finite(list(msg.velocities) + [msg.gate]):
            cls.nonfinite.append("tendon_velocity")

    @classmethod
    def on_markers(cls, msg):
        cls.counts["markers"] += 1
        for m in msg.markers:
            p = m.pose.position
            values = [p.x, p.y, p.z, m.scale.x, m.scale.y, m.scale.z]
            for q in m.points:
                values += [q.x, q.y, q.z]
            if not finite(values):
                cls.nonfinite.append("markers %s/%d" % (m.ns, m.id))

    @classmethod
    def on_diagnostics(cls, msg):
        for status in msg.status:
            cls.diagnostics[status.name] = {kv.key: kv.value for kv in status.values}

    def counter(self, status, key):
        for name, values in self.diagnostics.items():
            if name.endswith(status) and key in values:
                return int(values[key])
        self.fail("no diagnostic '%s' in '%s' (have %s)" % (key, status, list(self.diagnostics)))

    def test_outputs_stay_finite(self):
        self.assertGreater(self.injected, 10)
        self.assertEqual(self.nonfinite, [], "non-finite outputs: %s" % self.nonfinite[:10])
        for topic, count in self.counts.items():
            self.assertGreater(count, 0, "nothing received on %s" % topic)

    def test_scenario_keeps_running(self):
        self.assertGreaterEqual(self.last_stamp, rospy.get_param("~until", 10.0) - 1e-6)
        self.assertGreater(self.end_count - self.start_count, 100)

    def test_rejections_counted(self):
        self.assertGreater(self.counter("pose estimation", "rejected commands"), 0)
        self.assertGreater(self.counter("pose estimation", "rejected tracker frames"), 0)
        self.assertGreater(self.counter("pose estimation", "rejected tips (non-finite)"), 0)
        self.assertGreater(self.counter("avoidance controller", "rejected estimates"), 0)
        self.assertGreater(self.counter("avoidance controller", "rejected targets"), 0)


def _header(stamp):
    header = rospy.Header()
    header.stamp = stamp
    header.frame_id = "world"
    return header


if __name__ == "__main__":
    rospy.init_node("nan_inputs_test")
    rostest.rosrun(PKG, "nan_inputs", NanInputTest, sys.argv)
