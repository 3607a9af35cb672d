#!/usr/bin/python3
"""The libraries keep to their rooms, and the core is usable on its own.

- test_core_alone: installs the built workspace into a temporary prefix (what `catkin_make
  install` puts there), then configures, builds and runs test/downstream/ (a plain CMake project
  that finds `continuum_navigation_core` and runs one multi-stage EKF step) with no ROS in its
  environment, and checks that the executable links neither roscpp nor yaml-cpp.
- test_include_rules: the core (src/core, include/continuum_navigation/*.hpp) includes only
  core headers, Eigen, FCL and the standard library; the simulation library never includes ROS.

Usage: check_downstream.py <catkin build dir> [--gtest_output=xml:<file>]
"""
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

PKG = "continuum_navigation"
REPO = pathlib.Path(__file__).resolve().parents[2]
INCLUDE = REPO / "include" / PKG
INCLUDE_LINE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.M)


def run(command, **kwargs):
    result = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            universal_newlines=True, **kwargs)
    return result.returncode, result.stdout


def includes(paths):
    for path in paths:
        for header in INCLUDE_LINE.findall(path.read_text()):
            yield path.relative_to(REPO), header


class Rooms(unittest.TestCase):
    build_dir = None

    def test_core_alone(self):
        work = pathlib.Path(tempfile.mkdtemp(prefix="cn_downstream_"))
        try:
            prefix, build = work / "install", work / "build"
            status, out = run(["cmake", "--install", self.build_dir, "--prefix", str(prefix)])
            self.assertEqual(status, 0, "install failed:\n" + out[-3000:])
            # No ROS: a bare environment, the install prefix the only extra search path.
            env = {"PATH": "/usr/bin:/bin", "HOME": str(work)}
            status, out = run(["cmake", "-S", str(REPO / "test" / "downstream"), "-B", str(build),
                               "-DCMAKE_PREFIX_PATH=" + str(prefix)], env=env)
            self.assertEqual(status, 0, "configure failed:\n" + out[-3000:])
            status, out = run(["cmake", "--build", str(build)], env=env)
            self.assertEqual(status, 0, "build failed:\n" + out[-3000:])
            binary = build / "one_ekf_step"
            status, out = run([str(binary)], env=env)
            self.assertEqual(status, 0, "one EKF step failed: " + out)
            status, linked = run(["ldd", str(binary)], env=env)
            self.assertEqual(status, 0, linked)
            self.assertIn("libcontinuum_navigation_core", linked)
            for forbidden in ("libroscpp", "libyaml-cpp", "librosconsole"):
                self.assertNotIn(forbidden, linked, "the core alone pulls in " + forbidden)
        finally:
            shutil.rmtree(work, ignore_errors=True)

    def test_include_rules(self):
        core = [p for p in INCLUDE.glob("*.hpp")] + list((REPO / "src" / "core").glob("*.cpp"))
        core_headers = {PKG + "/" + p.name for p in INCLUDE.glob("*.hpp")}
        self.assertGreater(len(core), 10)
        bad = ["%s includes %s" % (path, header) for path, header in includes(core)
               if header.startswith(PKG + "/") and header not in core_headers
               or header.startswith(("ros/", "yaml-cpp/", "boost/"))]
        self.assertEqual(bad, [], "the core may include only core headers, Eigen, FCL and std")
        simulation = list((INCLUDE / "simulation").glob("*.hpp")) + \
            list((REPO / "src" / "simulation").glob("*.cpp"))
        self.assertGreater(len(simulation), 5)
        bad = ["%s includes %s" % (path, header) for path, header in includes(simulation)
               if header.startswith((PKG + "/ros/", "ros/", "tf2", "std_msgs/"))]
        self.assertEqual(bad, [], "the simulation library may not include ROS")


if __name__ == "__main__":
    arguments = [a for a in sys.argv[1:] if not a.startswith("--gtest_output")]
    if len(arguments) != 1:
        sys.exit(__doc__)
    Rooms.build_dir = arguments[0]
    import rosunit
    rosunit.unitrun(PKG, "downstream", Rooms)
