#!/usr/bin/python3
"""rostest node: tracker time that cannot be trusted, in simulated time owned by this node.

pose_estimator and avoidance_controller run; this node is the tracker (frames of the straight
arm every 25 ms) and the clock (5 ms steps at real-time pace, as watchdog.py). `~case`:
- `stamp_jump`: the clock runs on, the frame stamps jump back 10 s (a driver replaying old
  data), then forward again. The estimator restarts on the jump back; the controller holds while
  the estimates are stamped 10 s in the past and names that; both recover.
- `loop`: the clock and the stamps jump back 10 s together (a looping bag with /clock). The
  estimator restarts and re-converges at once instead of dropping 10 s of frames; the controller
  forgets the old time line (no command stamped in it after the jump) and commands again; both
  keep publishing diagnostics.
- `clock_lag`: every frame is stamped 3 s ahead of the clock, which never jumps back (the nodes'
  /clock falling behind a lock step that runs fast). The estimator answers every frame with its
  stamp and the controller commands on them: a lead beyond the highest time the clock has shown
  is a lagging clock, not a time line the clock has left. Then the frames carry wall-clock
  stamps (a driver that ignores /use_sim_time): no lagging clock explains that lead, and neither
  node answers them.
"""
import os
import sys
import time
import unittest

import rospy
import rostest
from continuum_navigation.msg import TendonState, TipPositions
from diagnostic_msgs.msg import DiagnosticStatus

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from watchdog import (DT, LATENCY, STRAIGHT_TIPS, Recorder, WatchdogCase,  # noqa: E402
                      _header)

PKG = "continuum_navigation"
JUMP = 10.0  # [s]
LAG = 3.0  # [s], more than the 2 s a clock may lag before the lead alone says "abandoned"


class TimeRecorder(Recorder):
    """Also the simulated time at which each command and estimate arrived."""

    def __init__(self):
        Recorder.__init__(self, [""])
        self.arrivals = []   # (arrival, stamp, max |u|)
        self.estimates = []  # (arrival, stamp, active segments)
        self.subscribers.append(rospy.Subscriber("estimated_state", TendonState,
                                                 self.on_estimate, queue_size=1000))

    def on_command(self, msg, ns):
        Recorder.on_command(self, msg, ns)
        with self.lock:
            self.arrivals.append((self.now, msg.header.stamp.to_sec(),
                                  max(abs(v) for v in msg.velocities)))

    def on_estimate(self, msg):
        with self.lock:
            self.estimates.append((self.now, msg.header.stamp.to_sec(), msg.active_segments))

    def arrived_in(self, entries, phase):
        begin, end = phase
        with self.lock:
            return [e for e in entries if begin < e[0] <= end]


class TimeCase(WatchdogCase):
    @classmethod
    def start(cls, start):
        cls.recorder = recorder = TimeRecorder()
        recorder.now = start
        cls.tracker = rospy.Publisher("tracker/tip_positions", TipPositions, queue_size=100)
        recorder.wait_for(lambda: cls.tracker.get_num_connections() > 0 and
                          recorder.subscribers[1].get_num_connections() > 0)
        cls.phases = {}

    @classmethod
    def frames(cls, offset=0.0):
        def tick(stamp):
            cls.tracker.publish(TipPositions(header=_header(stamp + offset),
                                             positions=STRAIGHT_TIPS, valid=[True] * 3))
        return tick

    def assertMovesOnArrival(self, phase, after):
        begin, end = self.phases[phase]
        commands = self.recorder.arrived_in(self.recorder.arrivals, (begin + after, end))
        self.assertGreater(len(commands), 0.5 * (end - begin - after) / DT,
                           "%s: %d commands" % (phase, len(commands)))
        self.assertTrue(all(c[2] > 1e-6 for c in commands), "%s: zero commands" % phase)


class StampJump(TimeCase):
    @classmethod
    def setUpClass(cls):
        cls.start(1.0 + JUMP)
        cls.phases["frames"] = cls.recorder.run(2.0, cls.frames())
        cls.phases["old stamps"] = cls.recorder.run(1.5, cls.frames(-JUMP))
        cls.phases["stamps fixed"] = cls.recorder.run(1.5, cls.frames())
        time.sleep(0.3)

    def test_estimator_restarts_and_goes_on(self):
        self.assertStatus("pose_estimator", "pose estimation", "old stamps",
                          DiagnosticStatus.WARN, "the tracker time jumped back 9.975 s")
        # Estimates of the new time line at once: nothing dropped as "not newer".
        estimates = self.recorder.arrived_in(self.recorder.estimates, self.phases["old stamps"])
        self.assertGreater(len(estimates), 0.9 * 1.5 / DT)
        # Stamped in the old time line (arrival lags the clock by up to a frame or two).
        self.assertTrue(all(0.0 <= a - JUMP - s < 0.1 for a, s, _ in estimates[1:]),
                        [(a, s) for a, s, _ in estimates[1:] if not 0.0 <= a - JUMP - s < 0.1])
        # The stamps jump forward 10 s: not a restart, the estimate goes on.
        estimates = self.recorder.arrived_in(self.recorder.estimates, self.phases["stamps fixed"])
        self.assertGreater(len(estimates), 0.9 * 1.5 / DT)
        self.assertStatus("pose_estimator", "pose estimation", "stamps fixed",
                          DiagnosticStatus.OK, "segments estimated", within=1.5)

    def test_controller_holds_on_old_estimates(self):
        begin, end = self.phases["old stamps"]
        commands = self.recorder.arrived_in(self.recorder.arrivals, (begin + 0.1, end))
        self.assertGreater(len(commands), 0.8 * 1.4 / DT)
        moving = [c for c in commands if c[2] != 0.0]
        self.assertEqual(moving, [], "commands from 10 s old estimates: %s" % moving[:3])
        # 9.995 s where the diagnostics ran one clock step (5 ms) before the next estimate came.
        self.assertStatus("avoidance_controller", "avoidance controller", "old stamps",
                          DiagnosticStatus.ERROR,
                          ("estimate stamped 10.000 s", "estimate stamped 9.995 s"))
        self.assertMovesOnArrival("stamps fixed", after=LATENCY)
        self.assertStatus("avoidance_controller", "avoidance controller", "stamps fixed",
                          DiagnosticStatus.OK, "commanding")


