#!/usr/bin/python3
"""rostest node: the watchdogs act when an input stops, in simulated time owned by this node.

It stands in for the nodes it does not start: it publishes /clock (5 ms steps at real-time pace)
and, every 25 ms, the inputs of a phase. `~case`:
- `tracker`: pose_estimator and avoidance_controller run; this node is the plant (frames of the
  straight arm). The tracker goes silent for 1.5 s, then resumes.
- `controller`: two avoidance_controllers run, in `hold/` (~obstacle_fault: hold) and `warn/`
  (warn); this node publishes their estimates and obstacles, and stops, rejects and resumes
  them phase by phase.
- `actuators`: one avoidance_controller in `actuators/` with the tendon limits on the actuators;
  this node publishes its estimates, obstacles and actuator states (measured_state), and stops
  and resumes the actuator states.
It records every command (stamp, velocities) and every diagnostic status (stamp, level, message)
and checks them per phase: zero commands at the control rate while an input is missing, the
fault named on /diagnostics within 0.5 s, and OK with non-zero commands once it clears.
"""
import math
import sys
import threading
import time
import unittest

import rospy
import rostest
from continuum_navigation.msg import (MovingObstacle, ObstacleArray, TendonState, TendonVelocity,
                                      TipPositions)
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Point, Pose, Quaternion
from rosgraph_msgs.msg import Clock

PKG = "continuum_navigation"
DT = 0.025          # tracker and control period [s]
CLOCK_STEP = 0.005  # /clock resolution [s]
START = 1.0         # first simulated time [s]
LATENCY = 0.5       # a fault must show within this [s]
ANSWER_TIMEOUT = 2.0  # wall time the clock waits for the command answering an input [s]
SEGMENT = 0.12      # manipulator/segment_length [m]
STRAIGHT_TIPS = [Point(0.0, 0.0, SEGMENT * (i + 1)) for i in range(3)]


def _header(stamp):
    header = rospy.Header()
    header.stamp = rospy.Time.from_sec(stamp)
    header.frame_id = "world"
    return header


def estimate(stamp, segments=3):
    tips = [c for p in STRAIGHT_TIPS[:segments] for c in (p.x, p.y, p.z)]
    return TendonState(header=_header(stamp), num_segments=3, active_segments=segments,
                       deviations=[0.0] * (3 * segments), tip_positions=tips,
                       estimation_error=0.001)


def obstacles(stamp, valid=True):
    # Far from the arm: no repulsion, so that only the watchdog changes the command.
    orientation = Quaternion(0.0, 0.0, 0.0, 1.0 if valid else 0.0)
    sphere = MovingObstacle(id="far", shape=MovingObstacle.SPHERE, dimensions=[0.01],
                            pose=Pose(position=Point(1.0, 1.0, 1.0), orientation=orientation))
    return ObstacleArray(header=_header(stamp), obstacles=[sphere])


class Recorder(object):
    """Commands and diagnostics by namespace; the stand-in's clock and its phases."""

    def __init__(self, namespaces):
        self.lock = threading.Lock()
        self.now = START
        self.commands = {ns: [] for ns in namespaces}  # (stamp, max |u|, gate)
        self.statuses = {}                              # name -> [(stamp, level, message)]
        self.clock = rospy.Publisher("/clock", Clock, queue_size=10)
        self.subscribers = [rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics,
                                             queue_size=1000)]
        for ns in namespaces:
            self.subscribers.append(rospy.Subscriber(ns + "tendon_velocity", TendonVelocity,
                                                     self.on_command, ns, queue_size=1000))

    def on_command(self, msg, ns):
        if msg._connection_header.get("callerid") == rospy.get_name():
            return
        with self.lock:
            self.commands[ns].append((msg.header.stamp.to_sec(),
                                      max(abs(v) for v in msg.velocities), msg.gate))

    def on_diagnostics(self, msg):
        with self.lock:
            for status in msg.status:
                self.statuses.setdefault(status.name, []).append(
                    (msg.header.stamp.to_sec(), status.level, status.message))

    def publish_clock(self):
        self.clock.publish(Clock(clock=rospy.Time.from_sec(self.now)))

    def wait_for(self, condition, timeout=30.0):
        """Holds the clock at its start until condition() (the nodes are connected)."""
        deadline = time.time() + timeout
        while not condition() and time.time() < deadline and not rospy.is_shutdown():
            self.publish_clock()
            time.sleep(0.05)
        time.sleep(0.5)  # the other subscriptions of the nodes

    def run(self, duration, tick):
        """Advances the clock by duration [s]; tick(stamp) at every multiple of DT. A tick
        returns the namespaces that answer it with a command stamped `stamp`; the clock waits
        for those (up to ANSWER_TIMEOUT of wall time), so that a loaded machine neither drops
        an input nor sees it age. Returns the phase's (begin, end) in simulated seconds."""
        begin = self.now
        steps = int(round(duration / CLOCK_STEP))
        per_tick = int(round(DT / CLOCK_STEP))
        for i in range(steps):
            self.now = round(self.now + CLOCK_STEP, 6)
            self.publish_clock()
            if (i + 1) % per_tick == 0:
                self.wait_for_answers(tick(self.now) or [], self.now)
            time.sleep(CLOCK_STEP)
        return begin, self.now

    def wait_for_answers(self, namespaces, stamp):
        deadline = time.time() + ANSWER_TIMEOUT
        while time.time() < deadline and not rospy.is_shutdown():
            with self.lock:
                if all(any(abs(c[0] - stamp) < 1e-6 for c in self.commands[ns][-5:])
                       for ns in namespaces):
                    return
            time.sleep(0.001)

    def commands_in(self, ns, begin, end):
        with self.lock:
            return [c for c in self.commands[ns] if begin < c[0] <= end]

    def status_of(self, prefix, task):
        with self.lock:
            for name, entries in self.statuses.items():
                if name.startswith(prefix) and name.endswith(": " + task):
                    return list(entries)
        return []


