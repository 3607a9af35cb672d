#!/usr/bin/python3
"""Test: the estimator is killed (SIGKILL) mid-run and respawned by roslaunch.

Not a rostest: rostest does not respawn nodes, so this test runs `roslaunch
continuum_navigation estimation_circle.launch` itself (its own master on a free port, real
time: no lock step, as on a robot, no rviz) and watches it as a node of that master. ~kill_after
seconds after the first estimate of every segment this node kills pose_estimator's process and
watches for ~end_after seconds. Checks: the plant keeps running
(the pipeline is not taken down), the controller holds (zero commands only) from 0.5 s after
the kill until the new estimator's estimate covers every segment, ERROR `estimate stale` on its
diagnostics within 0.5 s, and non-zero commands again after the restart.
"""
import os
import signal
import socket
import subprocess
import sys
import time
import unittest

import rosgraph
import rosnode
import rospy
from continuum_navigation.msg import TendonState, TendonVelocity
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

PKG = "continuum_navigation"
KILL_AFTER = 2.0  # [s] after the first estimate of every segment: the arm follows the circle
END_AFTER = 8.0   # [s] watched after the kill


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Respawn(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        port = free_port()
        os.environ["ROS_MASTER_URI"] = "http://127.0.0.1:%d" % port
        cls.launch = subprocess.Popen(
            ["roslaunch", "-p", str(port), PKG, "estimation_circle.launch", "rviz:=false",
             "sim_time:=false", "duration:=0", "output:=log"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            cls.watch()
        finally:
            os.killpg(cls.launch.pid, signal.SIGINT)
            try:
                cls.launch.wait(timeout=20.0)
            except subprocess.TimeoutExpired:
                os.killpg(cls.launch.pid, signal.SIGKILL)

    @classmethod
    def watch(cls):
        deadline = time.time() + 30.0
        while not rosgraph.Master("/respawn_test").is_online() and time.time() < deadline:
            time.sleep(0.2)
        rospy.init_node("respawn_test", disable_signals=True)
        cls.commands = []   # (ROS time received, max |u|)
        cls.estimates = []  # (ROS time received, active segments)
        cls.true_states = []
        cls.statuses = []   # (ROS time received, level, message) of the controller
        rospy.Subscriber("tendon_velocity", TendonVelocity, cls.on_command, queue_size=100)
        rospy.Subscriber("estimated_state", TendonState, cls.on_estimate, queue_size=100)
        rospy.Subscriber("true_state", TendonState,
                         lambda m: cls.true_states.append(rospy.get_time()), queue_size=100)
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls.on_diagnostics, queue_size=100)
        deadline = time.time() + 60.0
        while (not any(e[1] == 3 for e in cls.estimates) and time.time() < deadline and
               not rospy.is_shutdown()):
            time.sleep(0.05)
        time.sleep(KILL_AFTER)
        cls.old_pid = cls.estimator_pid()
        cls.kill = rospy.get_time()
        os.kill(cls.old_pid, signal.SIGKILL)
        cls.end = cls.kill + END_AFTER
        while rospy.get_time() < cls.end and time.time() < deadline:
            time.sleep(0.05)
        cls.new_pid = cls.estimator_pid()

    @staticmethod
    def estimator_pid():
        for _ in range(50):
            try:
                api = rosnode.get_api_uri(rosgraph.Master("/respawn_test"), "/pose_estimator",
                                         skip_cache=True)
                code, _, pid = rosnode.ServerProxy(api).getPid("/respawn_test")
                if code == 1:
                    return pid
            except Exception:  # the node may be (re)starting
                pass
            time.sleep(0.1)
        return None

    @classmethod
    def on_command(cls, msg):
        cls.commands.append((rospy.get_time(), max(abs(v) for v in msg.velocities),
                             msg.header.stamp.to_sec()))

    @classmethod
    def on_estimate(cls, msg):
        cls.estimates.append((rospy.get_time(), msg.active_segments, msg.header.stamp.to_sec()))

    @classmethod
    def on_diagnostics(cls, msg):
        for s in msg.status:
            if s.name.endswith(": avoidance controller"):
                cls.statuses.append((rospy.get_time(), s.level, s.message))

    def test_restarted_and_held(self):
        self.assertIsNotNone(self.old_pid)
        self.assertIsNotNone(self.new_pid, "no estimator after the kill")
        self.assertNotEqual(self.old_pid, self.new_pid)
        # The plant was not taken down.
        self.assertGreater(self.true_states[-1], self.end - 0.5)
        # The first estimate of the new process, and the first with every segment.
        # respawn_delay is 1 s: any estimate 0.5 s after the kill is the new process's.
        after = [e for e in self.estimates if e[0] > self.kill + 0.5]
        self.assertTrue(after, "no estimate after the kill")
        full = [t for t, n, _ in after if n == 3]
        self.assertTrue(full, "the new estimate never covered every segment")
        held = [c for c in self.commands if self.kill + 0.5 <= c[0] < after[0][0]]
        self.assertGreater(len(held), 10, "no hold commands during the outage")
        self.assertEqual([c for c in held if c[1] != 0.0], [], "moved without an estimate")
        # The command of an estimate carries its stamp (it may arrive here before the estimate).
        partial_stamps = set(e[2] for e in after if e[1] < 3)
        self.assertTrue(partial_stamps, "the new estimate was never partial")
        partial = [c for c in self.commands if c[2] in partial_stamps]
        self.assertEqual([c for c in partial if c[1] != 0.0], [],
                         "moved on a partial estimate")
        self.assertTrue([c for c in self.commands if c[0] > full[0] and c[1] > 1e-6],
                        "no motion after the restart")
        errors = [s for s in self.statuses if self.kill < s[0] <= self.kill + 0.5 and
                  s[1] == DiagnosticStatus.ERROR and "estimate stale" in s[2]]
        self.assertTrue(errors, "no ERROR 'estimate stale' within 0.5 s")


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun(PKG, "respawn", Respawn)
