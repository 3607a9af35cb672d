#!/usr/bin/python3
"""rostest node: stands in for the controller and the motor drivers of two actuator bridges
(group/: config/actuator_bridge.yaml, a JointGroupVelocityController; joint/: per-joint topics,
a motor limited to 2 rad/s, zeros at start) and checks the motor commands, the zero commands on
a timeout, the measured tendon deviations and the diagnostics.

Phases (wall time): `states` 0.5 s of joint states only; `commands` 0.6 s of tendon_velocity at
40 Hz with the joint states; `silence` 0.6 s without commands; `missing joint` 0.5 s of joint
states that lack one joint (joint/).
"""
import sys
import threading
import time
import unittest

import rospy
import rostest
from continuum_navigation.msg import TendonState, TendonVelocity
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray

PKG = "continuum_navigation"
GROUP_JOINTS = ["tendon_%d_%d" % (i, j) for i in (1, 2, 3) for j in (1, 2, 3)]
JOINT_JOINTS = ["m%d" % k for k in range(9)]
GROUP_SIGNS = [1.0] * 6 + [-1.0] * 3
COMMAND = [0.04, -0.01, 0.0, 0.002, 0.0, 0.0, 0.0, 0.0, -0.003]  # [m/s]
STATE_START = [0.1 * k for k in range(9)]  # motor positions at start [rad]


def positions(t):
    """Motor positions at wall time t since the start [rad]."""
    return [p + 0.5 * t * (k + 1) for k, p in enumerate(STATE_START)]


class ActuatorBridgeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = threading.Lock()
        cls.group = []    # (time, data)
        cls.joint = {}    # topic -> [(time, value)]
        cls.states = {"group": [], "joint": []}  # (time, stamp, deviations)
        cls.statuses = {"group": [], "joint": []}
        rospy.Subscriber("group/joint_group_velocity_controller/command", Float64MultiArray,
                         lambda m: cls.record(cls.group, m.data), queue_size=1000)
        topics = ["m%d_velocity_controller/command" % k for k in range(8)] + \
            ["last_motor/command"]
        cls.topics = ["joint/" + t for t in topics]
        for topic in cls.topics:
            cls.joint[topic] = []
            rospy.Subscriber(topic, Float64, lambda m, t=topic: cls.record(cls.joint[t], m.data),
                             queue_size=1000)
        for ns in ("group", "joint"):
            rospy.Subscriber(ns + "/measured_state", TendonState,
                             lambda m, ns=ns: cls.record(cls.states[ns],
                                                         (m.header.stamp.to_sec(),
                                                          list(m.deviations))),
                             queue_size=1000)
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls.on_diagnostics, queue_size=1000)
        commands = {ns: rospy.Publisher(ns + "/tendon_velocity", TendonVelocity, queue_size=10)
                    for ns in ("group", "joint")}
        joint_states = {ns: rospy.Publisher(ns + "/joint_states", JointState, queue_size=10)
                        for ns in ("group", "joint")}
        publishers = list(commands.values()) + list(joint_states.values())
        deadline = time.time() + 30.0
        while time.time() < deadline and not all(p.get_num_connections() for p in publishers):
            time.sleep(0.1)
        time.sleep(1.0)
        cls.start = time.time()
        cls.phases = {}
        for phase, duration, command, missing in [("states", 0.5, False, None),
                                                  ("commands", 0.6, True, None),
                                                  ("silence", 0.6, False, None),
                                                  ("missing joint", 0.5, False, "m3")]:
            begin = time.time()
            while time.time() < begin + duration:
                t = time.time() - cls.start
                theta = positions(t)
                stamp = rospy.Time.from_sec(1000.0 + t)
                joint_states["group"].publish(JointState(
                    header=rospy.Header(stamp=stamp), name=GROUP_JOINTS, position=theta))
                names = [n for n in JOINT_JOINTS if n != missing]
                joint_states["joint"].publish(JointState(
                    header=rospy.Header(stamp=stamp), name=names,
                    position=[theta[JOINT_JOINTS.index(n)] for n in names]))
                if command:
                    for publisher in commands.values():
                        publisher.publish(TendonVelocity(header=rospy.Header(stamp=stamp),
                                                         velocities=COMMAND, gate=1.0))
                time.sleep(0.025)
            cls.phases[phase] = (begin, time.time())
        time.sleep(0.3)

    @classmethod
    def record(cls, store, value):
        with cls.lock:
            store.append((time.time(), value))

    @classmethod
    def on_diagnostics(cls, msg):
        with cls.lock:
            for status in msg.status:
                for ns in ("group", "joint"):
                    if status.name.startswith(ns + "/actuator_bridge:"):
                        cls.statuses[ns].append((time.time(), status.level, status.message))

    def within(self, store, phase, after=0.0):
        begin, end = self.phases[phase]
        with self.lock:
            return [v for t, v in store if begin + after <= t <= end]

    def assertStatus(self, ns, phase, level, text):
        begin, end = self.phases[phase]
        with self.lock:
            entries = [e for e in self.statuses[ns] if begin <= e[0] <= end + 0.3]
        self.assertTrue([e for e in entries if e[1] == level and text in e[2]],
                        "%s %s: no level %d '%s' in %s" % (ns, phase, level, text, entries[-4:]))

    def test_group_commands(self):
        sent = self.within(self.group, "commands", after=0.1)
        expected = [s * 26.0 * v / 0.006 for s, v in zip(GROUP_SIGNS, COMMAND)]
        moving = [d for d in sent if any(d)]
        self.assertGreater(len(moving), 10)
        for data in moving:
            for a, b in zip(data, expected):
                self.assertAlmostEqual(a, b, places=9)
        self.assertStatus("group", "commands", DiagnosticStatus.OK, "commanding")

    def test_per_joint_commands_are_scaled_to_the_limit(self):
        # m0: 0.04 m/s on a 10 mm pulley is 4 rad/s against a limit of 2: all at half speed.
        for k, topic in enumerate(self.topics):
            sent = [v for v in self.within(self.joint[topic], "commands", after=0.1)]
            self.assertGreater(len(sent), 10, topic)
            self.assertTrue(all(abs(v - 0.5 * COMMAND[k] / 0.01) < 1e-9 for v in sent),
                            "%s: %s" % (topic, sent[:3]))
        self.assertStatus("joint", "commands", DiagnosticStatus.WARN, "scaled by 0.500")

    def test_zero_commands_on_a_timeout(self):
        # command_timeout 0.1 s, then zeros at the bridge's 50 Hz.
        for store in [self.group] + [self.joint[t] for t in self.topics]:
            held = self.within(store, "silence", after=0.2)
            self.assertGreater(len(held), 0.6 * 0.4 * 50)
            self.assertTrue(all(not any(v) if isinstance(v, (list, tuple)) else v == 0.0
                                for v in held))
        for ns in ("group", "joint"):
            self.assertStatus(ns, "silence", DiagnosticStatus.WARN, "holding the motors")
        # Before the first command too.
        self.assertTrue(all(not any(d) for d in self.within(self.group, "states")))

    def test_measured_tendon_deviations(self):
        states = self.within(self.states["group"], "states")
        self.assertGreater(len(states), 10)
        for stamp, deviations in states:
            theta = positions(stamp - 1000.0)
            for k, l in enumerate(deviations):
                self.assertAlmostEqual(l, GROUP_SIGNS[k] * 0.006 * theta[k] / 26.0, places=9)
        # joint/: the first joint state is the straight arm.
        with self.lock:
            first_stamp = self.states["joint"][0][1][0]
        first = positions(first_stamp - 1000.0)
        for stamp, deviations in self.within(self.states["joint"], "states"):
            theta = positions(stamp - 1000.0)
            for k, l in enumerate(deviations):
                self.assertAlmostEqual(l, 0.01 * (theta[k] - first[k]), places=9)

    def test_a_missing_joint_stops_the_measured_state(self):
        self.assertEqual(self.within(self.states["joint"], "missing joint", after=0.05), [])
        self.assertGreater(len(self.within(self.states["group"], "missing joint")), 10)
        self.assertStatus("joint", "missing joint", DiagnosticStatus.WARN, "lack joint 'm3'")


if __name__ == "__main__":
    rospy.init_node("actuator_bridge_test")
    rostest.rosrun(PKG, "actuator_bridge", ActuatorBridgeTest, sys.argv)
