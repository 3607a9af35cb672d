#!/usr/bin/python3
"""rostest node: every node started with a wrong parameter exits non-zero, and its one fatal
error names the parameter (and, for a range error, its value and the allowed range)."""
import subprocess
import sys
import unittest

import rospy
import rostest
from catkin.find_in_workspaces import find_in_workspaces

PKG = "continuum_navigation"
TENDONS = [{"joint": "j%d" % i} for i in range(9)]  # a valid actuator bridge's
SENSORS = [{"source": "s%d" % i, "segment": i + 1} for i in range(3)]  # a valid bridge's


# (executable, parameters, texts the fatal line must contain), by test name.
CASES = {
    "plant_segment_length_out_of_range": (
        "plant_simulator", {"manipulator/segment_length": -0.1},
        ["manipulator/segment_length", "-0.1", "(0, inf)"]),
    "plant_initial_state_wrong_size": (
        "plant_simulator", {"scenario/initial_state": [0.0, 0.0]},
        ["scenario/initial_state", "2 entries", "expected 9"]),
    "plant_clock_without_sim_time": (
        "plant_simulator", {"publish_clock": True}, ["publish_clock", "use_sim_time"]),
    "plant_recording_as_fast_as_possible": (
        "plant_simulator", {"publish_clock": True, "recording": True, "speed": 0.0},
        ["speed", "= 0", "recording", "speed:=4"]),
    "plant_encoder_subscribers_without_encoders": (
        "plant_simulator", {"wait_for_encoder_subscribers": 1},
        ["wait_for_encoder_subscribers", "= 1", "publish_measured_state = true"]),
    "plant_unknown_model": (
        "plant_simulator", {"plant/model": "rigid"}, ["plant.model", "rigid", "cosserat"]),
    "estimator_negative_measurement_noise": (
        "pose_estimator", {"estimator/measurement_noise": -1.0},
        ["estimator/measurement_noise", "-1"]),
    "estimator_unknown_activation": (
        "pose_estimator", {"estimator/activation": "sometimes"},
        ["estimator/activation", "sometimes"]),
    "controller_wrong_type": (
        "avoidance_controller", {"avoidance/rho0": "far"}, ["avoidance/rho0", "string"]),
    "controller_number_as_string": (
        "avoidance_controller", {"avoidance/eta": "3e-7"},
        ["avoidance/eta", "'3e-7'", "string", "write 3.0e-7 and 2.0e+4"]),
    "controller_rho0_out_of_range": (
        "avoidance_controller", {"avoidance/rho0": 0.0}, ["avoidance/rho0", "= 0 "]),
    "controller_unknown_combination": (
        "avoidance_controller", {"avoidance/combination": "bogus"},
        ["avoidance/combination", "bogus", "paper_sum, priority"]),
    "controller_unknown_mode": (
        "avoidance_controller", {"mode": "dance"}, ["mode", "'dance'", "avoidance, zero"]),
    "controller_target_wrong_size": (
        "avoidance_controller", {"target": [0.1, 0.2]}, ["target", "2 entries", "expected 3"]),
    "controller_reads_no_scenario": (
        "avoidance_controller", {"scenario/mode": "avoidance"},
        ["unknown parameter", "scenario/mode"]),
    "plant_unknown_scenario_key": (
        "plant_simulator", {"scenario": {"durration": 3.0}},
        ["scenario/durration", "unknown", "duration"]),
    "plant_unknown_scenario_mode": (
        "plant_simulator", {"scenario": {"mode": "dance"}},
        ["scenario/mode", "dance", "zero, circle, avoidance"]),
    # A shared quantity has one home, ~manipulator/<field>, that every node reads.
    "controller_control_period_copy": (
        "avoidance_controller", {"avoidance/dt": 0.01},
        ["avoidance/dt", "= 0.01", "control period", "manipulator/dt"]),
    "plant_tendon_limit_copy": (
        "plant_simulator", {"plant/tendon_max": 0.02},
        ["plant/tendon_max", "upper tendon limit", "manipulator/tendon_max"]),
    "estimator_control_period_out_of_range": (
        "pose_estimator", {"manipulator/dt": 0.0}, ["manipulator/dt", "= 0 ", "[1e-06, 1]"]),
    # Unknown private parameters are refused, with the closest known name.
    "controller_unknown_parameter": (
        "avoidance_controller", {"avoidance/etaa": 1e-7},
        ["unknown parameter", "avoidance/etaa", "did you mean", "avoidance/eta?"]),
    "plant_unknown_parameter": (
        "plant_simulator", {"tracker/noise_stdev": 0.005},
        ["unknown parameter", "tracker/noise_stdev", "tracker/noise_stddev?"]),
    "estimator_unknown_parameter": (
        "pose_estimator", {"frame_prefx": "estimated"},
        ["unknown parameter", "frame_prefx", "frame_prefix?"]),
    "controller_queue_size_out_of_range": (
        "avoidance_controller", {"queue_size": 0}, ["queue_size", "= 0 ", "[1, 100000]"]),
    # The watchdogs' timeouts and the obstacle fault behaviour.
    "controller_estimate_timeout_out_of_range": (
        "avoidance_controller", {"estimate_timeout": 0.0},
        ["estimate_timeout", "= 0 ", "(0, inf)"]),
    "controller_obstacle_timeout_out_of_range": (
        "avoidance_controller", {"obstacle_timeout": -1.0},
        ["obstacle_timeout", "= -1 ", "[0, inf)"]),
    "controller_actuator_timeout_out_of_range": (
        "avoidance_controller", {"actuator_timeout": 0.0},
        ["actuator_timeout", "= 0 ", "(0, inf)"]),
    "controller_unknown_tendon_limits": (
        "avoidance_controller", {"avoidance/tendon_limits": "encoders"},
        ["avoidance.tendon_limits", "'encoders'", "estimate, actuators"]),
    "plant_unknown_mount": (
        "plant_simulator", {"plant/model": "cosserat", "cosserat/mount": "sideways"},
        ["cosserat.mount", "'sideways'", "upright, horizontal or hanging"]),
    "controller_unknown_obstacle_fault": (
        "avoidance_controller", {"obstacle_fault": "panic"},
        ["obstacle_fault", "'panic'", "hold, warn"]),
    "estimator_tracker_timeout_out_of_range": (
        "pose_estimator", {"tracker_timeout": -0.1}, ["tracker_timeout", "= -0.1 ", "(0, inf)"]),
    # The hardware bridges and the calibration.
    "bridge_without_sensors": (
        "tracker_bridge", {}, ["sensors", "must be a list", "tracker_bridge_aurora.yaml"]),
    "bridge_unknown_input": (
        "tracker_bridge", {"input": "serial", "sensors": SENSORS},
        ["input", "'serial'", "'pose_array'"]),
    "bridge_unknown_units": (
        "tracker_bridge", {"units": "inch", "sensors": SENSORS}, ["units", "'inch'", "'mm'"]),
    "bridge_segment_out_of_range": (
        "tracker_bridge", {"sensors": [{"source": "s", "segment": 4}]},
        ["sensors[0]/segment", "= 4 ", "[1, 3]"]),
    "bridge_two_sensors_on_a_segment": (
        "tracker_bridge", {"sensors": SENSORS + [{"source": "s3", "segment": 2}]},
        ["sensors[3]/segment", "another sensor"]),
    "bridge_index_as_tf_frame": (
        "tracker_bridge", {"sensors": [{"source": 0, "segment": 1}]},
        ["sensors[0]/source", "tf frame"]),
    "bridge_unknown_sensor_key": (
        "tracker_bridge", {"sensors": [{"source": "s", "segment": 1, "ofset": [0, 0, 1]}]},
        ["sensors[0]/ofset", "unknown"]),
    "bridge_registration_not_a_rotation": (
        "tracker_bridge", {"sensors": SENSORS, "registration": {
            "parent_frame": "world", "translation": [0, 0, 0], "rotation": [0, 0, 0, 2]}},
        ["registration", "unit quaternion"]),
    "bridge_registration_of_another_frame": (
        "tracker_bridge", {"sensors": SENSORS, "tracker_frame": "aurora", "registration": {
            "parent_frame": "world", "child_frame": "camera", "translation": [0, 0, 0],
            "rotation": [0, 0, 0, 1]}},
        ["registration/child_frame", "'camera'", "'aurora'"]),
    "bridge_rate_out_of_range": (
        "tracker_bridge", {"sensors": SENSORS, "rate": 0.0}, ["rate", "= 0 ", "[0.1, 10000]"]),
    "actuator_bridge_tendon_count": (
        "actuator_bridge", {"tendons": TENDONS[:8]}, ["tendons", "must list the 9 tendons"]),
    "actuator_bridge_sign": (
        "actuator_bridge", {"tendons": TENDONS[:4] + [{"joint": "j4", "sign": 2}] + TENDONS[5:]},
        ["tendons[4]/sign", "= 2 ", "not 1 or -1"]),
    "actuator_bridge_pulley_radius": (
        "actuator_bridge", {"tendons": TENDONS, "pulley_radius": 0.0},
        ["tendons[0]/pulley_radius", "= 0 ", "(0, inf)"]),
    "actuator_bridge_unknown_output": (
        "actuator_bridge", {"tendons": TENDONS, "output": "serial"},
        ["output", "'serial'", "'per_joint'"]),
    "actuator_bridge_unknown_tendon_key": (
        "actuator_bridge", {"tendons": [{"joint": "j0", "radius": 0.01}] + TENDONS[1:]},
        ["tendons[0]/radius", "unknown"]),
    "controller_workspace_obstacle_moving": (
        "avoidance_controller",
        {"workspace": {"obstacles": [{"id": "a", "velocity": [0.1, 0, 0]}]}},
        ["workspace/obstacles[0]/velocity", "unknown"]),
    "calibration_bend_beyond_limits": (
        "calibrate_registration", {"bend": 0.05}, ["bend", "= 0.05 ", "[0.0001, 0.03]"]),
    "calibration_configuration_wrong_size": (
        "calibrate_registration", {"configurations": [[0.0, 0.0], [0.0, 0.0]]},
        ["configurations[0]", "9 tendon deviations"]),
    "calibration_configuration_beyond_limits": (
        "calibrate_registration", {"configurations": [[0.0] * 9, [0.1] + [0.0] * 8]},
        ["configurations[1][0]", "= 0.1 ", "tendon limits"]),
    "calibration_configurations_on_a_line": (
        "calibrate_registration", {"configurations": [[0.0] * 9, [0.01] * 9]},
        ["configurations", "on a line", "another direction"]),
    "calibration_no_frames": (
        "calibrate_registration", {"frames": 0}, ["frames", "= 0 ", "[1, 100000]"]),
}


