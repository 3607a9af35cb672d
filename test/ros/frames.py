#!/usr/bin/python3
"""rostest node: inputs in other frames than `world`, in simulated time owned by this node.

pose_estimator and avoidance_controller run; this node is the clock, the tracker (frames of the
straight arm every 25 ms), the obstacle source, the target source and a static tf
world <- camera (turned 90 deg about z, 0.5 m away). Phase by phase:
- `camera`: the tracker frames, the obstacles and a target in `camera`: all used, in `world`
  (estimated tips on the straight arm, obstacle marker and active target at their world
  positions);
- `unknown tracker frame`: tracker frames in `nowhere` (no transform): refused, the estimator
  says so (ERROR naming the frame), no estimates, the controller holds;
- `unknown obstacle frame`: obstacle arrays in `nowhere`: the controller holds, ERROR naming the
  frame;
- `unknown target frame`: five targets in `nowhere` in a row: refused (WARN naming the frame)
  without a gap in the commands (no blocking tf lookup), the previous target kept.
"""
import math
import os
import sys
import time

import rospy
import rostest
import tf2_ros
from continuum_navigation.msg import MovingObstacle, ObstacleArray, TendonState, TipPositions
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Point, PointStamped, Pose, Quaternion, TransformStamped
from visualization_msgs.msg import MarkerArray

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from watchdog import DT, LATENCY, STRAIGHT_TIPS, Recorder, WatchdogCase  # noqa: E402

PKG = "continuum_navigation"
CAMERA_OFFSET = (0.5, 0.0, 0.0)  # world position of the camera origin [m]
OBSTACLE_WORLD = (0.3, 0.2, 0.4)  # far from the arm: no repulsion [m]
TARGET_WORLD = (0.04, 0.02, 0.32)  # [m]


def camera_from_world(p):
    """The camera frame is the world turned +90 deg about z and moved by CAMERA_OFFSET."""
    x, y, z = (p[0] - CAMERA_OFFSET[0], p[1] - CAMERA_OFFSET[1], p[2] - CAMERA_OFFSET[2])
    return (y, -x, z)


def header(stamp, frame):
    h = rospy.Header()
    h.stamp = rospy.Time.from_sec(stamp)
    h.frame_id = frame
    return h


class FrameRecorder(Recorder):
    def __init__(self):
        Recorder.__init__(self, [""])
        self.estimates = []  # (stamp, tip positions)
        self.obstacle_markers = []  # (stamp, marker position)
        self.targets = []  # (stamp, active target)
        self.subscribers += [
            rospy.Subscriber("estimated_state", TendonState, self.on_estimate, queue_size=1000),
            rospy.Subscriber("avoidance_controller/markers", MarkerArray, self.on_markers,
                             queue_size=1000),
            rospy.Subscriber("avoidance_controller/active_target", PointStamped, self.on_target,
                             queue_size=1000)]

    def on_estimate(self, msg):
        with self.lock:
            self.estimates.append((msg.header.stamp.to_sec(), list(msg.tip_positions)))

    def on_markers(self, msg):
        with self.lock:
            for m in msg.markers:
                if m.ns == "obstacles" and m.action == m.ADD:
                    p = m.pose.position
                    self.obstacle_markers.append((m.header.stamp.to_sec(), (p.x, p.y, p.z)))

    def on_target(self, msg):
        with self.lock:
            p = msg.point
            self.targets.append((msg.header.stamp.to_sec(), (p.x, p.y, p.z)))

    def within(self, entries, phase, after=0.0):
        begin, end = phase
        with self.lock:
            return [e for e in entries if begin + after < e[0] <= end]


