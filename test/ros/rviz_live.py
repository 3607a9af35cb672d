#!/usr/bin/python3
"""rostest node: the target is set through a live rviz window, by real (synthetic) X input.

Starts its own Xvfb and rviz with the package's config (rviz/continuum_navigation.rviz, as the
launch files open it) next to the avoidance controller of rviz_live.test, feeds the controller a
fixed straight-arm estimate (so the scene does not move) and a static world frame, and drives rviz
with xdotool:

* Publish Point: pointer on the blue estimated body, key 'c' (the tool's shortcut in rviz 1.14;
  'p' is the Initial Pose tool's), left click. rviz must publish a geometry_msgs/PointStamped on
  /target at the picked body point, the controller must adopt it (active_target), move its
  interactive marker there and change its command.
* Interactive marker: Interact tool (key 'i'), press on the green target sphere (MOVE_3D control)
  and drag it by (DRAG_DX, DRAG_DY) pixels. rviz must send MOUSE_DOWN / POSE_UPDATE / MOUSE_UP
  feedback on avoidance_controller/target_marker/feedback, and the controller's active target must
  move by the drag: for MOVE_3D rviz moves the marker in the plane through it parallel to the
  image plane, so the expected shift is (dx right - dy up) * depth / focal length [px].

Screen positions come from projecting world points with the config's orbit camera (focal point,
distance, yaw, pitch, vertical field of view) onto the 3D view, whose place on the screen is that
of Ogre's render window (the one unnamed X window inside rviz, from xwininfo). Before each click
the test waits until a screenshot shows the expected colour (blue body, green target) at the
projected pixel, so it never clicks before rviz has drawn, and a wrong projection fails there with
a clear message. Without one of its tools (prerequisites.RVIZ_TESTS: Xvfb, rviz, xdotool, xwd,
xwininfo, ImageMagick, python3-pil), or when Xvfb cannot start a display server, every case is
reported as skipped, naming what is missing; a failure after that is a failure.
"""
import io
import os
import re
import shutil
import subprocess
import tempfile
import threading
import time
import unittest

import numpy
import prerequisites
import rospy
import rostest
import tf2_ros
import yaml
from continuum_navigation.msg import TendonState, TendonVelocity
from geometry_msgs.msg import PointStamped, TransformStamped
from visualization_msgs.msg import InteractiveMarkerFeedback, InteractiveMarkerUpdate

PKG = "continuum_navigation"
HERE = os.path.dirname(os.path.abspath(__file__))
CONFIG = os.path.join(HERE, "..", "..", "rviz", "continuum_navigation.rviz")
SCREEN = (1280, 800)  # the config's window size
SEGMENT_LENGTH = 0.12  # config/manipulator.yaml
START_TARGET = (0.06, 0.03, 0.31)  # ~target of rviz_live.test, away from the arm [m]
CLICK_POINT = (0.0, 0.0, 0.18)  # on the straight backbone, between two PSPs [m]
BODY_RADIUS = 0.0075  # drawn radius of the estimated body: half avoidance/body_radius [m]
DRAG_DX, DRAG_DY = 60, -40  # [px], right and up
GRAB_OFFSET = -3  # [px] press above the sphere's centre: below it the -y arrow's head is near
WAIT = 20.0  # [s] generous bound of every wait on a condition (loaded 2-core machine)


def wait_for(condition, timeout=WAIT, period=0.05):
    """Polls condition() until it is truthy or timeout [s]; returns its last value."""
    deadline = time.time() + timeout
    value = condition()
    while not value and time.time() < deadline and not rospy.is_shutdown():
        time.sleep(period)
        value = condition()
    return value