def start_node(executable, name, parameters):
    """Starts `executable` as /<name> with the given private parameters."""
    for key, value in parameters.items():
        rospy.set_param("/%s/%s" % (name, key), value)
    # Not rosrun: it also runs `find` over the package's whole source tree on every call.
    path = find_in_workspaces(["libexec"], project=PKG, path=executable, first_match_only=True)
    if not path:
        raise RuntimeError("executable %s of %s not found" % (executable, PKG))
    return subprocess.Popen([path[0], "__name:=" + name], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT)


class BadParameterTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # All at once: a node takes about 2 s to start, fail and shut down.
        processes = {case: start_node(executable, "bad_" + case, parameters)
                     for case, (executable, parameters, _) in CASES.items()}
        cls.results = {}
        for case, process in processes.items():
            try:
                output, _ = process.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                process.kill()
                output, _ = process.communicate()
            cls.results[case] = (process.returncode, output.decode(errors="replace"))
            if rospy.has_param("/bad_" + case):
                rospy.delete_param("/bad_" + case)

    def check(self, case):
        executable, parameters, expected = CASES[case]
        status, output = self.results[case]
        self.assertNotEqual(status, 0, "%s exited 0 with %s:\n%s" % (executable, parameters, output))
        fatal = [line for line in output.splitlines() if "FATAL" in line]
        self.assertEqual(len(fatal), 1, "expected one fatal error:\n%s" % output)
        for text in ["/bad_%s/" % case] + expected:
            self.assertIn(text, fatal[0])


def add_case(case):
    setattr(BadParameterTest, "test_" + case, lambda self: self.check(case))


for _case in CASES:
    add_case(_case)


if __name__ == "__main__":
    rospy.init_node("bad_parameter_test")
    rostest.rosrun(PKG, "bad_parameter", BadParameterTest, sys.argv)
