#!/usr/bin/python3
"""The plant simulator in lock step (it owns /clock) when its commands stop and resume.

The test node stands in for the estimator and the controller: it listens to the tracker frames
and answers some of them with a command carrying the frame's stamp. An unanswered frame is
stepped with zero after ~lockstep_timeout, checked every quarter of it: never before 3/4 of the
timeout (wall time). An answered frame is stepped at once: the next frame follows within a
fraction of that, without waiting for the timeout.
"""
import threading
import time
import unittest

import rospy
import rostest

from continuum_navigation.msg import TendonVelocity, TipPositions

PKG = "continuum_navigation"
UNANSWERED = 4  # frames left without a command first
ANSWERED = 20   # then frames answered at once


class LockstepTimeout(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("lockstep_timeout_test")
        cls.timeout = rospy.get_param("/plant_simulator/lockstep_timeout")
        cls.frames = []  # (wall receipt [s], stamp [s])
        cls.done = threading.Event()
        cls.command = rospy.Publisher("tendon_velocity", TendonVelocity, queue_size=10)
        rospy.Subscriber("tracker/tip_positions", TipPositions, cls.on_frame, queue_size=100)
        if not cls.done.wait(120.0):
            raise AssertionError("only %d tracker frames" % len(cls.frames))

    @classmethod
    def on_frame(cls, msg):
        if cls.done.is_set():
            return
        cls.frames.append((time.monotonic(), msg.header.stamp.to_sec()))
        if len(cls.frames) > UNANSWERED:
            cls.command.publish(TendonVelocity(header=msg.header,
                                               velocities=[0.0] * (3 * len(msg.valid)),
                                               gate=1.0))
        if len(cls.frames) >= UNANSWERED + ANSWERED:
            cls.done.set()

    def gaps(self, first, last):
        """Wall time [s] from frame i to frame i + 1, i in [first, last)."""
        return [self.frames[i + 1][0] - self.frames[i][0] for i in range(first, last)]

    def test_an_unanswered_frame_waits_at_least_three_quarters_of_the_timeout(self):
        # From the first frame on, no command: each step is the timeout's zero. The slack is for
        # the frames' delivery to this node, which a loaded machine may delay by tens of ms.
        for gap in self.gaps(0, UNANSWERED):
            self.assertGreaterEqual(gap, 0.75 * self.timeout - 0.05)
            self.assertLess(gap, self.timeout + 2.0)

    def test_an_answered_frame_is_stepped_at_once(self):
        gaps = self.gaps(UNANSWERED + 1, UNANSWERED + ANSWERED - 1)
        # Without waiting for a timeout: well below 3/4 of it, on most steps (a loaded machine
        # may delay a few).
        quick = [g for g in gaps if g < 0.25 * self.timeout]
        self.assertGreaterEqual(len(quick), len(gaps) - 3, "gaps %s" % gaps)

    def test_every_step_advances_the_clock_by_dt(self):
        stamps = [s for _, s in self.frames]
        steps = [round((b - a) / 0.025) for a, b in zip(stamps, stamps[1:])]
        self.assertEqual(steps, [1] * (len(stamps) - 1))


if __name__ == "__main__":
    rostest.rosrun(PKG, "lockstep_timeout", LockstepTimeout)