class OrbitCamera:
    """rviz/Orbit view of the config: the camera sits at focal + distance * (cos yaw cos pitch,
    sin yaw cos pitch, sin pitch), looks at the focal point with z up; fov is vertical."""

    def __init__(self, view, width, height, left, top):
        focal = view["Focal Point"]
        self.focal = numpy.array([focal["X"], focal["Y"], focal["Z"]], dtype=float)
        yaw, pitch, distance = view["Yaw"], view["Pitch"], view["Distance"]
        self.eye = self.focal + distance * numpy.array(
            [numpy.cos(yaw) * numpy.cos(pitch), numpy.sin(yaw) * numpy.cos(pitch),
             numpy.sin(pitch)])
        self.forward = (self.focal - self.eye) / numpy.linalg.norm(self.focal - self.eye)
        self.right = numpy.cross(self.forward, [0.0, 0.0, 1.0])
        self.right /= numpy.linalg.norm(self.right)
        self.up = numpy.cross(self.right, self.forward)
        self.focal_px = 0.5 * height / numpy.tan(0.5 * view["Field of View"])
        self.centre = numpy.array([left + 0.5 * width, top + 0.5 * height])

    def depth(self, point):
        return float((numpy.asarray(point) - self.eye) @ self.forward)

    def project(self, point):
        """Screen pixel (x right, y down) of a world point [m]."""
        d = numpy.asarray(point, dtype=float) - self.eye
        z = d @ self.forward
        return self.centre + self.focal_px / z * numpy.array([d @ self.right, -(d @ self.up)])

    def distance_to_ray(self, point, pixel):
        """Distance [m] of a world point from the line of sight through a screen pixel."""
        x, y = (numpy.asarray(pixel, dtype=float) - self.centre) / self.focal_px
        direction = self.forward + x * self.right - y * self.up
        direction /= numpy.linalg.norm(direction)
        d = numpy.asarray(point, dtype=float) - self.eye
        return float(numpy.linalg.norm(d - (d @ direction) * direction))

    def drag_shift(self, point, dx, dy):
        """World shift [m] of a MOVE_3D marker at point dragged by (dx, dy) pixels (y down)."""
        return self.depth(point) / self.focal_px * (dx * self.right - dy * self.up)


def render_window():
    """(width, height, left, top) of rviz's 3D view: Ogre's render window is the only unnamed
    window with a size inside rviz's top-level window (the root's own helpers are 1x1)."""
    tree = subprocess.run(["xwininfo", "-root", "-tree"], capture_output=True, text=True,
                          check=True).stdout
    best = None
    for m in re.finditer(r"\(has no name\): \(\)\s+(\d+)x(\d+)[+-]\d+[+-]\d+\s+\+(-?\d+)\+(-?\d+)",
                         tree):
        geometry = tuple(int(v) for v in m.groups())
        if best is None or geometry[0] * geometry[1] > best[0] * best[1]:
            best = geometry
    return best


def screenshot():
    from PIL import Image  # python3-pil: checked by prerequisites before any case runs
    png = subprocess.run("xwd -root -silent | convert xwd:- png:-", shell=True, check=True,
                         capture_output=True).stdout
    return numpy.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def blue(p):  # the estimated body, colors::estimatedBody (0.10, 0.35, 0.95), shaded
    return (p[..., 2] > p[..., 0] + 100) & (p[..., 2] > p[..., 1] + 60)


def green(p):  # the target, colors::target (0.1, 0.8, 0.1), shaded
    return (p[..., 1] > p[..., 0] + 80) & (p[..., 1] > p[..., 2] + 80)


def colour_near(image, pixel, predicate, radius=4):
    """Pixels within radius of pixel (x, y) that satisfy predicate."""
    x, y = int(round(pixel[0])), int(round(pixel[1]))
    patch = image[max(0, y - radius):y + radius + 1, max(0, x - radius):x + radius + 1]
    return int(numpy.count_nonzero(predicate(patch)))


def xdotool(*args):
    subprocess.run(["xdotool"] + [str(a) for a in args], check=True)


def close(a, b, tolerance):
    return numpy.linalg.norm(numpy.subtract(a, b, dtype=float)) <= tolerance


def xyz(point):
    return numpy.array([point.x, point.y, point.z])


