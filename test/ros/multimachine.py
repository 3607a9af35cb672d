#!/usr/bin/python3
"""Test: the pipeline spread over two machines with one ROS master (docs/ros.md, "Several
machines"), emulated on this host by two Linux network namespaces joined by a veth pair:

  robot  10.213.0.1  ROS master, plant_simulator (owns /clock, lock step)
  desk   10.213.0.2  pose_estimator, avoidance_controller, check_scenario.py

Each namespace has its own loopback and only the veth link, so a node that advertised a
loopback or unreachable address would break the run. Every side gets ROS_MASTER_URI =
http://10.213.0.1:11311 and ROS_IP = its own veth address. The Fig. 6b scenario
(config/scenarios/obstacle_middle.yaml) runs for 30 s of simulated time; check_scenario.py (on the
desk) checks estimation, clearance, target and tf; this file checks the separation of the two
machines, the addresses the nodes advertise and that the topics really cross the link.

Needs root (network namespaces) and iproute2; without them every case FAILS naming what is
missing. Names carry this process's id, so parallel runs do not collide; the namespaces, the veth
pair and every process in them are removed at the end, also on failure or SIGTERM/SIGINT.

Run alone:  cd .catkin_ws && catkin_make run_tests_continuum_navigation_netns_multimachine
Internal:   multimachine.py wait-master | probe-desk | probe-robot HOST:PORT...  (run by the
            test inside a namespace)
"""
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest
import xml.etree.ElementTree as ET
from urllib.parse import urlparse
from xmlrpc.client import ServerProxy

PKG = "continuum_navigation"
HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE_DIR = os.path.dirname(os.path.dirname(HERE))
SIMULATION_LAUNCH = os.path.join(PACKAGE_DIR, "launch", "include", "simulation.launch")
PREFIX = "cnmm"  # namespace names: cnmm_robot_<pid>, cnmm_desk_<pid>
ROBOT_IP, DESK_IP = "10.213.0.1", "10.213.0.2"
MASTER_PORT = 11311  # per namespace, so it cannot clash with any master on the host
MASTER_URI = "http://%s:%d" % (ROBOT_IP, MASTER_PORT)
NODES = {"/plant_simulator": ROBOT_IP, "/pose_estimator": DESK_IP,
         "/avoidance_controller": DESK_IP}
# (node, topic, direction, peer node): the connections that must run over the link.
CROSSINGS = [("/plant_simulator", "/tendon_velocity", "i", "/avoidance_controller"),
             ("/plant_simulator", "/tracker/tip_positions", "o", "/pose_estimator"),
             ("/plant_simulator", "/obstacles", "o", "/avoidance_controller"),
             ("/plant_simulator", "/clock", "o", "/pose_estimator"),
             ("/plant_simulator", "/clock", "o", "/avoidance_controller"),
             ("/avoidance_controller", "/obstacles", "i", "/plant_simulator"),
             ("/pose_estimator", "/tracker/tip_positions", "i", "/plant_simulator")]
SCENARIO = ["scenario:=obstacle_middle", "rviz:=false", "output:=log"]
CHECKS = {"until": 30.0, "max_tip_error": 0.003, "error_window": 2.0, "min_clearance": 0.0,
          "max_target_error": 0.005, "check_frames": True, "wall_timeout": 20.0}
SCENARIO_CASES = 5  # check_scenario.py: reached end, estimation, collision, target, frames
# [s wall] A run takes about 10 s. A broken link stalls the lock step (1 s per step): the checker
# then gives up after its wall_timeout plus at most 20 s for tf, and is killed after this.
CHECKER_LIMIT = 42.0


def run(argv, **kwargs):
    return subprocess.run(argv, capture_output=True, text=True, timeout=20, **kwargs)


def connects(host, port):
    """True if a TCP connection to host:port is accepted, False if it is refused/unreachable."""
    try:
        with socket.create_connection((host, port), timeout=2.0):
            return True
    except OSError:
        return False


# --- Probes: run inside a namespace by the test (argv[1] = probe-desk / probe-robot). ---------

def probe_desk():
    """Node addresses, bus connections and reachability, as seen from the desk."""
    import rosgraph
    master = rosgraph.Master("/multimachine_probe")
    out = {"loopback_master": connects("127.0.0.1", MASTER_PORT),
           "link_master": connects(ROBOT_IP, MASTER_PORT), "uris": {}, "bus": {}}
    for node in NODES:
        try:
            uri = master.lookupNode(node)
        except Exception as e:  # noqa: BLE001 - reported by the test
            out["uris"][node] = "lookup failed: %s" % e
            continue
        out["uris"][node] = uri
        code, message, bus = ServerProxy(uri).getBusInfo("/multimachine_probe")
        out["bus"][node] = bus if code == 1 else "getBusInfo: %s" % message
    print(json.dumps(out))


