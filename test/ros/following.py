#!/usr/bin/python3
"""rostest node: the arm stops following its commands while the estimate looks fine.

The three nodes run the Fig. 5 circle in lock step at real-time pace; this node sits on one link
of the loop and breaks it at ~fault_time (scenario seconds). `~case`:
- `stalled_actuator`: between the controller and the plant (plant_simulator listens on
  `actuator/tendon_velocity`): the commands it forwards become zero, as if the motors stalled;
  the estimator still sees the controller's commands.
- `frozen_sensor`: between the tracker and the estimator (pose_estimator listens on
  `tracker/relayed`): tip 2's reading stops changing.
Checks: no "does not show the commanded motion" before the fault, an ERROR naming it within
~max_latency seconds after, the estimator alive and its estimates finite throughout.
"""
import math
import sys
import time
import unittest

import rospy
import rostest
from continuum_navigation.msg import TendonState, TendonVelocity, TipPositions
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

PKG = "continuum_navigation"
FAULT_TEXT = "does not show the commanded motion"


class Following(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.case = rospy.get_param("~case")
        cls.fault_time = rospy.get_param("~fault_time")
        cls.end_time = rospy.get_param("~end_time")
        cls.statuses = []  # (stamp, level, message) of "pose estimation"
        cls.estimates = []  # (stamp, all finite)
        cls.frozen = None
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls.on_diagnostics, queue_size=1000)
        rospy.Subscriber("estimated_state", TendonState, cls.on_estimate, queue_size=1000)
        if cls.case == "stalled_actuator":
            cls.out = rospy.Publisher("actuator/tendon_velocity", TendonVelocity, queue_size=100)
            rospy.Subscriber("tendon_velocity", TendonVelocity, cls.on_command, queue_size=100,
                             tcp_nodelay=True)
        else:
            cls.out = rospy.Publisher("tracker/relayed", TipPositions, queue_size=100)
            rospy.Subscriber("tracker/tip_positions", TipPositions, cls.on_frame, queue_size=100,
                             tcp_nodelay=True)
        deadline = time.time() + 90.0
        while (rospy.get_time() < cls.end_time and time.time() < deadline and
               not rospy.is_shutdown()):
            time.sleep(0.05)

    @classmethod
    def faulty(cls, stamp):
        return stamp.to_sec() >= cls.fault_time

    @classmethod
    def on_command(cls, msg):
        if msg._connection_header.get("callerid") == rospy.get_name():
            return
        if cls.faulty(msg.header.stamp):
            msg.velocities = [0.0] * len(msg.velocities)
        cls.out.publish(msg)

    @classmethod
    def on_frame(cls, msg):
        if cls.faulty(msg.header.stamp):
            if cls.frozen is None:
                cls.frozen = msg.positions[2]
            msg.positions[2] = cls.frozen
        cls.out.publish(msg)

    @classmethod
    def on_diagnostics(cls, msg):
        for status in msg.status:
            if status.name.endswith(": pose estimation"):
                cls.statuses.append((msg.header.stamp.to_sec(), status.level, status.message))

    @classmethod
    def on_estimate(cls, msg):
        cls.estimates.append((msg.header.stamp.to_sec(),
                              all(math.isfinite(v) for v in msg.deviations)))

    def test_reported_after_the_fault_only(self):
        before = [s for s in self.statuses if s[0] < self.fault_time and FAULT_TEXT in s[2]]
        self.assertEqual(before, [], "reported before the fault")
        latency = rospy.get_param("~max_latency")
        after = [s for s in self.statuses if self.fault_time <= s[0] <= self.fault_time + latency
                 and s[1] == DiagnosticStatus.ERROR and FAULT_TEXT in s[2]]
        self.assertTrue(after, "no ERROR within %.1f s of the fault; got %s" % (
            latency, sorted(set(s[2] for s in self.statuses if s[0] >= self.fault_time))[:5]))
        self.assertIn(rospy.get_param("~expect_text"), after[0][2])

    def test_estimator_alive_and_finite(self):
        self.assertTrue(self.estimates)
        self.assertGreater(self.estimates[-1][0], self.end_time - 0.5, "estimates stopped")
        self.assertTrue(all(finite for _, finite in self.estimates))


if __name__ == "__main__":
    rospy.init_node("following_test")
    rostest.rosrun(PKG, "following_" + rospy.get_param("~case"), Following, sys.argv)
