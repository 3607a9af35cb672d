#!/usr/bin/python3
"""Test: the pipeline of a real arm without the arm (launch/hardware_standin.launch): the
simulator behind a stand-in Aurora driver (tf, millimetres, a rotated and offset field
generator) and a stand-in ros_control interface, the package's tracker and actuator bridges in
front of them.

Not a rostest: the two phases are two launches, as on a real arm (calibrate, then run with the
registration written), each with its own master on a free port, in lock step as fast as the
pipeline answers. Checks: the calibration writes a registration within 0.5 deg and 2 mm of the
stand-in's field generator; the middle-segment scenario (Fig. 6b) through both bridges, the
estimator on the measured tendons, meets the simulator pipeline's bounds (avoidance_middle.test,
estimation_circle.test): true clearance > 0 at every step, no collision step, true tip within
5 mm of the target at the end, every estimated tip within 3 mm of the true one over the last
second; and the same run with the estimator and the controller as nodelets (nodelet:=true).
"""
import json
import os
import socket
import subprocess
import sys
import tempfile
import unittest

import yaml
from calibration import registration_errors  # test/ros/calibration.py, beside this file

PKG = "continuum_navigation"
TRUTH = {"translation": [0.25, -0.3, 0.1], "rotation": [0.3575, -0.715, 0.1788, 0.5736]}


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def launch(arguments, timeout):
    """roslaunch hardware_standin.launch on its own master until it ends (its required nodes)."""
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port)
    log = tempfile.NamedTemporaryFile(prefix="hardware_standin_", suffix=".log", delete=False)
    process = subprocess.run(
        ["roslaunch", "-p", str(port), PKG, "hardware_standin.launch", "speed:=0",
         "output:=log"] + arguments, env=env, stdout=log, stderr=subprocess.STDOUT,
        timeout=timeout)
    return process.returncode, log.name


class HardwareStandIn(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        directory = tempfile.mkdtemp(prefix="hardware_standin_")
        cls.registration_file = os.path.join(directory, "registration.yaml")
        cls.summary_file = os.path.join(directory, "summary.json")
        cls.calibration = launch(["phase:=calibrate", "registration:=" + cls.registration_file],
                                 120)
        cls.nodelet_summary_file = os.path.join(directory, "summary_nodelet.json")
        cls.run_result = cls.nodelet_result = None
        if os.path.exists(cls.registration_file):
            cls.run_result = launch(["phase:=run", "registration:=" + cls.registration_file,
                                     "monitor:=true", "summary_file:=" + cls.summary_file], 240)
            cls.nodelet_result = launch(["phase:=run", "registration:=" + cls.registration_file,
                                         "monitor:=true", "nodelet:=true",
                                         "summary_file:=" + cls.nodelet_summary_file], 240)

    def test_1_calibration(self):
        self.assertTrue(os.path.exists(self.registration_file),
                        "no registration written; log %s" % self.calibration[1])
        with open(self.registration_file) as f:
            r = yaml.safe_load(f)["registration"]
        angle, errors = registration_errors(r, TRUTH)
        self.assertLess(angle, 0.5, "rotation %.3f deg off" % angle)
        for point, error in errors:
            self.assertLess(error, 2e-3, "a reading at %s lands %.2f mm off" % (point, 1e3 * error))

    def test_2_avoidance_through_both_bridges(self):
        self.check_run(self.run_result, self.summary_file)

    def test_3_avoidance_as_nodelets(self):
        self.check_run(self.nodelet_result, self.nodelet_summary_file)

    def check_run(self, result, summary_file):
        self.assertIsNotNone(result, "not run: no registration")
        self.assertTrue(os.path.exists(summary_file), "no summary written; log %s" % result[1])
        with open(summary_file) as f:
            s = json.load(f)
        self.assertGreaterEqual(s["scenario_time_s"], 30.0 - 1e-6, s)
        self.assertEqual(s["active_segments"], 3)
        self.assertEqual(s["non_finite_estimates"], 0)
        self.assertGreater(s["min_clearance_m"], 0.0, s)
        self.assertEqual(s["collision_steps"], 0, s)
        self.assertLess(s["target_error_final_m"], 0.005, s)
        self.assertLess(s["tip_error_max_last_second_m"], 0.003, s)


if __name__ == "__main__":
    import rosunit
    rosunit.unitrun(PKG, "hardware_standin", HardwareStandIn)
