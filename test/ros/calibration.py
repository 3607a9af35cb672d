#!/usr/bin/python3
"""rostest node: calibrate_registration, driving the simulated arm through the stand-in driver
and the tracker bridge, writes a registration that is the stand-in's `~world_from_tracker`
within 0.5 deg, that puts a reading anywhere in the workspace within 2 mm of where it should,
and whose residual matches the tracker's noise (test_registration: N = 3, 95 % of 1000 seeds
within 0.35 deg and 1.5 mm)."""
import math
import os
import sys
import time
import unittest

import rospy
import rostest
import yaml

PKG = "continuum_navigation"
TIMEOUT = 90.0  # wall time for the calibration [s]


def rotate(q, v):
    """v rotated by the unit quaternion q = [x, y, z, w]."""
    x, y, z, w = q
    matrix = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
              [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
              [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    return [sum(matrix[r][c] * v[c] for c in range(3)) for r in range(3)]


# Readings at the base, the straight tip and a bent tip: where an error of the registration shows.
WORKSPACE_POINTS = ([0.0, 0.0, 0.0], [0.0, 0.0, 0.36], [0.1, 0.05, 0.3])


def registration_errors(registration, truth):
    """How far a registration {translation, rotation} is from the truth world <- tracker: the
    angle of the rotation between them [deg], and where readings at WORKSPACE_POINTS, taken in
    the tracker's frame, land in the base frame [(point, error [m])]."""
    norm = math.sqrt(sum(c * c for c in truth["rotation"]))
    q = [c / norm for c in truth["rotation"]]
    dot = abs(sum(a * b for a, b in zip(registration["rotation"], q)))
    angle = math.degrees(2.0 * math.acos(min(1.0, dot)))
    inverse = [-q[0], -q[1], -q[2], q[3]]
    errors = []
    for point in WORKSPACE_POINTS:
        reading = rotate(inverse, [p - t for p, t in zip(point, truth["translation"])])
        moved = [a + b for a, b in zip(rotate(registration["rotation"], reading),
                                       registration["translation"])]
        errors.append((point, math.sqrt(sum((a - b) ** 2 for a, b in zip(moved, point)))))
    return angle, errors


class CalibrationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.output = rospy.get_param("~output")
        cls.truth = rospy.get_param("~world_from_tracker")
        if os.path.exists(cls.output):
            os.remove(cls.output)  # a stale one; the calibration takes seconds to write its own
        deadline = time.time() + TIMEOUT
        while not os.path.exists(cls.output) and time.time() < deadline:
            time.sleep(0.2)
        time.sleep(0.2)  # the file is written in one go; let it close

    @classmethod
    def tearDownClass(cls):
        if os.path.exists(cls.output):
            os.remove(cls.output)

    def registration(self):
        self.assertTrue(os.path.exists(self.output), "no registration written in %g s" % TIMEOUT)
        with open(self.output) as f:
            return yaml.safe_load(f)["registration"]

    def test_recovers_the_transform(self):
        r = self.registration()
        self.assertEqual(r["parent_frame"], "world")
        self.assertEqual(r["child_frame"], "aurora")
        angle, errors = registration_errors(r, self.truth)
        self.assertLess(angle, 0.5, "rotation %.3f deg off" % angle)
        for point, error in errors:
            self.assertLess(error, 2e-3, "a reading at %s lands %.2f mm off" % (point,
                                                                              1e3 * error))

    def test_residual_matches_the_noise(self):
        # sigma 5 mm per reading, 40 readings averaged: 0.79 mm per axis and point; the rms of
        # 3-D residuals of 12 points is sigma sqrt(3 - 6 / 12) = 1.25 mm.
        r = self.registration()
        self.assertGreater(r["rms_residual"], 0.5e-3)
        self.assertLess(r["rms_residual"], 2.5e-3)


if __name__ == "__main__":
    rospy.init_node("calibration_test")
    rostest.rosrun(PKG, "calibration", CalibrationTest, sys.argv)