class Frames(WatchdogCase):
    @classmethod
    def setUpClass(cls):
        cls.recorder = recorder = FrameRecorder()
        cls.broadcaster = tf2_ros.StaticTransformBroadcaster()
        t = TransformStamped()
        t.header.frame_id = "world"
        t.child_frame_id = "camera"
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = \
            CAMERA_OFFSET
        t.transform.rotation = Quaternion(0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4))
        cls.broadcaster.sendTransform(t)
        tracker = rospy.Publisher("tracker/tip_positions", TipPositions, queue_size=100)
        obstacles = rospy.Publisher("obstacles", ObstacleArray, queue_size=100)
        cls.target = rospy.Publisher("target", PointStamped, queue_size=10)
        recorder.wait_for(lambda: tracker.get_num_connections() > 0 and
                          obstacles.get_num_connections() > 0 and
                          cls.target.get_num_connections() > 0 and
                          recorder.subscribers[1].get_num_connections() > 0)

        def inputs(tracker_frame, obstacle_frame, targets_in=None):
            def tick(stamp):
                tips = STRAIGHT_TIPS
                if tracker_frame != "world":
                    tips = [Point(*camera_from_world((p.x, p.y, p.z))) for p in STRAIGHT_TIPS]
                tracker.publish(TipPositions(header=header(stamp, tracker_frame), positions=tips,
                                             valid=[True] * 3))
                where = camera_from_world(OBSTACLE_WORLD) if obstacle_frame != "world" \
                    else OBSTACLE_WORLD
                sphere = MovingObstacle(id="ball", shape=MovingObstacle.SPHERE,
                                        dimensions=[0.01],
                                        pose=Pose(position=Point(*where),
                                                  orientation=Quaternion(0, 0, 0, 1)))
                obstacles.publish(ObstacleArray(header=header(stamp, obstacle_frame),
                                                obstacles=[sphere]))
                if targets_in and not targets_in["sent"]:
                    for _ in range(targets_in["count"]):
                        cls.target.publish(PointStamped(
                            header=header(stamp, targets_in["frame"]),
                            point=Point(*camera_from_world(TARGET_WORLD))))
                    targets_in["sent"] = True
            return tick

        cls.phases = {}
        cls.phases["world"] = recorder.run(1.5, inputs("world", "world"))
        cls.phases["camera"] = recorder.run(
            1.5, inputs("camera", "camera", {"frame": "camera", "count": 1, "sent": False}))
        cls.phases["unknown tracker frame"] = recorder.run(1.0, inputs("nowhere", "camera"))
        cls.phases["tracker back"] = recorder.run(1.0, inputs("camera", "camera"))
        cls.phases["unknown obstacle frame"] = recorder.run(1.0, inputs("camera", "nowhere"))
        cls.phases["obstacles back"] = recorder.run(1.0, inputs("camera", "camera"))
        cls.phases["unknown target frame"] = recorder.run(
            1.0, inputs("camera", "camera", {"frame": "nowhere", "count": 5, "sent": False}))
        time.sleep(0.3)

    def test_camera_inputs_are_used_in_world(self):
        estimates = self.recorder.within(self.recorder.estimates, self.phases["camera"], 0.3)
        self.assertGreater(len(estimates), 0.8 * 1.2 / DT)
        for _, tips in estimates:
            for i, p in enumerate(STRAIGHT_TIPS):
                error = math.dist(tips[3 * i:3 * i + 3], (p.x, p.y, p.z))
                self.assertLess(error, 0.002, "tip %d %.1f mm off in camera frames" % (
                    i, 1e3 * error))
        markers = self.recorder.within(self.recorder.obstacle_markers, self.phases["camera"], 0.1)
        self.assertTrue(markers, "no obstacle marker")
        for _, p in markers:
            self.assertLess(math.dist(p, OBSTACLE_WORLD), 1e-6)
        targets = self.recorder.within(self.recorder.targets, self.phases["camera"], 0.3)
        self.assertTrue(targets, "no active target")
        self.assertLess(math.dist(targets[-1][1], TARGET_WORLD), 1e-6)
        self.assertMoves("", "camera", after=0.3)
        self.assertStatus("pose_estimator", "pose estimation", "camera", DiagnosticStatus.OK,
                          "segments estimated", within=1.5)

    def test_unknown_tracker_frame_is_refused(self):
        self.assertEqual(
            self.recorder.within(self.recorder.estimates, self.phases["unknown tracker frame"],
                                 DT), [])
        self.assertStatus("pose_estimator", "pose estimation", "unknown tracker frame",
                          DiagnosticStatus.ERROR, "no transform from frame 'nowhere'")
        self.assertHolds("", "unknown tracker frame")
        self.assertMoves("", "tracker back", after=LATENCY)

    def test_unknown_obstacle_frame_holds(self):
        self.assertHolds("", "unknown obstacle frame", after=0.1)
        self.assertStatus("avoidance_controller", "avoidance controller",
                          "unknown obstacle frame", DiagnosticStatus.ERROR,
                          "no transform from frame 'nowhere'")
        self.assertMoves("", "obstacles back", after=0.1)

    def test_unknown_target_frame_does_not_block(self):
        phase = self.phases["unknown target frame"]
        stamps = [c[0] for c in self.recorder.commands_in("", phase[0], phase[1])]
        self.assertGreater(len(stamps), 0.9 * 1.0 / DT)
        gaps = [b - a for a, b in zip(stamps, stamps[1:])]
        self.assertLess(max(gaps), 2.5 * DT, "commands stopped for %.3f s" % max(gaps))
        self.assertStatus("avoidance_controller", "avoidance controller", "unknown target frame",
                          DiagnosticStatus.WARN, "target refused (no transform from frame "
                          "'nowhere'")
        targets = self.recorder.within(self.recorder.targets, phase, 0.1)
        self.assertTrue(targets)
        self.assertTrue(all(math.dist(t[1], TARGET_WORLD) < 1e-6 for t in targets),
                        "the previous target was not kept")
        self.assertMoves("", "unknown target frame")


if __name__ == "__main__":
    rospy.init_node("frames_test")
    rostest.rosrun(PKG, "frames", Frames, sys.argv)