class WatchdogCase(unittest.TestCase):
    """Checks shared by the cases; `recorder` and `phases` are set by setUpClass."""

    def assertHolds(self, ns, phase, after=LATENCY):
        """From `after` seconds into the phase on: only zero commands, at the control rate."""
        begin, end = self.phases[phase]
        commands = self.recorder.commands_in(ns, begin + after, end)
        expected = (end - begin - after) / DT
        self.assertGreaterEqual(len(commands), 0.8 * expected,
                                "%s%s: %d commands in %.2f s" % (ns, phase, len(commands),
                                                                 end - begin - after))
        self.assertLessEqual(len(commands), expected + 2, "%s%s: extra commands" % (ns, phase))
        moving = [c for c in commands if c[1] != 0.0]
        self.assertEqual(moving, [], "%s%s: non-zero commands %s" % (ns, phase, moving[:3]))

    def assertMoves(self, ns, phase, after=LATENCY):
        begin, end = self.phases[phase]
        commands = self.recorder.commands_in(ns, begin + after, end)
        self.assertGreater(len(commands), 0, "%s%s: no command" % (ns, phase))
        self.assertTrue(all(c[1] > 1e-6 for c in commands),
                        "%s%s: zero commands %s" % (ns, phase,
                                                    [c for c in commands if c[1] <= 1e-6][:3]))

    def assertStatus(self, prefix, task, phase, level, text, within=LATENCY):
        """Within `within` seconds of the phase's start a status of `level` naming `text` (or
        one of the texts of a tuple)."""
        begin, end = self.phases[phase]
        entries = self.recorder.status_of(prefix, task)
        self.assertTrue(entries, "no status '%s' of %s" % (task, prefix))
        texts = text if isinstance(text, tuple) else (text,)
        found = [e for e in entries if begin < e[0] <= min(end, begin + within) and e[1] == level
                 and any(t in e[2] for t in texts)]
        self.assertTrue(found, "%s%s in %s: no level %d '%s' within %.1f s; got %s" % (
            prefix, task, phase, level, text, within,
            [e for e in entries if begin < e[0] <= end]))