def wait_for_master(timeout):
    """Exit status 0 once the master answers over the link (rospy nodes give up at once)."""
    import rosgraph
    deadline = time.time() + timeout
    while time.time() < deadline:
        if rosgraph.is_master_online(MASTER_URI):
            return 0
        time.sleep(0.1)
    print("no ROS master at %s after %g s" % (MASTER_URI, timeout), file=sys.stderr)
    return 1


def probe_robot(endpoints):
    print(json.dumps({e: connects(*e.rsplit(":", 1)) for e in endpoints}))


# --- The two machines. ------------------------------------------------------------------------

def stale_namespaces():
    """Namespaces of earlier runs whose process is gone (killed before it could clean up)."""
    listing = run(["ip", "netns", "list"]).stdout
    for name in re.findall(r"^(%s_(?:robot|desk)_(\d+))" % PREFIX, listing, re.M):
        if not os.path.exists("/proc/%s" % name[1]):
            yield name[0]


def remove_namespace(name):
    """Ends every process in the namespace (all started by this test), then deletes it."""
    for sig, wait in ((signal.SIGINT, 3.0), (signal.SIGTERM, 2.0), (signal.SIGKILL, 1.0)):
        pids = [int(p) for p in run(["ip", "netns", "pids", name]).stdout.split()]
        if not pids:
            break
        for pid in pids:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.time() + wait
        while time.time() < deadline and run(["ip", "netns", "pids", name]).stdout.strip():
            time.sleep(0.1)
    run(["ip", "netns", "del", name])  # also removes the veth end inside it


class Machines:
    """Two network namespaces joined by a veth pair, and the processes started in them."""

    def __init__(self, workdir):
        self.workdir = workdir
        self.ns = {"robot": "%s_robot_%d" % (PREFIX, os.getpid()),
                   "desk": "%s_desk_%d" % (PREFIX, os.getpid())}
        self.ip = {"robot": ROBOT_IP, "desk": DESK_IP}
        self.created = []
        self.processes = []

    def missing_prerequisite(self):
        if os.geteuid() != 0:
            return "not root: creating network namespaces needs root (CAP_SYS_ADMIN)"
        if shutil.which("ip") is None:
            return "no 'ip' command: install the Debian package iproute2"
        return None

    def create(self):
        for name in stale_namespaces():
            remove_namespace(name)
        for side, name in self.ns.items():
            result = run(["ip", "netns", "add", name])
            if result.returncode != 0:
                raise RuntimeError("no network namespace support: 'ip netns add %s' failed: %s"
                                   % (name, result.stderr.strip()))
            self.created.append(name)
            self.ip_in(side, "link", "set", "lo", "up")
        # Created inside the namespaces: the veth names never appear on the host.
        self.ip_in("robot", "link", "add", "veth0", "type", "veth", "peer", "name", "veth0",
                   "netns", self.ns["desk"])
        for side in self.ns:
            self.ip_in(side, "addr", "add", self.ip[side] + "/24", "dev", "veth0")
            self.ip_in(side, "link", "set", "veth0", "up")

    def ip_in(self, side, *args):
        result = run(["ip", "-n", self.ns[side]] + list(args))
        if result.returncode != 0:
            raise RuntimeError("'ip -n %s %s' failed: %s" % (self.ns[side], " ".join(args),
                                                             result.stderr.strip()))

    def env(self, side):
        env = dict(os.environ)
        env.pop("ROS_HOSTNAME", None)  # it would take precedence over ROS_IP
        home = os.path.join(self.workdir, side)
        os.makedirs(home, exist_ok=True)
        env.update(ROS_IP=self.ip[side], ROS_MASTER_URI=MASTER_URI, ROS_HOME=home,
                   ROS_LOG_DIR=os.path.join(home, "log"),
                   PATH="/usr/bin:" + env.get("PATH", ""))
        return env

    def command(self, side, argv):
        return ["ip", "netns", "exec", self.ns[side]] + argv

    def start(self, side, argv, log_name):
        log = open(os.path.join(self.workdir, log_name), "w")
        process = subprocess.Popen(self.command(side, argv), env=self.env(side), stdout=log,
                                   stderr=subprocess.STDOUT, start_new_session=True)
        self.processes.append(process)
        return process

    def call(self, side, argv, timeout=20):
        return subprocess.run(self.command(side, argv), env=self.env(side), capture_output=True,
                              text=True, timeout=timeout)

    def remove(self):
        for process in self.processes:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGINT)  # roslaunch shuts its nodes down on SIGINT
        for process in self.processes:
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
        for name in self.created:
            remove_namespace(name)
        self.created = []


