#!/usr/bin/python3
"""rostest node: the controller stops and says why on impossible inputs, in simulated time.

It stands in for the nodes it does not start: it publishes /clock (5 ms steps at real-time pace)
and, every 25 ms, the estimate of the straight arm (the estimator) and the obstacles of a phase.
Phases: a far sphere (normal commands); a sphere centred on the backbone (inside the body); the
far sphere again; a 10 m sphere that contains the arm; the far sphere again; a target 1 m away
(unreachable). It records every command and every diagnostic status and checks per phase: zero
commands and an ERROR naming "obstacle inside the body" and the obstacle's id within 0.5 s while
an obstacle is inside, OK with non-zero commands within 0.5 s once it is gone, a WARN "target
unreachable" for the far target, finite commands within the velocity limit throughout, and the
controller still running at the end.
"""
import math
import sys
import threading
import time
import unittest

import rosnode
import rospy
import rostest
from continuum_navigation.msg import MovingObstacle, ObstacleArray, TendonState, TendonVelocity
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Point, PointStamped, Pose, Quaternion
from rosgraph_msgs.msg import Clock

PKG = "continuum_navigation"
DT = 0.025          # estimate and control period [s]
CLOCK_STEP = 0.005  # /clock resolution [s]
START = 1.0         # first simulated time [s]
LATENCY = 0.5       # a fault must show within this [s]
SEGMENT = 0.12      # manipulator/segment_length [m]
VELOCITY_MAX = 0.05  # manipulator/tendon_velocity_max [m/s]
TASK = "avoidance controller"
NODE = "/avoidance_controller"


def _header(stamp):
    header = rospy.Header()
    header.stamp = rospy.Time.from_sec(stamp)
    header.frame_id = "world"
    return header


def estimate(stamp):
    """The straight arm, every segment estimated, the gate open."""
    tips = [c for i in range(3) for c in (0.0, 0.0, SEGMENT * (i + 1))]
    return TendonState(header=_header(stamp), num_segments=3, active_segments=3,
                       deviations=[0.0] * 9, tip_positions=tips, estimation_error=0.001)


def sphere(name, radius, x, y, z):
    return MovingObstacle(id=name, shape=MovingObstacle.SPHERE, dimensions=[radius],
                          pose=Pose(position=Point(x, y, z),
                                    orientation=Quaternion(0.0, 0.0, 0.0, 1.0)))


FAR = sphere("far", 0.01, 1.0, 1.0, 1.0)           # no repulsion
INNER = sphere("inner", 0.01, 0.0, 0.0, 0.18)      # centred on segment 2's backbone
HUGE = sphere("huge", 10.0, 0.1, 0.2, 0.3)         # contains the whole arm
UNREACHABLE = Point(1.0, 0.0, 0.2)                 # 1 m from the base, beyond its 0.45 m reach


class Recorder(object):
    """Commands and diagnostics; the stand-in's clock."""

    def __init__(self):
        self.lock = threading.Lock()
        self.now = START
        self.commands = []  # (stamp, velocities)
        self.statuses = []  # (stamp, level, message, {key: value})
        self.clock = rospy.Publisher("/clock", Clock, queue_size=10)
        self.diagnostics = rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics,
                                            queue_size=1000)
        self.command_subscriber = rospy.Subscriber("tendon_velocity", TendonVelocity,
                                                   self.on_command, queue_size=1000)

    def on_command(self, msg):
        with self.lock:
            self.commands.append((msg.header.stamp.to_sec(), list(msg.velocities)))

    def on_diagnostics(self, msg):
        with self.lock:
            for status in msg.status:
                if status.name.endswith(": " + TASK):
                    self.statuses.append((msg.header.stamp.to_sec(), status.level,
                                          status.message,
                                          {kv.key: kv.value for kv in status.values}))

    def publish_clock(self):
        self.clock.publish(Clock(clock=rospy.Time.from_sec(self.now)))

    def wait_for(self, condition, timeout=30.0):
        """Holds the clock at its start until condition() (the node is connected)."""
        deadline = time.time() + timeout
        while not condition() and time.time() < deadline and not rospy.is_shutdown():
            self.publish_clock()
            time.sleep(0.05)
        time.sleep(0.5)  # the other subscriptions of the node

    def run(self, duration, tick):
        """Advances the clock by duration [s]; tick(stamp) at every multiple of DT. Returns the
        phase's (begin, end) in simulated seconds."""
        begin = self.now
        steps = int(round(duration / CLOCK_STEP))
        per_tick = int(round(DT / CLOCK_STEP))
        for i in range(steps):
            self.now = round(self.now + CLOCK_STEP, 6)
            self.publish_clock()
            if (i + 1) % per_tick == 0:
                tick(self.now)
            time.sleep(CLOCK_STEP)
        return begin, self.now

    def commands_in(self, begin, end):
        with self.lock:
            return [c for c in self.commands if begin < c[0] <= end]

    def statuses_in(self, begin, end):
        with self.lock:
            return [s for s in self.statuses if begin < s[0] <= end]


