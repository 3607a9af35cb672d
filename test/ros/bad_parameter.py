#!/usr/bin/python3
"""rostest node: every node started with a wrong parameter exits non-zero, and its one fatal
error names the parameter (and, for a range error, its value and the allowed range)."""
import subprocess
import sys
import unittest

import rospy
import rostest

PKG = "continuum_navigation"


def run_node(executable, name, parameters):
    """Starts `executable` as /<name> with the given private parameters; returns (status, output)."""
    for key, value in parameters.items():
        rospy.set_param("/%s/%s" % (name, key), value)
    try:
        done = subprocess.run(["rosrun", PKG, executable, "__name:=" + name],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=30)
    finally:
        rospy.delete_param("/" + name)
    return done.returncode, done.stdout.decode(errors="replace")


class BadParameterTest(unittest.TestCase):
    def check(self, executable, parameters, *expected):
        name = "bad_" + executable
        status, output = run_node(executable, name, parameters)
        self.assertNotEqual(status, 0, "%s exited 0 with %s:\n%s" % (executable, parameters, output))
        fatal = [line for line in output.splitlines() if "FATAL" in line]
        self.assertEqual(len(fatal), 1, "expected one fatal error:\n%s" % output)
        for text in expected:
            self.assertIn(text, fatal[0])

    def test_plant_segment_length_out_of_range(self):
        self.check("plant_simulator", {"manipulator/segment_length": -0.1},
                   "/bad_plant_simulator/manipulator/segment_length", "-0.1", "(0, inf)")

    def test_plant_initial_state_wrong_size(self):
        self.check("plant_simulator", {"scenario/initial_state": [0.0, 0.0]},
                   "/bad_plant_simulator/scenario/initial_state", "2 entries", "expected 9")

    def test_plant_clock_without_sim_time(self):
        self.check("plant_simulator", {"publish_clock": True},
                   "/bad_plant_simulator/publish_clock", "use_sim_time")

    def test_estimator_negative_measurement_noise(self):
        self.check("pose_estimator", {"estimator/measurement_noise": -1.0},
                   "/bad_pose_estimator/estimator/measurement_noise", "-1")

    def test_estimator_unknown_activation(self):
        self.check("pose_estimator", {"estimator/activation": "sometimes"},
                   "/bad_pose_estimator/estimator/activation", "sometimes")

    def test_controller_wrong_type(self):
        self.check("avoidance_controller", {"avoidance/rho0": "far"},
                   "/bad_avoidance_controller/avoidance/rho0", "string")

    def test_controller_rho0_out_of_range(self):
        self.check("avoidance_controller", {"avoidance/rho0": 0.0},
                   "/bad_avoidance_controller/avoidance/rho0", "0")

    def test_controller_unknown_mode(self):
        self.check("avoidance_controller", {"scenario/mode": "dance"},
                   "/bad_avoidance_controller/scenario/mode", "dance", "zero, circle, avoidance")


if __name__ == "__main__":
    rospy.init_node("bad_parameter_test")
    rostest.rosrun(PKG, "bad_parameter", BadParameterTest, sys.argv)
