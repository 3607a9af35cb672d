"""What a test needs beyond the package's build dependencies, and how a test that lacks it reports
its cases as skipped, with the reason, instead of failing.

rosunit's XML runner has no skip support, so the JUnit file is written here: one <testcase> with
a <skipped message=...> per test method, in the file the runner asked for with
--gtest_output=xml:PATH (rostest passes it to a <test> node; CMakeLists.txt to multimachine.py).
rostest reads that file as a run without errors or failures, catkin_test_results counts the
cases as skipped (the testsuite's `skipped` attribute) and scripts/count_results.py as skipped
(the <skipped> element).

The rviz tests' tools are listed here only (RVIZ_TOOLS, RVIZ_TESTS): rviz_live.py runs them
itself, rviz_screenshot.py through scripts/screenshots.sh (which checks its own list again).
Some have no rosdep key (x11-apps, x11-utils), so a catkin user's machine may well lack them.
"""
import importlib.util
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

# Executable or Python module -> the Debian package that provides it (scripts/common.sh installs
# them all).
RVIZ_TOOLS = {"Xvfb": "xvfb", "rviz": "rviz", "xwd": "x11-apps", "convert": "imagemagick",
              "montage": "imagemagick", "xdotool": "xdotool", "xwininfo": "x11-utils",
              "roscore": "python3-roslaunch", "rosbag": "python3-rosbag", "PIL": "python3-pil"}
PYTHON_MODULES = {"PIL"}
# What each rviz test uses: rviz_screenshot.py the tools of scripts/screenshots.sh.
RVIZ_TESTS = {"rviz_live": ["Xvfb", "rviz", "xdotool", "xwd", "xwininfo", "convert", "PIL"],
              "rviz_screenshot": ["Xvfb", "rviz", "xwd", "convert", "montage", "roscore", "rosbag",
                                  "PIL"]}
XVFB_START = 15.0  # [s] at most for Xvfb to accept clients (a loaded 2-core machine)


def result_path(argv, name):
    """The JUnit file asked for with --gtest_output=xml:PATH; else <temp dir>/<name>.xml."""
    for arg in argv:
        if arg.startswith("--gtest_output=xml:"):
            return arg[len("--gtest_output=xml:"):]
    return os.path.join(tempfile.gettempdir(), name + ".xml")


def skip_all(name, test_classes, reason):
    """Writes every test_* method of test_classes as skipped with reason into the result file
    (result_path of sys.argv), says so on stdout and exits 0."""
    print("%s: SKIPPED, %s" % (name, reason), flush=True)
    suite = ET.Element("testsuite", name=name, tests="0", errors="0", failures="0")
    for case in test_classes:
        for method in sorted(n for n in dir(case) if n.startswith("test_")):
            element = ET.SubElement(suite, "testcase", classname=case.__name__, name=method)
            ET.SubElement(element, "skipped", message=reason)
    suite.set("tests", str(len(suite)))
    suite.set("skipped", str(len(suite)))
    path = result_path(sys.argv, name)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    ET.ElementTree(suite).write(path, encoding="utf-8", xml_declaration=True)
    sys.exit(0)


def missing_tools(tools):
    """The tools (executables on PATH, Python modules) that are not there, with their package."""
    missing = []
    for tool in tools:
        found = (importlib.util.find_spec(tool) is not None if tool in PYTHON_MODULES
                 else shutil.which(tool) is not None)
        if not found:
            missing.append("%s (Debian package %s)" % (tool, RVIZ_TOOLS[tool]))
    return missing


def xvfb_problem():
    """None if Xvfb starts a display server here, else why not (its last output lines)."""
    read, write = os.pipe()
    with tempfile.TemporaryFile(mode="w+") as log:
        try:
            xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0",
                                     "640x480x24", "-nolisten", "tcp"], stdout=log,
                                    stderr=subprocess.STDOUT, pass_fds=(write,))
        except OSError as e:
            return "Xvfb does not run: %s" % e
        finally:
            os.close(write)
        # Xvfb writes its display number once it accepts clients; end of file if it exits first.
        display = b""
        deadline = time.time() + XVFB_START
        try:
            while not display.endswith(b"\n") and time.time() < deadline:
                if select.select([read], [], [], deadline - time.time())[0]:
                    chunk = os.read(read, 64)
                    if not chunk:
                        break
                    display += chunk
        finally:
            os.close(read)
            xvfb.terminate()
            try:
                xvfb.wait(timeout=5)
            except subprocess.TimeoutExpired:
                xvfb.kill()
                xvfb.wait()
        if display.strip():
            return None
        log.seek(0)
        lines = [line.strip() for line in log.read().splitlines() if line.strip()]
        return ("Xvfb did not start a display server within %g s: %s"
                % (XVFB_START, " | ".join(lines[-3:]) or "no output"))


def skip_unless_rviz_tools(name, test_classes):
    """Skips every case of test_classes (see skip_all) when a tool of RVIZ_TESTS[name] is missing
    or Xvfb cannot start a display server; returns otherwise."""
    missing = missing_tools(RVIZ_TESTS[name])
    if missing:
        skip_all(name, test_classes, "not found: %s; scripts/common.sh installs them"
                 % ", ".join(missing))
    problem = xvfb_problem()
    if problem:
        skip_all(name, test_classes, problem)