class TrackerSilent(WatchdogCase):
    """The real estimator and controller; the tracker stops for 1.5 s, then resumes."""

    @classmethod
    def setUpClass(cls):
        cls.recorder = recorder = Recorder([""])
        tracker = rospy.Publisher("tracker/tip_positions", TipPositions, queue_size=100)
        recorder.wait_for(lambda: tracker.get_num_connections() > 0 and
                          recorder.subscribers[1].get_num_connections() > 0)

        def frame(stamp):
            tracker.publish(TipPositions(header=_header(stamp), positions=STRAIGHT_TIPS,
                                         valid=[True] * 3))

        cls.phases = {}
        cls.phases["frames"] = recorder.run(2.0, frame)
        cls.phases["silent"] = recorder.run(1.5, lambda stamp: None)
        cls.phases["resumed"] = recorder.run(1.0, frame)
        time.sleep(0.3)

    def test_commands(self):
        self.assertMoves("", "frames", after=1.0)
        self.assertHolds("", "silent")
        self.assertMoves("", "resumed")

    def test_estimator_diagnostics(self):
        self.assertStatus("pose_estimator", "pose estimation", "silent", DiagnosticStatus.WARN,
                          "no tracker frame for")
        # Ten times ~tracker_timeout (0.1 s): an error.
        self.assertStatus("pose_estimator", "pose estimation", "silent", DiagnosticStatus.ERROR,
                          "no tracker frame for", within=1.5)
        self.assertStatus("pose_estimator", "pose estimation", "resumed", DiagnosticStatus.OK,
                          "segments estimated")

    def test_controller_diagnostics(self):
        self.assertStatus("avoidance_controller", "avoidance controller", "silent",
                          DiagnosticStatus.ERROR, "estimate stale")
        self.assertStatus("avoidance_controller", "avoidance controller", "resumed",
                          DiagnosticStatus.OK, "commanding")


class ControllerInputs(WatchdogCase):
    """Two controllers (obstacle_fault hold and warn) on this node's estimates and obstacles."""

    NAMESPACES = ["hold/", "warn/"]

    @classmethod
    def setUpClass(cls):
        cls.recorder = recorder = Recorder(cls.NAMESPACES)
        estimates = [rospy.Publisher(ns + "estimated_state", TendonState, queue_size=100)
                     for ns in cls.NAMESPACES]
        arrays = [rospy.Publisher(ns + "obstacles", ObstacleArray, queue_size=100)
                  for ns in cls.NAMESPACES]
        recorder.wait_for(lambda: all(p.get_num_connections() > 0 for p in estimates + arrays))

        def inputs(segments=3, obstacle="valid"):
            def tick(stamp):
                for ns in range(len(cls.NAMESPACES)):
                    if obstacle != "none":
                        arrays[ns].publish(obstacles(stamp, obstacle == "valid"))
                    if segments:
                        estimates[ns].publish(estimate(stamp, segments))
                return cls.NAMESPACES if segments else []
            return tick

        cls.phases = {}
        cls.phases["no estimate yet"] = recorder.run(1.0, inputs(segments=0, obstacle="none"))
        cls.phases["fine"] = recorder.run(1.0, inputs())
        cls.phases["obstacles stale"] = recorder.run(1.2, inputs(obstacle="none"))
        cls.phases["obstacles back"] = recorder.run(0.6, inputs())
        cls.phases["obstacles rejected"] = recorder.run(0.8, inputs(obstacle="rejected"))
        cls.phases["obstacles valid"] = recorder.run(0.6, inputs())
        cls.phases["estimate stale"] = recorder.run(1.0, inputs(segments=0))
        cls.phases["partial estimate"] = recorder.run(0.6, inputs(segments=1))
        # No fault changes here (the gate opens): the status follows at the periodic update.
        cls.phases["full estimate"] = recorder.run(1.5, inputs())
        time.sleep(0.3)

    def assertOneCommandPerEstimate(self, ns, phase):
        """Fresh estimates: exactly the estimates' commands, stamped with their stamps. From the
        second estimate on: the first after a gap may meet one last hold of the watchdog."""
        begin, end = self.phases[phase]
        stamps = [c[0] for c in self.recorder.commands_in(ns, begin + DT, end)]
        expected = [round(begin + DT * (i + 1), 6)
                    for i in range(1, int(round((end - begin) / DT)))]
        self.assertEqual([round(s, 6) for s in stamps], expected, "%s%s" % (ns, phase))

    def test_no_estimate_yet(self):
        for ns in self.NAMESPACES:
            self.assertHolds(ns, "no estimate yet")
            self.assertStatus(ns, "avoidance controller", "no estimate yet",
                              DiagnosticStatus.ERROR, "no estimate yet")

    def test_fresh_inputs(self):
        for ns in self.NAMESPACES:
            for phase in ("fine", "obstacles back", "obstacles valid", "full estimate"):
                self.assertMoves(ns, phase, after=0.1)
                self.assertOneCommandPerEstimate(ns, phase)
                self.assertStatus(ns, "avoidance controller", phase, DiagnosticStatus.OK,
                                  "commanding", within=1.2 if phase == "full estimate" else LATENCY)

    def test_obstacles_stale(self):
        # ~obstacle_timeout 0.5 s, then within LATENCY.
        self.assertHolds("hold/", "obstacles stale", after=0.5 + 0.1)
        self.assertOneCommandPerEstimate("hold/", "obstacles stale")
        self.assertStatus("hold/", "avoidance controller", "obstacles stale",
                          DiagnosticStatus.ERROR, "obstacles stale", within=0.5 + LATENCY)
        self.assertMoves("warn/", "obstacles stale", after=0.0)
        self.assertOneCommandPerEstimate("warn/", "obstacles stale")
        self.assertStatus("warn/", "avoidance controller", "obstacles stale",
                          DiagnosticStatus.WARN, "obstacles stale", within=0.5 + LATENCY)

    def test_obstacles_rejected(self):
        self.assertHolds("hold/", "obstacles rejected", after=0.1)
        self.assertOneCommandPerEstimate("hold/", "obstacles rejected")
        self.assertStatus("hold/", "avoidance controller", "obstacles rejected",
                          DiagnosticStatus.ERROR, "obstacle array rejected")
        self.assertMoves("warn/", "obstacles rejected", after=0.0)
        self.assertStatus("warn/", "avoidance controller", "obstacles rejected",
                          DiagnosticStatus.WARN, "obstacle array rejected")

    def test_estimate_stale(self):
        for ns in self.NAMESPACES:
            self.assertHolds(ns, "estimate stale")
            self.assertStatus(ns, "avoidance controller", "estimate stale",
                              DiagnosticStatus.ERROR, "estimate stale")
            # A restarted estimator covers n < N segments at first: still held.
            self.assertHolds(ns, "partial estimate", after=0.0)
            self.assertOneCommandPerEstimate(ns, "partial estimate")