class ImpossibleInputs(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.recorder = recorder = Recorder()
        estimates = rospy.Publisher("estimated_state", TendonState, queue_size=100)
        arrays = rospy.Publisher("obstacles", ObstacleArray, queue_size=100)
        target = rospy.Publisher("target", PointStamped, queue_size=10, latch=True)
        recorder.wait_for(lambda: estimates.get_num_connections() > 0 and
                          arrays.get_num_connections() > 0 and
                          target.get_num_connections() > 0 and
                          recorder.command_subscriber.get_num_connections() > 0)

        def inputs(*obstacles):
            def tick(stamp):
                arrays.publish(ObstacleArray(header=_header(stamp), obstacles=list(obstacles)))
                estimates.publish(estimate(stamp))
            return tick

        cls.phases = {}
        cls.phases["far sphere"] = recorder.run(1.0, inputs(FAR))
        cls.phases["sphere inside"] = recorder.run(1.0, inputs(FAR, INNER))
        cls.phases["inside removed"] = recorder.run(1.0, inputs(FAR))
        cls.phases["10 m sphere"] = recorder.run(1.0, inputs(HUGE))
        cls.phases["10 m removed"] = recorder.run(1.0, inputs(FAR))
        target.publish(PointStamped(header=_header(recorder.now), point=UNREACHABLE))
        cls.phases["unreachable target"] = recorder.run(1.5, inputs(FAR))
        cls.alive = rosnode.rosnode_ping(NODE, max_count=1)
        time.sleep(0.3)

    def assertHolds(self, phase, after=0.1):
        """From `after` seconds into the phase on: only zero commands, one per estimate."""
        begin, end = self.phases[phase]
        commands = self.recorder.commands_in(begin + after, end)
        self.assertGreaterEqual(len(commands), 0.8 * (end - begin - after) / DT,
                                "%s: %d commands" % (phase, len(commands)))
        moving = [c for c in commands if any(v != 0.0 for v in c[1])]
        self.assertEqual(moving, [], "%s: non-zero commands %s" % (phase, moving[:3]))

    def assertMoves(self, phase, after=LATENCY):
        begin, end = self.phases[phase]
        commands = self.recorder.commands_in(begin + after, end)
        self.assertGreater(len(commands), 0, "%s: no command" % phase)
        still = [c for c in commands if max(abs(v) for v in c[1]) <= 1e-6]
        self.assertEqual(still, [], "%s: zero commands %s" % (phase, still[:3]))

    def assertStatus(self, phase, level, *texts):
        """Within LATENCY of the phase's start a status of `level` whose message holds texts."""
        begin, end = self.phases[phase]
        entries = self.recorder.statuses_in(begin, end)
        found = [e for e in entries if e[0] <= begin + LATENCY and e[1] == level and
                 all(t in e[2] for t in texts)]
        self.assertTrue(found, "%s: no level %d %s within %.1f s; got %s" % (
            phase, level, texts, LATENCY, [e[:3] for e in entries]))
        return found[0]

    def test_commands_finite_and_bounded(self):
        commands = self.recorder.commands_in(0.0, self.recorder.now)
        self.assertGreater(len(commands), 0.8 * (self.recorder.now - START) / DT)
        bad = [c for c in commands
               if not all(math.isfinite(v) and abs(v) <= VELOCITY_MAX * (1 + 1e-9)
                          for v in c[1])]
        self.assertEqual(bad, [], "commands not finite or beyond the velocity limit: %s" % bad[:3])

    def test_normal_commands(self):
        self.assertMoves("far sphere")
        self.assertStatus("far sphere", DiagnosticStatus.OK, "commanding")

    def test_sphere_inside_the_body(self):
        self.assertHolds("sphere inside")
        self.assertStatus("sphere inside", DiagnosticStatus.ERROR, "obstacle inside the body",
                          "inner")
        self.assertMoves("inside removed")
        self.assertStatus("inside removed", DiagnosticStatus.OK, "commanding")

    def test_sphere_containing_the_arm(self):
        self.assertHolds("10 m sphere")
        self.assertStatus("10 m sphere", DiagnosticStatus.ERROR, "obstacle inside the body",
                          "huge")
        self.assertMoves("10 m removed")
        self.assertStatus("10 m removed", DiagnosticStatus.OK, "commanding")

    def test_unreachable_target(self):
        status = self.assertStatus("unreachable target", DiagnosticStatus.WARN,
                                   "target unreachable")
        # The remaining distance [m] is named: the stand-in's arm stays straight, its tip at
        # (0, 0, 0.36) m.
        remaining = math.hypot(UNREACHABLE.x, UNREACHABLE.z - 3 * SEGMENT)
        self.assertIn("%.3f m" % remaining, status[2])
        self.assertAlmostEqual(float(status[3]["target distance [m]"]), remaining, places=4)

    def test_node_alive(self):
        self.assertTrue(self.alive, "%s does not answer" % NODE)
        # Still commanding at the end, one command per estimate.
        begin, end = self.phases["unreachable target"]
        self.assertGreaterEqual(len(self.recorder.commands_in(end - 0.5, end)), 0.8 * 0.5 / DT)


if __name__ == "__main__":
    rospy.init_node("impossible_inputs_test")
    rostest.rosrun(PKG, "impossible_inputs", ImpossibleInputs, sys.argv)