def read_logs(directory, pattern):
    """Lines matching pattern in every file under directory."""
    hits = []
    for root, _, files in os.walk(directory):
        for name in files:
            with open(os.path.join(root, name), errors="replace") as f:
                hits += [line.strip() for line in f if re.search(pattern, line)]
    return hits


def junit_cases(path):
    cases = list(ET.parse(path).getroot().iter("testcase"))
    bad = [c.get("name") for c in cases
           if c.find("failure") is not None or c.find("error") is not None]
    return len(cases), bad


class MultiMachineTest(unittest.TestCase):
    error = None  # why the run could not be set up / finished, reported by every case
    desk = {}
    robot = {}
    checker_rc = None

    @classmethod
    def setUpClass(cls):
        cls.begin = time.time()
        cls.workdir = cls.logs = tempfile.mkdtemp(prefix="multimachine_")
        if os.path.exists(SCENARIO_XML):
            os.remove(SCENARIO_XML)  # a result of an earlier run must not be counted
        machines = Machines(cls.workdir)
        try:
            cls.error = machines.missing_prerequisite()
            if cls.error is None:
                cls.run_pipeline(machines)
        except Exception as e:  # noqa: BLE001 - every case fails with it
            cls.error = "%s: %s" % (type(e).__name__, e)
        finally:
            machines.remove()
        print("multimachine: %.1f s wall, logs in %s" % (time.time() - cls.begin, cls.workdir))
        if os.path.exists(SCENARIO_XML):
            summary = re.search(r"scenario summary: .*", open(SCENARIO_XML).read())
            print("desk: %s" % (summary.group(0) if summary else "no scenario summary"))

    @classmethod
    def run_pipeline(cls, machines):
        machines.create()
        launch = ["roslaunch", SIMULATION_LAUNCH] + SCENARIO
        # Robot: the master (roslaunch starts it: the URI is a local address there) and the plant,
        # which waits until estimator, controller and the checker (true_state) are connected.
        machines.start("robot", launch + ["-p", str(MASTER_PORT), "estimator:=false",
                                          "controller:=false", "speed:=0", "duration:=0",
                                          "wait_for_subscribers:=1"], "robot_roslaunch.log")
        result = machines.call("desk", ["/usr/bin/python3", __file__, "wait-master"])
        if result.returncode != 0:
            raise RuntimeError("desk: %s; robot log: %s" % (
                result.stderr.strip(), os.path.join(cls.workdir, "robot_roslaunch.log")))
        machines.start("desk", launch + ["plant:=false"], "desk_roslaunch.log")
        checker = machines.start(
            "desk", ["/usr/bin/python3", os.path.join(HERE, "check_scenario.py"),
                     "__name:=check_scenario", "--gtest_output=xml:" + SCENARIO_XML] +
            ["_%s:=%s" % (k, str(v).lower() if isinstance(v, bool) else v)
             for k, v in CHECKS.items()], "check_scenario.log")
        try:
            cls.checker_rc = checker.wait(timeout=CHECKER_LIMIT)
        except subprocess.TimeoutExpired:
            # Probe anyway: the other cases then say which link broke.
            os.killpg(checker.pid, signal.SIGKILL)
            cls.checker_rc = "killed after %g s" % CHECKER_LIMIT
        # The plant runs on (duration 0): probe the live graph from both sides.
        result = machines.call("desk", ["/usr/bin/python3", __file__, "probe-desk"])
        if result.returncode != 0:
            raise RuntimeError("desk probe failed: %s" % result.stderr.strip()[-2000:])
        cls.desk = json.loads(result.stdout.strip().splitlines()[-1])
        with open(os.path.join(cls.workdir, "probe_desk.json"), "w") as f:
            json.dump(cls.desk, f, indent=1)
        port = urlparse(cls.desk["uris"].get("/pose_estimator", "")).port
        if port is None:
            raise RuntimeError("no address of /pose_estimator: %s" % cls.desk["uris"])
        cls.estimator_port = port
        result = machines.call("robot", ["/usr/bin/python3", __file__, "probe-robot",
                                         "127.0.0.1:%d" % port, "%s:%d" % (DESK_IP, port)])
        if result.returncode != 0:
            raise RuntimeError("robot probe failed: %s" % result.stderr.strip()[-2000:])
        cls.robot = json.loads(result.stdout.strip().splitlines()[-1])
        with open(os.path.join(cls.workdir, "probe_robot.json"), "w") as f:
            json.dump(cls.robot, f, indent=1)

    def setUp(self):
        if self.error is not None:
            self.fail("the two-machine run failed: %s (logs: %s)" % (self.error, self.logs))

    def test_machines_are_separated(self):
        # Loopback is private to each side: the master is only reachable over the link.
        self.assertFalse(self.desk["loopback_master"], "desk reaches a master on 127.0.0.1")
        self.assertTrue(self.desk["link_master"], "desk does not reach %s" % MASTER_URI)
        port = self.estimator_port
        self.assertFalse(self.robot["127.0.0.1:%d" % port],
                         "robot reaches the estimator's port %d on its own loopback" % port)
        self.assertTrue(self.robot["%s:%d" % (DESK_IP, port)],
                        "robot does not reach the estimator at %s:%d" % (DESK_IP, port))

    def test_nodes_advertise_their_machine_address(self):
        for node, address in NODES.items():
            self.assertEqual(urlparse(self.desk["uris"][node]).hostname, address,
                             "%s advertises %s" % (node, self.desk["uris"][node]))

    def test_topics_cross_the_link(self):
        # roscpp's getBusInfo: [id, peer (caller id, or URI for inbound), direction, transport,
        # topic, connected, "TCPROS connection on port P to [remote address:port on socket S]"]:
        # the remote end of the socket must be the other machine's veth address.
        for node, topic, direction, peer in CROSSINGS:
            bus = self.desk["bus"][node]
            self.assertIsInstance(bus, list, bus)
            peer_uri = self.desk["uris"][peer]
            found = [c for c in bus if c[4] == topic and c[2] == direction and c[5] and
                     c[1] in (peer, peer_uri) and c[3] == "TCPROS" and
                     "to [%s:" % NODES[peer] in c[6]]
            self.assertTrue(found, "%s has no live TCPROS %s connection on %s with %s at %s; "
                            "bus: %s" % (node, "inbound" if direction == "i" else "outbound",
                                         topic, peer, NODES[peer], bus))

    def test_scenario_checks_pass_on_the_desk(self):
        self.assertTrue(os.path.exists(SCENARIO_XML),
                        "check_scenario.py wrote no result (exit %s); log: %s"
                        % (self.checker_rc, os.path.join(self.logs, "check_scenario.log")))
        count, bad = junit_cases(SCENARIO_XML)
        self.assertEqual(count, SCENARIO_CASES, "%d scenario checks ran" % count)
        self.assertEqual(bad, [], "failed scenario checks: %s" % bad)
        self.assertEqual(self.checker_rc, 0, "check_scenario.py exit status")

    def test_plant_got_every_command(self):
        # Lock step: a command that does not come back over the link within 1 s is replaced by
        # zero with this warning; a pipeline not connected after 20 s starts anyway with another.
        missed = read_logs(os.path.join(self.logs, "robot"),
                           r"no command for t =|starting anyway")
        self.assertEqual(missed, [], "plant warnings (logs: %s): %s" % (self.logs, missed[:3]))


def result_path(argv):
    for arg in argv:
        if arg.startswith("--gtest_output=xml:"):
            return arg[len("--gtest_output=xml:"):]
    return os.path.join(tempfile.gettempdir(), "multimachine.xml")


# The scenario checker's own JUnit file, next to this test's: run_tests counts its cases too.
SCENARIO_XML = re.sub(r"\.xml$", "", result_path(sys.argv)) + "_scenario.xml"

if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "probe-desk":
        probe_desk()
    elif len(sys.argv) > 1 and sys.argv[1] == "wait-master":
        sys.exit(wait_for_master(15.0))
    elif len(sys.argv) > 1 and sys.argv[1] == "probe-robot":
        probe_robot(sys.argv[2:])
    else:
        # SIGTERM (a killed run) ends through the finally blocks, which remove the namespaces.
        os.environ["PATH"] = "/usr/sbin:/sbin:/usr/bin:" + os.environ.get("PATH", "")  # ip
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
        import rosunit
        rosunit.unitrun(PKG, "multimachine", MultiMachineTest)  # exits 1 on a failure
        shutil.rmtree(MultiMachineTest.workdir, ignore_errors=True)  # logs only of failed runs
