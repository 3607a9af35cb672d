#!/usr/bin/python3
"""rostest node: stands in for four tracker drivers (tf, PoseStamped, TransformStamped,
PoseArray) and checks what each tracker bridge makes of them.

Phases, 40 Hz, stamps from 100 s on (the driver's, not the ROS time):
- `tracked` (1 s): every sensor reports;
- `dropout` (0.5 s): the middle segment's sensor is missing (tf: not published; PoseStamped: NaN;
  TransformStamped: not published; PoseArray: a zero quaternion, "out of volume");
- `wrong frame` (0.5 s): the PoseStamped driver stamps its readings in frame 'camera'.
"""
import math
import sys
import threading
import time
import unittest

import rospy
import rostest
import tf2_ros
from continuum_navigation.msg import TipPositions
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Pose, PoseArray, PoseStamped, Quaternion, TransformStamped

PKG = "continuum_navigation"
DT = 0.025
START = 100.0
NAMESPACES = ["tf", "pose", "transform", "array"]
# Sensor positions in the drivers' units, by segment (bottom first), at frame k.
TURNED = Quaternion(math.sin(math.pi / 4.0), 0.0, 0.0, math.cos(math.pi / 4.0))  # 90 deg about x


def tips(k):
    """The arm's tips in metres at frame k: a slow sway, so that each frame differs."""
    s = 0.01 * math.sin(0.1 * k)
    return [(s, 0.0, 0.12), (2 * s, 0.005, 0.24), (3 * s, 0.01, 0.36)]


class Driver(object):
    """Publishes frame k of every driver kind."""

    def __init__(self):
        self.broadcaster = tf2_ros.TransformBroadcaster()
        self.poses = [rospy.Publisher("pose/sensor_" + c, PoseStamped, queue_size=100)
                      for c in "abc"]
        self.transforms = [rospy.Publisher("transform/sensor_" + c, TransformStamped,
                                           queue_size=100) for c in "abc"]
        self.array = rospy.Publisher("array/tracker/pose_array", PoseArray, queue_size=100)

    def publishers(self):
        return self.poses + self.transforms + [self.array]

    def publish(self, k, missing=None, pose_frame="optical"):
        stamp = rospy.Time.from_sec(round(START + k * DT, 6))
        tf_frames = []
        array = PoseArray(header=rospy.Header(stamp=stamp, frame_id="optical"), poses=[None] * 3)
        for i, (x, y, z) in enumerate(tips(k)):
            gone = i == missing
            # tf: millimetres, in the Aurora configuration's frames.
            t = TransformStamped(header=rospy.Header(stamp=stamp, frame_id="aurora"),
                                 child_frame_id="aurora_sensor_%d" % i)
            t.transform.translation.x, t.transform.translation.y = 1e3 * x, 1e3 * y
            t.transform.translation.z = 1e3 * z
            t.transform.rotation.w = 1.0
            if not gone:
                tf_frames.append(t)
            # PoseStamped: metres; sensor b sits 10 mm from its tip along its own z axis, turned
            # 90 deg about x, so the tip is 10 mm along -y from the sensor.
            pose = Pose(orientation=Quaternion(0.0, 0.0, 0.0, 1.0))
            pose.position.x, pose.position.y, pose.position.z = x, y, z
            if i == 1:
                pose.orientation = TURNED
                pose.position.y = y + 0.01
            if gone:
                pose.position.x = float("nan")
            self.poses[i].publish(PoseStamped(
                header=rospy.Header(stamp=stamp, frame_id=pose_frame), pose=pose))
            # TransformStamped: millimetres.
            if not gone:
                m = TransformStamped(header=rospy.Header(stamp=stamp, frame_id="optical"),
                                     child_frame_id="sensor")
                m.transform = t.transform
                self.transforms[i].publish(m)
            # PoseArray: entry 2 is segment 1, entry 0 segment 2, entry 1 segment 3.
            entry = Pose(orientation=Quaternion(0.0, 0.0, 0.0, 0.0 if gone else 1.0))
            entry.position.x, entry.position.y, entry.position.z = x, y, z
            array.poses[{0: 2, 1: 0, 2: 1}[i]] = entry
        if tf_frames:
            self.broadcaster.sendTransform(tf_frames)
        self.array.publish(array)
        return stamp.to_sec()


class TrackerBridgeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = threading.Lock()
        cls.frames = {ns: [] for ns in NAMESPACES}
        cls.statuses = {ns: [] for ns in NAMESPACES}  # (wall time, level, message)
        subscribers = [rospy.Subscriber(ns + "/tracker/tip_positions", TipPositions, cls.on_frame,
                                        ns, queue_size=1000) for ns in NAMESPACES]
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls.on_diagnostics, queue_size=1000)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        driver = Driver()
        deadline = time.time() + 30.0
        while time.time() < deadline and not (
                all(s.get_num_connections() > 0 for s in subscribers) and
                all(p.get_num_connections() > 0 for p in driver.publishers())):
            time.sleep(0.1)
        time.sleep(1.0)
        cls.phases = {}
        k = 0
        for phase, frames, kwargs in [("tracked", 40, {}), ("dropout", 20, {"missing": 1}),
                                      ("wrong frame", 20, {"pose_frame": "camera"}),
                                      ("tracked again", 20, {})]:
            stamps = []
            begin = time.time()
            for _ in range(frames):
                stamps.append(driver.publish(k, **kwargs))
                k += 1
                time.sleep(DT)
            cls.phases[phase] = (stamps, begin, time.time())
        time.sleep(0.5)

    @classmethod
    def on_frame(cls, msg, ns):
        with cls.lock:
            cls.frames[ns].append(msg)

    @classmethod
    def on_diagnostics(cls, msg):
        with cls.lock:
            for status in msg.status:
                for ns in NAMESPACES:
                    if status.name.startswith("%s/tracker_bridge:" % ns):
                        cls.statuses[ns].append((time.time(), status.level, status.message))

    def frames_of(self, ns, phase):
        stamps = self.phases[phase][0]
        with self.lock:
            return {round(f.header.stamp.to_sec(), 6): f for f in self.frames[ns]
                    if stamps[0] - 1e-6 <= f.header.stamp.to_sec() <= stamps[-1] + 1e-6}

    def assertTips(self, ns, frame, k, valid=(True, True, True)):
        self.assertEqual(list(frame.valid), list(valid), "%s frame %d" % (ns, k))
        for i, expected in enumerate(tips(k)):
            if not valid[i]:
                continue
            p = frame.positions[i]
            error = math.sqrt((p.x - expected[0]) ** 2 + (p.y - expected[1]) ** 2 +
                              (p.z - expected[2]) ** 2)
            self.assertLess(error, 1e-9, "%s frame %d tip %d: %s, expected %s" % (
                ns, k, i, p, expected))

    def check_phase(self, ns, phase, first_k, valid=(True, True, True), share=1.0):
        stamps = self.phases[phase][0]
        frames = self.frames_of(ns, phase)
        # tf is polled: a frame may be missed under load, none is invented or repeated.
        self.assertGreaterEqual(len(frames), share * len(stamps),
                                "%s %s: %d of %d frames" % (ns, phase, len(frames), len(stamps)))
        for j, stamp in enumerate(stamps):
            if round(stamp, 6) in frames:
                self.assertTips(ns, frames[round(stamp, 6)], first_k + j, valid)
        with self.lock:
            all_stamps = [f.header.stamp.to_sec() for f in self.frames[ns]]
        self.assertEqual(len(all_stamps), len(set(all_stamps)), "%s: repeated stamps" % ns)
        self.assertEqual(all_stamps, sorted(all_stamps), "%s: stamps out of order" % ns)

    def test_every_input_kind_gives_the_tips(self):
        for ns in NAMESPACES:
            self.check_phase(ns, "tracked", 0, share=0.9 if ns == "tf" else 1.0)
            with self.lock:
                frame_ids = set(f.header.frame_id for f in self.frames[ns])
            self.assertEqual(frame_ids, {"aurora" if ns == "tf" else "optical"}, ns)

    def test_a_missing_sensor_is_invalid(self):
        for ns in NAMESPACES:
            self.check_phase(ns, "dropout", 40, valid=(True, False, True),
                             share=0.9 if ns == "tf" else 1.0)
            self.assertStatus(ns, "dropout", DiagnosticStatus.WARN, "sensors missing")
            self.check_phase(ns, "tracked again", 80, share=0.9 if ns == "tf" else 1.0)

    def test_readings_in_a_wrong_frame_are_ignored(self):
        self.assertEqual(self.frames_of("pose", "wrong frame"), {})
        self.assertStatus("pose", "wrong frame", DiagnosticStatus.ERROR, "'camera' ignored")
        self.check_phase("array", "wrong frame", 60)

    def test_the_registration_is_on_tf_static(self):
        t = self.tf_buffer.lookup_transform("world", "aurora", rospy.Time(0),
                                            rospy.Duration(5.0)).transform
        self.assertAlmostEqual(t.translation.x, 0.1)
        self.assertAlmostEqual(t.translation.y, 0.2)
        self.assertAlmostEqual(t.translation.z, 0.3)
        self.assertAlmostEqual(t.rotation.z, math.sqrt(0.5))
        self.assertAlmostEqual(t.rotation.w, math.sqrt(0.5))

    def assertStatus(self, ns, phase, level, text):
        _, begin, end = self.phases[phase]
        with self.lock:
            entries = [e for e in self.statuses[ns] if begin <= e[0] <= end + 0.5]
        self.assertTrue([e for e in entries if e[1] == level and text in e[2]],
                        "%s %s: no level %d '%s' in %s" % (ns, phase, level, text, entries[-5:]))


if __name__ == "__main__":
    rospy.init_node("tracker_bridge_test")
    rostest.rosrun(PKG, "tracker_bridge", TrackerBridgeTest, sys.argv)