class Loop(TimeCase):
    @classmethod
    def setUpClass(cls):
        cls.start(1.0 + JUMP)
        cls.phases["frames"] = cls.recorder.run(2.0, cls.frames())
        cls.jump_from = cls.recorder.now
        cls.recorder.now -= JUMP
        cls.phases["looped"] = cls.recorder.run(2.0, cls.frames_with_a_late_one())
        time.sleep(0.3)

    @classmethod
    def frames_with_a_late_one(cls):
        """The new time line's frames; 0.5 s after the jump, one more frame of the old time line
        (stamped just after the last one before the jump), as a frame still in flight would be:
        neither node may answer it."""
        tick = cls.frames()
        late = {"sent": False}

        def with_late(stamp):
            tick(stamp)
            if not late["sent"] and stamp > cls.jump_from - JUMP + 0.5:
                late["sent"] = True
                cls.tracker.publish(TipPositions(header=_header(cls.jump_from + DT),
                                                 positions=STRAIGHT_TIPS, valid=[True] * 3))
        return with_late

    def test_estimator_restarts_on_the_new_time_line(self):
        # 9.950 s where the old time line's last frame arrived after the estimator's clock had
        # jumped back: that frame is ignored (from an abandoned time line).
        self.assertStatus("pose_estimator", "pose estimation", "looped", DiagnosticStatus.WARN,
                          ("the tracker time jumped back 9.975 s",
                           "the tracker time jumped back 9.950 s"))
        begin, end = self.phases["looped"]
        estimates = self.recorder.arrived_in(self.recorder.estimates, (begin, end))
        self.assertGreater(len(estimates), 0.9 * 2.0 / DT)
        self.assertLess(estimates[0][0], begin + 0.1, "no estimate within 0.1 s of the jump")
        self.assertTrue(all(begin < s <= end + 1e-6 for _, s, _ in estimates))
        self.assertStatus("pose_estimator", "pose estimation", "looped", DiagnosticStatus.OK,
                          "segments estimated", within=2.0)

    def test_controller_forgets_the_old_time_line(self):
        begin, end = self.phases["looped"]
        commands = self.recorder.arrived_in(self.recorder.arrivals, (begin, end))
        # The answer to the last frame before the jump may be on its way when the clock jumps (it
        # left the controller before the controller's clock moved): arriving within a frame
        # period, stamped no later than that frame, it is in flight, not an answer after the jump.
        in_flight = [c for c in commands
                     if c[0] <= begin + DT and c[1] <= self.jump_from + 1e-6]
        old = [c for c in commands if c[1] > end + 1e-6 and c not in in_flight]
        self.assertEqual(old, [], "commands stamped in the old time line: %s" % old[:3])
        self.assertMovesOnArrival("looped", after=LATENCY)
        self.assertStatus("avoidance_controller", "avoidance controller", "looped",
                          DiagnosticStatus.OK, "commanding")


class ClockLag(TimeCase):
    @classmethod
    def setUpClass(cls):
        cls.start(1.0)
        cls.phases["lagging clock"] = cls.recorder.run(3.0, cls.frames(LAG))
        cls.phases["wall-clock stamps"] = cls.recorder.run(1.0, cls.wall_clock_frames())
        time.sleep(0.3)

    @classmethod
    def wall_clock_frames(cls):
        def tick(_):
            cls.tracker.publish(TipPositions(header=_header(time.time()),
                                             positions=STRAIGHT_TIPS, valid=[True] * 3))
        return tick

    def test_estimator_answers_frames_ahead_of_its_clock(self):
        estimates = self.recorder.arrived_in(self.recorder.estimates, self.phases["lagging clock"])
        self.assertGreater(len(estimates), 0.9 * 3.0 / DT)
        # Stamped with their frames, LAG ahead of the clock (arrival lags it by a frame or two).
        late = [(a, s) for a, s, _ in estimates if not -0.1 < s - LAG - a <= 1e-6]
        self.assertEqual(late, [], "estimates not stamped LAG ahead of their arrival")
        self.assertStatus("pose_estimator", "pose estimation", "lagging clock",
                          DiagnosticStatus.OK, "segments estimated", within=3.0)

    def test_controller_commands_on_them(self):
        self.assertMovesOnArrival("lagging clock", after=1.0)

    def test_wall_clock_stamps_are_not_answered(self):
        begin, end = self.phases["wall-clock stamps"]
        far = [e for e in self.recorder.estimates if e[1] > end + 100.0]
        self.assertEqual(far, [], "estimates stamped with the wall clock: %s" % far[:3])
        commands = [c for c in self.recorder.arrivals if c[1] > end + 100.0]
        self.assertEqual(commands, [], "commands stamped with the wall clock: %s" % commands[:3])


if __name__ == "__main__":
    rospy.init_node("time_faults_test")
    case = rospy.get_param("~case")
    rostest.rosrun(PKG, "time_faults_" + case, {"stamp_jump": StampJump, "loop": Loop,
                                                  "clock_lag": ClockLag}[case],
                   sys.argv)