class ActuatorInputs(WatchdogCase):
    """A controller with avoidance/tendon_limits: actuators on this node's estimates, obstacles
    and actuator states (measured_state): none yet, fresh, stopped, resumed."""

    NAMESPACES = ["actuators/"]

    @classmethod
    def setUpClass(cls):
        cls.recorder = recorder = Recorder(cls.NAMESPACES)
        ns = cls.NAMESPACES[0]
        estimates = rospy.Publisher(ns + "estimated_state", TendonState, queue_size=100)
        arrays = rospy.Publisher(ns + "obstacles", ObstacleArray, queue_size=100)
        actuators = rospy.Publisher(ns + "measured_state", TendonState, queue_size=100)
        recorder.wait_for(lambda: all(p.get_num_connections() > 0
                                      for p in (estimates, arrays, actuators)))

        def inputs(actuator_state=True):
            def tick(stamp):
                arrays.publish(obstacles(stamp))
                if actuator_state:
                    actuators.publish(estimate(stamp))
                estimates.publish(estimate(stamp))
                return cls.NAMESPACES
            return tick

        cls.phases = {}
        cls.phases["no actuator state yet"] = recorder.run(1.0, inputs(actuator_state=False))
        cls.phases["actuator state"] = recorder.run(1.0, inputs())
        cls.phases["actuator state stale"] = recorder.run(1.0, inputs(actuator_state=False))
        cls.phases["actuator state back"] = recorder.run(1.0, inputs())
        time.sleep(0.3)

    def test_holds_without_the_actuators(self):
        ns = self.NAMESPACES[0]
        self.assertHolds(ns, "no actuator state yet", after=0.1)
        self.assertStatus(ns, "avoidance controller", "no actuator state yet",
                          DiagnosticStatus.ERROR, "no actuator state")
        # ~actuator_timeout 0.1 s, then within LATENCY.
        self.assertHolds(ns, "actuator state stale", after=0.1 + 0.1)
        self.assertStatus(ns, "avoidance controller", "actuator state stale",
                          DiagnosticStatus.ERROR, "actuator state stale", within=0.1 + LATENCY)

    def test_moves_with_the_actuators(self):
        ns = self.NAMESPACES[0]
        for phase in ("actuator state", "actuator state back"):
            self.assertMoves(ns, phase, after=0.1)
            self.assertStatus(ns, "avoidance controller", phase, DiagnosticStatus.OK,
                              "commanding")


if __name__ == "__main__":
    rospy.init_node("watchdog_test")
    case = rospy.get_param("~case")
    rostest.rosrun(PKG, "watchdog_" + case,
                   {"tracker": TrackerSilent, "controller": ControllerInputs,
                    "actuators": ActuatorInputs}[case], sys.argv)
