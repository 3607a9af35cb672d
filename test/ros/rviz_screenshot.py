#!/usr/bin/python3
"""rostest node: a screenshot of rviz under Xvfb on a replayed bag shows the manipulator.

Records ~duration seconds of the middle-segment avoidance scenario, then runs
scripts/screenshots.sh on the bag (own Xvfb, roscore and rviz with rviz/continuum_navigation.rviz)
for one frame before playback (--before) and one at the end of the bag. The body colours of
src/ros/markers.cpp (see-through red true body, blue estimated core, as rviz blends them over
the light background) must cover a body-sized area in the replayed frame and be absent before playback.

Without one of the tools screenshots.sh and this file use (prerequisites.RVIZ_TESTS: Xvfb, rviz,
xwd, ImageMagick, roscore, rosbag, python3-pil), or when Xvfb cannot start a display server,
every case is reported as skipped, naming what is missing.
"""
import os
import shutil
import subprocess
import tempfile
import unittest

import numpy
import prerequisites
import rospy
import rostest
from scenario_bag import record_scenario

PKG = "continuum_navigation"
HERE = os.path.dirname(os.path.abspath(__file__))
SCREENSHOTS = os.path.join(HERE, "..", "..", "scripts", "screenshots.sh")
BACKGROUND = numpy.array([235.0, 235.0, 235.0])  # rviz/continuum_navigation.rviz
# Marker RGBA of src/ros/markers.cpp (colors::trueBody, colors::estimatedBody).
TRUE_BODY = (0.85, 0.12, 0.10, 0.45)
ESTIMATED_BODY = (0.10, 0.35, 0.95, 1.0)
TOLERANCE = 45.0  # [0-255] RGB distance from the blended colour (shading, antialiasing)
MIN_PIXELS = 400  # a 0.36 m arm, 3 cm thick, seen from 0.6 m on 1280x800 covers several thousand


def over(rgba, below):
    """The colour rviz shows for a marker of this RGBA over the colour below (0-255 RGB)."""
    return rgba[3] * 255.0 * numpy.array(rgba[:3]) + (1.0 - rgba[3]) * below


# The see-through true body over the background, and the estimated body (its core) alone or
# seen through the true body.
TRUE_COLOURS = [over(TRUE_BODY, BACKGROUND)]
ESTIMATED_COLOURS = [over(ESTIMATED_BODY, BACKGROUND),
                     over(TRUE_BODY, over(ESTIMATED_BODY, BACKGROUND))]


def pixels_near(image, colours):
    """Number of pixels within TOLERANCE of any of the colours."""
    pixels = image.astype(float)
    near = numpy.zeros(image.shape[:2], dtype=bool)
    for colour in colours:
        near |= numpy.linalg.norm(pixels - colour, axis=2) < TOLERANCE
    return int(numpy.count_nonzero(near))


class RvizScreenshotTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        from PIL import Image  # python3-pil: checked by prerequisites before any case runs
        rospy.init_node("rviz_screenshot_test")
        cls.directory = tempfile.mkdtemp(prefix="rviz_screenshot_")
        bag = os.path.join(cls.directory, "run.bag")
        duration = rospy.get_param("~duration", 2.0)
        record_scenario(bag, duration)
        subprocess.check_call(
            [SCREENSHOTS, "--bag", bag, "--out", cls.directory, "--name", "shot", "--before",
             "--times", "%g" % duration], stdout=subprocess.DEVNULL, timeout=70)
        cls.before = numpy.asarray(Image.open(os.path.join(cls.directory, "shot_before.png"))
                                   .convert("RGB"))
        cls.after = numpy.asarray(Image.open(os.path.join(cls.directory, "shot_t%g.png" % duration))
                                  .convert("RGB"))
        cls.counts = {name: (pixels_near(cls.before, colours), pixels_near(cls.after, colours))
                      for name, colours in [("true body", TRUE_COLOURS),
                                            ("estimated body", ESTIMATED_COLOURS)]}
        print("body-colour pixels (before, after playback): %s" % cls.counts)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_screen_size(self):
        self.assertEqual(self.after.shape[:2], (800, 1280))

    def test_manipulator_shown_after_playback(self):
        for name, (_, after) in self.counts.items():
            self.assertGreater(after, MIN_PIXELS, "%s: only %d pixels of its colour" % (name, after))

    def test_nothing_before_playback(self):
        for name, (before, _) in self.counts.items():
            self.assertLess(before, MIN_PIXELS / 10, "%s colour already on screen: %d pixels"
                            % (name, before))


if __name__ == "__main__":
    prerequisites.skip_unless_rviz_tools("rviz_screenshot", [RvizScreenshotTest])
    rostest.rosrun(PKG, "rviz_screenshot", RvizScreenshotTest)