class RvizLiveTest(unittest.TestCase):
    setup_error = None

    @classmethod
    def setUpClass(cls):
        rospy.init_node("rviz_live_test")
        cls.processes = []
        cls.directory = tempfile.mkdtemp(prefix="rviz_live_")
        cls.lock = threading.Lock()
        cls.rviz_targets, cls.feedback, cls.marker_poses = [], [], []
        cls.active_target = None
        cls.command = None  # (receive time, velocities)
        try:
            cls.start()
        except Exception as e:  # reported by every test case: a failure (tools checked before)
            cls.setup_error = "%s: %s" % (type(e).__name__, e)

    @classmethod
    def start(cls):
        rospy.Subscriber("target", PointStamped, cls.on_target, queue_size=10)
        rospy.Subscriber("avoidance_controller/active_target", PointStamped, cls.on_active,
                         queue_size=10)
        rospy.Subscriber("tendon_velocity", TendonVelocity, cls.on_command, queue_size=10)
        rospy.Subscriber("avoidance_controller/target_marker/feedback", InteractiveMarkerFeedback,
                         cls.on_feedback, queue_size=100)
        rospy.Subscriber("avoidance_controller/target_marker/update", InteractiveMarkerUpdate,
                         cls.on_update, queue_size=100)
        cls.target_publisher = rospy.Publisher("target", PointStamped, queue_size=10)
        # rviz needs the fixed frame 'world' to exist (the plant simulator's tf in the scenarios).
        cls.tf = tf2_ros.StaticTransformBroadcaster()
        frame = TransformStamped()
        frame.header.stamp = rospy.Time.now()
        frame.header.frame_id = "world"
        frame.child_frame_id = "rviz_live_test"
        frame.transform.rotation.w = 1.0
        cls.tf.sendTransform(frame)
        # A converged estimate of the straight arm (epsilon 0: the gate of Eq. 15 is open), so the
        # scene stands still and the controller commands toward whatever target it holds.
        cls.estimate_publisher = rospy.Publisher("estimated_state", TendonState, queue_size=10)
        cls.estimate_timer = rospy.Timer(rospy.Duration(0.05), cls.publish_estimate)

        read, write = os.pipe()
        cls.spawn(["Xvfb", "-displayfd", str(write), "-screen", "0", "%dx%dx24" % SCREEN,
                   "-nolisten", "tcp"], "xvfb.log", pass_fds=(write,))
        os.close(write)
        with os.fdopen(read) as pipe:  # Xvfb writes its display number once it accepts clients
            display = pipe.readline().strip()
        if not display:
            raise RuntimeError("Xvfb did not start: %s" % cls.log("xvfb.log"))
        os.environ["DISPLAY"] = ":" + display  # for xdotool, xwd, xwininfo and rviz
        os.environ["LIBGL_ALWAYS_SOFTWARE"] = "1"
        cls.rviz = cls.spawn(["rviz", "-d", CONFIG], "rviz.log")

        # rviz is up when it listens to the controller's markers and interactive marker server,
        # its 3D view has a size, and it has drawn the arm and the target.
        if not wait_for(lambda: cls.subscribed_by_rviz("/avoidance_controller/target_marker/update")
                        and cls.subscribed_by_rviz("/avoidance_controller/markers"), timeout=40):
            raise RuntimeError("rviz did not subscribe to the controller's topics: %s"
                               % cls.log("rviz.log"))
        config = yaml.safe_load(open(CONFIG))
        view = config["Visualization Manager"]["Views"]["Current"]
        if view["Class"] != "rviz/Orbit":
            raise RuntimeError("the projection assumes an rviz/Orbit view, not %s" % view["Class"])
        cls.view = view

    @classmethod
    def spawn(cls, command, log, **kwargs):
        process = subprocess.Popen(command, stdout=open(os.path.join(cls.directory, log), "w"),
                                   stderr=subprocess.STDOUT, **kwargs)
        cls.processes.append(process)
        return process

    @classmethod
    def log(cls, name):
        with open(os.path.join(cls.directory, name)) as f:
            return "".join(f.readlines()[-20:])

    @classmethod
    def subscribed_by_rviz(cls, topic):
        if cls.rviz.poll() is not None:
            raise RuntimeError("rviz exited with %d: %s"
                               % (cls.rviz.returncode, cls.log("rviz.log")))
        _, subscribers, _ = rospy.get_master().getSystemState()[2]
        return any(name == topic and any(n.startswith("/rviz") for n in nodes)
                   for name, nodes in subscribers)

    @classmethod
    def tearDownClass(cls):
        for process in reversed(cls.processes):
            process.terminate()
        for process in reversed(cls.processes):
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        shutil.rmtree(cls.directory, ignore_errors=True)

    # --- callbacks
    @classmethod
    def publish_estimate(cls, _):
        msg = TendonState()
        msg.header.stamp = rospy.Time.now()
        msg.header.frame_id = "world"
        msg.num_segments = msg.active_segments = 3
        msg.deviations = [0.0] * 9
        msg.tip_positions = [v for i in (1, 2, 3) for v in (0.0, 0.0, i * SEGMENT_LENGTH)]
        msg.estimation_error = 0.0
        cls.estimate_publisher.publish(msg)

    @classmethod
    def on_target(cls, msg):
        if msg._connection_header["callerid"].startswith("/rviz"):  # not the test's own resets
            with cls.lock:
                cls.rviz_targets.append(msg)

    @classmethod
    def on_active(cls, msg):
        cls.active_target = xyz(msg.point)

    @classmethod
    def on_command(cls, msg):
        cls.command = (time.time(), numpy.array(msg.velocities))

    @classmethod
    def on_feedback(cls, msg):
        with cls.lock:
            cls.feedback.append(msg)

    @classmethod
    def on_update(cls, msg):
        with cls.lock:
            cls.marker_poses += [xyz(p.pose.position) for p in msg.poses if p.name == "target"]
            cls.marker_poses += [xyz(m.pose.position) for m in msg.markers if m.name == "target"]

    # --- helpers
    def setUp(self):
        if self.setup_error:
            self.fail("could not set up rviz under Xvfb: " + self.setup_error)

    def reset_target(self, point):
        """Sets the target by topic and waits until the controller holds it; returns the
        controller's command for it."""
        msg = PointStamped()
        msg.header.frame_id = "world"
        msg.point.x, msg.point.y, msg.point.z = point
        self.target_publisher.publish(msg)
        self.assertTrue(wait_for(lambda: self.active_target is not None
                                 and close(self.active_target, point, 1e-9)),
                        "controller did not adopt the target %s sent on /target" % (point,))
        return self.command_after(time.time())

    def command_after(self, stamp):
        """The first command received after wall time stamp (the controller runs at 20 Hz)."""
        self.assertTrue(wait_for(lambda: self.command is not None
                                 and self.command[0] > stamp + 0.2),
                        "no command from the controller")
        return self.command[1]

    def wait_until_drawn(self, point, predicate, what):
        """Waits until rviz's 3D view has kept its place on the screen for two looks and shows
        the colour of what at the projection of the world point; returns (camera, pixel)."""
        seen = {"window": None}

        def drawn():
            window = render_window()  # Qt may still be laying the window out: look again
            stable = window is not None and window == seen["window"]
            seen.update(window=window)
            if not stable:
                return False
            seen["camera"] = OrbitCamera(self.view, *window)
            seen["pixel"] = numpy.round(seen["camera"].project(point)).astype(int)
            return colour_near(screenshot(), seen["pixel"], predicate) >= 10

        self.assertTrue(wait_for(drawn, period=0.2),
                        "rviz does not show the %s at its projected pixel %s (3D view %s)"
                        % (what, tuple(seen.get("pixel", ())), seen["window"]))
        return seen["camera"], seen["pixel"]

    def hover(self, pixel):
        # The Interact tool picks the object under the pointer on a mouse event only if a frame
        # was rendered since its last pick: arrive, and move by a pixel a few frames later.
        xdotool("mousemove", pixel[0] + 1, pixel[1])
        time.sleep(0.3)
        xdotool("mousemove", pixel[0], pixel[1])
        time.sleep(0.7)

    # --- tests
    def test_render_view_visible(self):
        # The 3D view must have a usable size on the config's own window (the Time panel in the
        # left dock used to squeeze it to nothing).
        # (A body point no test moves the target to: the cases run in any order.)
        self.wait_until_drawn((0.0, 0.0, 0.06), blue, "estimated body")
        width, height, _, _ = render_window()
        self.assertGreater(width, 0.5 * SCREEN[0], "3D view only %d px wide" % width)
        self.assertGreater(height, 0.6 * SCREEN[1], "3D view only %d px high" % height)

    def test_publish_point_on_body_sets_target(self):
        before = self.reset_target(START_TARGET)
        camera, pixel = self.wait_until_drawn(CLICK_POINT, blue, "estimated body")
        with self.lock:
            del self.rviz_targets[:], self.marker_poses[:]
        self.hover(pixel)
        xdotool("key", "c")  # Publish Point
        time.sleep(0.3)
        clicked = time.time()
        xdotool("click", 1)
        self.assertTrue(wait_for(lambda: self.rviz_targets),
                        "rviz published no point on /target after the click at %s"
                        % (tuple(pixel),))
        with self.lock:
            self.assertEqual(len(self.rviz_targets), 1, "one click, one point")
            msg = self.rviz_targets[0]
        point = xyz(msg.point)
        ray = camera.distance_to_ray(point, pixel)
        print("Publish Point at pixel %s: %s in '%s', %.2f mm off the line of sight"
              % (tuple(pixel), point, msg.header.frame_id, 1e3 * ray))
        self.assertEqual(msg.header.frame_id, "world")
        # rviz picks the nearest drawn surface on the line of sight through the clicked pixel:
        # the point must lie on that line (0.7 mm per pixel at this depth) and on the blue body,
        # drawn with BODY_RADIUS around the straight backbone (the z axis).
        self.assertLess(ray, 0.002,
                        "point %s is %.1f mm off the line of sight" % (point, 1e3 * ray))
        self.assertLess(numpy.hypot(point[0], point[1]), BODY_RADIUS + 0.001,
                        "point %s is not on the body" % point)
        self.assertAlmostEqual(point[2], CLICK_POINT[2], delta=0.005)
        self.assertTrue(wait_for(lambda: close(self.active_target, point, 1e-6)),
                        "controller's active target %s, not the clicked %s"
                        % (self.active_target, point))
        self.assertTrue(wait_for(lambda: any(close(p, point, 1e-6) for p in self.marker_poses)),
                        "the interactive marker did not move to the clicked point")
        after = self.command_after(clicked)
        self.assertGreater(numpy.abs(after - before).max(), 1e-3,
                           "command unchanged by the new target: %s" % after)

    def test_drag_target_marker(self):
        start = numpy.array(START_TARGET)
        before = self.reset_target(START_TARGET)
        camera, centre = self.wait_until_drawn(start, green, "target marker")
        grab = centre + [0, GRAB_OFFSET]
        with self.lock:
            del self.feedback[:]
        xdotool("mousemove", grab[0], grab[1])  # keys go to the window under the pointer
        xdotool("key", "i")  # Interact (the default tool; Publish Point returns to it too)
        self.hover(grab)
        xdotool("mousedown", 1)
        try:
            self.assertTrue(wait_for(lambda: self.events(InteractiveMarkerFeedback.MOUSE_DOWN)),
                            "pressing at %s (marker centre %s) did not grab the marker"
                            % (tuple(grab), tuple(centre)))
            steps = 10
            for k in range(1, steps + 1):  # a drag, not a jump: rviz sees the motion
                xdotool("mousemove", grab[0] + DRAG_DX * k // steps,
                        grab[1] + DRAG_DY * k // steps)
                time.sleep(0.05)
            time.sleep(0.3)
        finally:  # a button left down would turn the other cases' pointer moves into camera drags
            released = time.time()
            xdotool("mouseup", 1)
        self.assertTrue(wait_for(lambda: self.events(InteractiveMarkerFeedback.MOUSE_UP)),
                        "no MOUSE_UP feedback after releasing the drag")
        updates = self.events(InteractiveMarkerFeedback.POSE_UPDATE)
        self.assertTrue(updates, "no POSE_UPDATE feedback during the drag")
        self.assertTrue(all(f.marker_name == "target" and f.header.frame_id == "world"
                            for f in updates))
        expected = start + camera.drag_shift(start, DRAG_DX, DRAG_DY)
        final = xyz(updates[-1].pose.position)
        print("dragged by (%d, %d) px from %s: feedback %s, expected %s"
              % (DRAG_DX, DRAG_DY, tuple(grab), final, expected))
        # 5 cm drag; 1 px = 0.7 mm at the marker's depth.
        self.assertTrue(close(final, expected, 0.003), "marker at %s, expected %s"
                        % (final, expected))
        self.assertTrue(wait_for(lambda: close(self.active_target, final, 1e-6)),
                        "controller's active target %s, not the dragged marker's %s"
                        % (self.active_target, final))
        after = self.command_after(released)
        self.assertGreater(numpy.abs(after - before).max(), 1e-3,
                           "command unchanged by the drag: %s" % after)

    def events(self, event_type):
        with self.lock:
            return [f for f in self.feedback if f.event_type == event_type]


if __name__ == "__main__":
    prerequisites.skip_unless_rviz_tools("rviz_live", [RvizLiveTest])
    rostest.rosrun(PKG, "rviz_live", RvizLiveTest)
