#!/usr/bin/python3
"""Test: the pipeline spread over two machines with one ROS master (docs/ros.md, "Several
machines"), emulated on this host by two Linux network namespaces joined by a veth pair, robot
10.213.0.1 and desk 10.213.0.2. Both ways of docs/ros.md step 2 run, one after the other:

  ByHand  each side starts its own nodes with simulation.launch (plant:=/estimator:=/controller:=)
          robot: ROS master, plant_simulator (owns /clock, lock step)
          desk:  pose_estimator, avoidance_controller, check_scenario.py
  Ssh     ONE roslaunch on the desk (master, plant_simulator, check_scenario.py) starts
          pose_estimator and avoidance_controller on the robot over ssh: machines:= a generated
          file with <machine name="robot" address="10.213.0.1" env-loader=...>,
          estimator_machine:=robot controller_machine:=robot. The sshd is this test's own, run
          inside the robot namespace only (/usr/sbin/sshd -D -f <temp config> -h <throwaway host
          key>, listening on 10.213.0.1:22, one generated authorized key); the desk roslaunch gets
          a temporary HOME whose ~/.ssh has that key and a known_hosts entry for the host key.

Each namespace has its own loopback and only the veth link, so a node that advertised a
loopback or unreachable address would break the run. Every process gets ROS_MASTER_URI = the
master side's address and ROS_IP = its own veth address. The Fig. 6b scenario
(config/scenarios/obstacle_middle.yaml) runs for 30 s of simulated time; check_scenario.py (on the
desk) checks estimation, clearance, target and tf; this file checks the separation of the two
machines, the addresses the nodes advertise, that each node's process runs in its machine's
namespace and that the topics really cross the link.

Needs root (network namespaces): run by a user with password-less sudo it runs itself again
through `sudo -n`; run by a user without it, every case is reported as skipped, with the reason.
It also needs iproute2 and, for Ssh, openssh-server (sshd), openssh-client (ssh-keygen) and
python3-paramiko; without them the cases FAIL naming what is missing. Names
carry this process's id, so parallel runs do not collide; the namespaces, the veth pair and every
process in them (sshd too) are removed at the end, also on failure or SIGTERM/SIGINT.

Run alone:  cd .catkin_ws && catkin_make run_tests_continuum_navigation_netns_multimachine
Internal:   multimachine.py wait-master | probe-graph | probe-connect HOST:PORT...  (run by the
            test inside a namespace)
"""
import importlib.util
import json
import os
import pwd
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

import prerequisites

PKG = "continuum_navigation"
HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE_DIR = os.path.dirname(os.path.dirname(HERE))
SIMULATION_LAUNCH = os.path.join(PACKAGE_DIR, "launch", "include", "simulation.launch")
PREFIX = "cnmm"  # namespace names: cnmm_robot_<pid>, cnmm_desk_<pid>
ROBOT_IP, DESK_IP = "10.213.0.1", "10.213.0.2"
IP = {"robot": ROBOT_IP, "desk": DESK_IP}
MASTER_PORT = 11311  # per namespace, so it cannot clash with any master on the host
NODES = ["/plant_simulator", "/pose_estimator", "/avoidance_controller"]
SSHD = "/usr/sbin/sshd"  # absolute: sshd re-executes itself for every connection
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


def answering_pid(host, port):
    """Process id of the ROS XML-RPC server (node or master) at host:port; None if the
    connection is refused or unreachable, -1 if something else answers there. A bare connect
    would not do: a process of this side may listen on the same (random) port number."""
    try:
        with socket.create_connection((host, int(port)), timeout=2.0):
            pass
    except OSError:
        return None
    previous = socket.getdefaulttimeout()
    socket.setdefaulttimeout(2.0)
    try:
        code, _, pid = ServerProxy("http://%s:%s/" % (host, port)).getPid("/multimachine_probe")
        return pid if code == 1 else -1
    except Exception:  # noqa: BLE001 - not an XML-RPC server of ROS
        return -1
    finally:
        socket.setdefaulttimeout(previous)


# --- Probes: run inside a namespace by the test (argv[1] = probe-desk / probe-robot). ---------

def probe_graph():
    """Address, process id and bus connections of every node, from the master."""
    import rosgraph
    master = rosgraph.Master("/multimachine_probe")
    out = {"uris": {}, "pids": {}, "bus": {}, "master_pid": master.getPid()}
    for node in NODES:
        try:
            uri = master.lookupNode(node)
        except Exception as e:  # noqa: BLE001 - reported by the test
            out["uris"][node] = "lookup failed: %s" % e
            continue
        out["uris"][node] = uri
        code, message, pid = ServerProxy(uri).getPid("/multimachine_probe")
        out["pids"][node] = pid if code == 1 else None
        code, message, bus = ServerProxy(uri).getBusInfo("/multimachine_probe")
        out["bus"][node] = bus if code == 1 else "getBusInfo: %s" % message
    print(json.dumps(out))


def wait_for_master(timeout):
    """Exit status 0 once the master answers (rospy nodes give up at once without one)."""
    import rosgraph
    uri = rosgraph.get_master_uri()
    deadline = time.time() + timeout
    while time.time() < deadline:
        if rosgraph.is_master_online(uri):
            return 0
        time.sleep(0.1)
    print("no ROS master at %s after %g s" % (uri, timeout), file=sys.stderr)
    return 1


def probe_connect(endpoints):
    print(json.dumps({e: answering_pid(*e.rsplit(":", 1)) for e in endpoints}))


def ancestors(pid):
    """Process ids from pid's parent up to 1 (all processes share this host's pid namespace)."""
    chain = []
    while pid > 1:
        try:
            with open("/proc/%d/stat" % pid) as f:
                pid = int(f.read().rsplit(")", 1)[1].split()[1])  # field 4, after "(comm)"
        except (OSError, IndexError, ValueError):
            break
        chain.append(pid)
    return chain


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

    def __init__(self, workdir, master):
        self.workdir = workdir
        self.ns = {"robot": "%s_robot_%d" % (PREFIX, os.getpid()),
                   "desk": "%s_desk_%d" % (PREFIX, os.getpid())}
        self.ip = IP
        self.master_uri = "http://%s:%d" % (IP[master], MASTER_PORT)
        self.extra_env = {"robot": {}, "desk": {}}  # per side, on top of env()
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
        env.update(ROS_IP=self.ip[side], ROS_MASTER_URI=self.master_uri, ROS_HOME=home,
                   ROS_LOG_DIR=os.path.join(home, "log"),
                   PATH="/usr/bin:" + env.get("PATH", ""))
        env.update(self.extra_env[side])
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

    def pids(self, side):
        """Ids of the processes running in that side's namespace."""
        return {int(p) for p in run(["ip", "netns", "pids", self.ns[side]]).stdout.split()}

    def remove(self):
        for process in reversed(self.processes):  # sshd last: roslaunch stops its remote side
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



def log_tail(path, lines=15):
    try:
        with open(path, errors="replace") as f:
            return "".join(f.readlines()[-lines:]).strip()
    except OSError as e:
        return "(no log: %s)" % e


class TwoMachineRun:
    """One run of the scenario on the two machines, and the checks shared by both ways of
    starting it. Subclasses set MASTER (the side whose roslaunch runs the master), SIDES (node ->
    side), NAME (log directory), NAME_SUFFIX (scenario result file) and start_nodes(); the checker
    always runs on the desk."""
    MASTER = SIDES = NAME = NAME_SUFFIX = None
    error = None  # why the run could not be set up / finished, reported by every case
    graph = {}
    reach = {}  # side -> {"host:port": pid of the ROS server answering there, None, or -1}
    ns_pids = {}  # side -> process ids in that namespace, while the pipeline ran
    checker_rc = None

    @classmethod
    def setUpClass(cls):
        cls.begin = time.time()
        cls.workdir = cls.logs = tempfile.mkdtemp(prefix="multimachine_%s_" % cls.NAME)
        cls.scenario_xml = SCENARIO_XML_BASE + cls.NAME_SUFFIX + "_scenario.xml"
        if os.path.exists(cls.scenario_xml):
            os.remove(cls.scenario_xml)  # a result of an earlier run must not be counted
        machines = Machines(cls.workdir, cls.MASTER)
        cls.launches = []  # roslaunch processes that must run until the end
        try:
            cls.error = machines.missing_prerequisite() or cls.missing_prerequisite()
            if cls.error is None:
                machines.create()
                cls.start_nodes(machines)
                cls.check_and_probe(machines)
        except Exception as e:  # noqa: BLE001 - every case fails with it
            cls.error = "%s: %s" % (type(e).__name__, e)
        finally:
            machines.remove()
        print("multimachine %s: %.1f s wall, logs in %s" % (cls.NAME, time.time() - cls.begin,
                                                            cls.workdir))
        if os.path.exists(cls.scenario_xml):
            summary = re.search(r"scenario summary: .*", open(cls.scenario_xml).read())
            print("desk: %s" % (summary.group(0) if summary else "no scenario summary"))

    @classmethod
    def missing_prerequisite(cls):
        return None

    @classmethod
    def launch(cls, machines, side, args):
        """Starts simulation.launch (the scenario) on side; it must run until the end."""
        log_name = "%s_roslaunch.log" % side
        cls.launches.append((machines.start(side, ["roslaunch", SIMULATION_LAUNCH] + SCENARIO +
                                            args, log_name), log_name))

    @classmethod
    def wait(cls, process, limit):
        """Exit status of process, None if it still runs after limit [s wall]. Fails at once if
        a roslaunch ends first (e.g. refused ssh connection, unknown host key)."""
        deadline = time.time() + limit
        while process.poll() is None and time.time() < deadline:
            for launch, log_name in cls.launches:
                if launch.poll() is not None:
                    raise RuntimeError("roslaunch (%s) exited with status %s; its last lines:\n%s"
                                       % (log_name, launch.returncode,
                                          log_tail(os.path.join(cls.workdir, log_name))))
            time.sleep(0.1)
        return process.poll()

    @classmethod
    def wait_for_master(cls, machines):
        status = cls.wait(machines.start("desk", ["/usr/bin/python3", __file__, "wait-master"],
                                         "wait_master.log"), 20.0)
        if status != 0:
            raise RuntimeError("desk: %s; %s" % (
                log_tail(os.path.join(cls.workdir, "wait_master.log"), 3),
                "; ".join("%s: %s" % (name, os.path.join(cls.workdir, name))
                          for _, name in cls.launches)))

    @classmethod
    def check_and_probe(cls, machines):
        checker = machines.start(
            "desk", ["/usr/bin/python3", os.path.join(HERE, "check_scenario.py"),
                     "__name:=check_scenario", "--gtest_output=xml:" + cls.scenario_xml] +
            ["_%s:=%s" % (k, str(v).lower() if isinstance(v, bool) else v)
             for k, v in CHECKS.items()], "check_scenario.log")
        cls.checker_rc = cls.wait(checker, CHECKER_LIMIT)
        if cls.checker_rc is None:
            # Probe anyway: the other cases then say which link broke.
            os.killpg(checker.pid, signal.SIGKILL)
            cls.checker_rc = "killed after %g s" % CHECKER_LIMIT
        # The plant runs on (duration 0): probe the live graph (from the desk) and the links.
        result = machines.call("desk", ["/usr/bin/python3", __file__, "probe-graph"])
        if result.returncode != 0:
            raise RuntimeError("graph probe failed: %s" % result.stderr.strip()[-2000:])
        cls.graph = json.loads(result.stdout.strip().splitlines()[-1])
        cls.ns_pids = {side: machines.pids(side) for side in IP}
        cls.reach = {}
        cls.probe_more(machines)
        # The side without the master reaches it over the link only; the master's side reaches
        # a node of the other side over the link only.
        far = "desk" if cls.MASTER == "robot" else "robot"
        cls.far_node = [n for n in NODES if cls.SIDES[n] == far][0]
        port = urlparse(cls.graph["uris"].get(cls.far_node, "")).port
        if port is None:
            raise RuntimeError("no address of %s: %s" % (cls.far_node, cls.graph["uris"]))
        cls.far_port = port
        for side, endpoints in (
                (far, ["127.0.0.1:%d" % MASTER_PORT, "%s:%d" % (IP[cls.MASTER], MASTER_PORT)]),
                (cls.MASTER, ["127.0.0.1:%d" % port, "%s:%d" % (IP[far], port)])):
            result = machines.call(side, ["/usr/bin/python3", __file__, "probe-connect"] +
                                   endpoints)
            if result.returncode != 0:
                raise RuntimeError("%s probe failed: %s" % (side, result.stderr.strip()[-2000:]))
            cls.reach[side] = json.loads(result.stdout.strip().splitlines()[-1])
        with open(os.path.join(cls.workdir, "probes.json"), "w") as f:
            json.dump({"graph": cls.graph, "reach": cls.reach,
                       "ns_pids": {k: sorted(v) for k, v in cls.ns_pids.items()}}, f, indent=1)

    @classmethod
    def probe_more(cls, machines):
        """Subclasses: anything to look at while the pipeline still runs."""

    def setUp(self):
        if self.error is not None:
            self.fail("the two-machine run (%s) failed: %s (logs: %s)" % (self.NAME, self.error,
                                                                        self.logs))

    def test_machines_are_separated(self):
        # Loopback is private to each side: only the link leads to the other machine. A port
        # number is compared by who answers there (getPid), since a process of the probing side
        # may listen on the same random port.
        far = "desk" if self.MASTER == "robot" else "robot"
        master = "%s:%d" % (IP[self.MASTER], MASTER_PORT)
        master_pid = self.graph["master_pid"]
        self.assertNotEqual(self.reach[far]["127.0.0.1:%d" % MASTER_PORT], master_pid,
                            "%s reaches the master on 127.0.0.1" % far)
        self.assertEqual(self.reach[far][master], master_pid,
                         "%s does not reach the master %s" % (far, master))
        port = self.far_port
        far_pid = self.graph["pids"][self.far_node]
        self.assertNotEqual(self.reach[self.MASTER]["127.0.0.1:%d" % port], far_pid,
                            "%s reaches %s (port %d) on its own loopback"
                            % (self.MASTER, self.far_node, port))
        self.assertEqual(self.reach[self.MASTER]["%s:%d" % (IP[far], port)], far_pid,
                         "%s does not reach %s at %s:%d" % (self.MASTER, self.far_node, IP[far],
                                                            port))

    def test_nodes_advertise_their_machine_address(self):
        for node in NODES:
            self.assertEqual(urlparse(self.graph["uris"][node]).hostname, IP[self.SIDES[node]],
                             "%s advertises %s" % (node, self.graph["uris"][node]))

    def test_nodes_run_in_their_machine_namespace(self):
        # getPid of each node (over XML-RPC) against `ip netns pids` of its side.
        for node in NODES:
            pid = self.graph["pids"].get(node)
            side = self.SIDES[node]
            self.assertIn(pid, self.ns_pids[side], "%s (pid %s) is not in the %s namespace"
                          % (node, pid, side))

    def test_topics_cross_the_link(self):
        # roscpp's getBusInfo: [id, peer (caller id, or URI for inbound), direction, transport,
        # topic, connected, "TCPROS connection on port P to [remote address:port on socket S]"]:
        # the remote end of the socket must be the other machine's veth address.
        for node, topic, direction, peer in CROSSINGS:
            self.assertNotEqual(self.SIDES[node], self.SIDES[peer])
            address = IP[self.SIDES[peer]]
            bus = self.graph["bus"][node]
            self.assertIsInstance(bus, list, bus)
            peer_uri = self.graph["uris"][peer]
            found = [c for c in bus if c[4] == topic and c[2] == direction and c[5] and
                     c[1] in (peer, peer_uri) and c[3] == "TCPROS" and
                     "to [%s:" % address in c[6]]
            self.assertTrue(found, "%s has no live TCPROS %s connection on %s with %s at %s; "
                            "bus: %s" % (node, "inbound" if direction == "i" else "outbound",
                                         topic, peer, address, bus))

    def test_scenario_checks_pass_on_the_desk(self):
        self.assertTrue(os.path.exists(self.scenario_xml),
                        "check_scenario.py wrote no result (exit %s); log: %s"
                        % (self.checker_rc, os.path.join(self.logs, "check_scenario.log")))
        count, bad = junit_cases(self.scenario_xml)
        self.assertEqual(count, SCENARIO_CASES, "%d scenario checks ran" % count)
        self.assertEqual(bad, [], "failed scenario checks: %s" % bad)
        self.assertEqual(self.checker_rc, 0, "check_scenario.py exit status")

    def test_plant_got_every_command(self):
        # Lock step: a command that does not come back over the link within 1 s is replaced by
        # zero with this warning; a pipeline not connected after 20 s starts anyway with another.
        missed = read_logs(os.path.join(self.logs, self.SIDES["/plant_simulator"]),
                           r"no command for t =|starting anyway")
        self.assertEqual(missed, [], "plant warnings (logs: %s): %s" % (self.logs, missed[:3]))


class ByHand(TwoMachineRun, unittest.TestCase):
    """Each machine starts its own nodes (plant:=, estimator:=, controller:=)."""
    NAME, NAME_SUFFIX, MASTER = "by_hand", "", "robot"
    SIDES = {"/plant_simulator": "robot", "/pose_estimator": "desk",
             "/avoidance_controller": "desk"}

    @classmethod
    def start_nodes(cls, machines):
        # Robot: the master (roslaunch starts it: the URI is a local address there) and the plant,
        # which waits until estimator, controller and the checker (true_state) are connected.
        cls.launch(machines, "robot", ["-p", str(MASTER_PORT), "estimator:=false",
                                       "controller:=false", "speed:=0", "duration:=0",
                                       "wait_for_subscribers:=1"])
        cls.wait_for_master(machines)
        cls.launch(machines, "desk", ["plant:=false"])


class Ssh(TwoMachineRun, unittest.TestCase):
    """One roslaunch on the desk starts the estimator and the controller on the robot over ssh
    (<machine> tags: machines:=, estimator_machine:=, controller_machine:=)."""
    NAME, NAME_SUFFIX, MASTER = "ssh", "_ssh", "desk"
    SIDES = {"/plant_simulator": "desk", "/pose_estimator": "robot",
             "/avoidance_controller": "robot"}
    REMOTE = ["/pose_estimator", "/avoidance_controller"]
    sshd = None
    node_ancestors = {}
    created_run_sshd = False

    @classmethod
    def missing_prerequisite(cls):
        if not os.access(SSHD, os.X_OK):
            return "no %s: install the Debian package openssh-server" % SSHD
        if shutil.which("ssh-keygen") is None:
            return "no ssh-keygen: install the Debian package openssh-client"
        if importlib.util.find_spec("paramiko") is None:
            return "roslaunch cannot use ssh: install the Debian package python3-paramiko"
        return None

    @classmethod
    def keygen(cls, path, comment):
        result = run(["ssh-keygen", "-q", "-t", "ed25519", "-N", "", "-C", comment, "-f", path])
        if result.returncode != 0:
            raise RuntimeError("ssh-keygen -f %s failed: %s" % (path, result.stderr.strip()))
        with open(path + ".pub") as f:
            return f.read().strip()

    @classmethod
    def start_sshd(cls, machines, user):
        """The robot's sshd: throwaway host key, one authorized key, nothing from /etc/ssh."""
        d = os.path.join(cls.workdir, "sshd")
        os.makedirs(d)
        host_key = os.path.join(d, "host_ed25519_key")
        cls.host_public_key = cls.keygen(host_key, "multimachine robot host key")
        cls.client_key = os.path.join(cls.workdir, "desk_home", ".ssh", "id_ed25519")
        os.makedirs(os.path.dirname(cls.client_key), mode=0o700)
        with open(os.path.join(d, "authorized_keys"), "w") as f:
            f.write(cls.keygen(cls.client_key, "multimachine desk") + "\n")
        cls.sshd_pid_file = os.path.join(d, "sshd.pid")
        config = os.path.join(d, "sshd_config")
        with open(config, "w") as f:
            f.write("\n".join([
                "AuthorizedKeysFile %s" % os.path.join(d, "authorized_keys"),
                "AuthenticationMethods publickey", "PasswordAuthentication no",
                "KbdInteractiveAuthentication no", "PermitRootLogin prohibit-password",
                "AllowUsers %s" % user,
                # No PAM session, no ~/.ssh/rc, no motd/lastlog: the login touches nothing.
                "UsePAM no", "PermitUserRC no", "PrintMotd no", "PrintLastLog no",
                "X11Forwarding no", "AllowTcpForwarding no", "AllowAgentForwarding no",
                # The keys live under /tmp (world-writable): StrictModes would refuse them.
                "StrictModes no", "LogLevel VERBOSE", ""]))
        # sshd's privilege-separation chroot (a compiled-in path); the host's ssh service
        # creates it too. Created empty if missing and then left: /run is a tmpfs.
        os.makedirs("/run/sshd", mode=0o755, exist_ok=True)
        cls.sshd = machines.start("robot", [SSHD, "-D", "-e", "-f", config, "-h", host_key,
                                            "-o", "ListenAddress=%s:22" % ROBOT_IP,
                                            "-o", "PidFile=%s" % cls.sshd_pid_file],
                                  "sshd.log")
        deadline = time.time() + 10.0
        while not os.path.exists(cls.sshd_pid_file):  # written once it listens
            if cls.sshd.poll() is not None or time.time() > deadline:
                raise RuntimeError("sshd did not start (%s); log:\n%s" % (
                    "exit %s" % cls.sshd.returncode if cls.sshd.poll() is not None
                    else "no pid file after 10 s", log_tail(os.path.join(cls.workdir,
                                                                         "sshd.log"))))
            time.sleep(0.05)

    @classmethod
    def start_nodes(cls, machines):
        user = pwd.getpwuid(os.geteuid()).pw_name
        cls.start_sshd(machines, user)
        # The desk's ssh client (roslaunch's paramiko): a temporary HOME with the key, and a
        # known_hosts entry for the throwaway host key (checked, not auto-accepted).
        ssh_dir = os.path.dirname(cls.client_key)
        with open(os.path.join(ssh_dir, "known_hosts"), "w") as f:
            f.write("%s %s\n" % (ROBOT_IP, " ".join(cls.host_public_key.split()[:2])))
        with open(os.path.join(ssh_dir, "config"), "w") as f:
            f.write("Host %s\n  IdentityFile %s\n" % (ROBOT_IP, cls.client_key))
        machines.extra_env["desk"] = {"HOME": os.path.dirname(ssh_dir)}
        for variable in ("SSH_AUTH_SOCK", "ROSLAUNCH_SSH_UNKNOWN"):
            os.environ.pop(variable, None)  # no agent, no auto-accepted host key
        # The robot's env-loader: its workspace, its own address (roslaunch adds
        # ROS_MASTER_URI), logs in this run's directory.
        devel = cls.devel_space()
        robot_home = os.path.join(cls.workdir, "robot")
        env_loader = os.path.join(cls.workdir, "robot_env.sh")
        with open(env_loader, "w") as f:
            f.write("#!/bin/bash\n"
                    "source %s/setup.bash\n"
                    "unset ROS_HOSTNAME\n"
                    "export ROS_IP=%s ROS_HOME=%s ROS_LOG_DIR=%s/log PATH=/usr/bin:$PATH\n"
                    "exec \"$@\"\n" % (devel, ROBOT_IP, robot_home, robot_home))
        os.chmod(env_loader, 0o755)
        machines_launch = os.path.join(cls.workdir, "machines.launch")
        with open(machines_launch, "w") as f:
            f.write('<launch>\n  <machine name="robot" address="%s" user="%s" env-loader="%s" '
                    'timeout="20"/>\n</launch>\n' % (ROBOT_IP, user, env_loader))
        # Desk: master, plant and, over ssh, the robot's roslaunch child with the other two.
        cls.launch(machines, "desk", ["-p", str(MASTER_PORT), "machines:=" + machines_launch,
                                      "estimator_machine:=robot", "controller_machine:=robot",
                                      "speed:=0", "duration:=0", "wait_for_subscribers:=1"])
        cls.wait_for_master(machines)

    @staticmethod
    def devel_space():
        import roslib.packages
        nodes = roslib.packages.find_node(PKG, "plant_simulator")
        devel = os.path.dirname(os.path.dirname(os.path.dirname(nodes[0]))) if nodes else ""
        if not os.path.exists(os.path.join(devel, "setup.bash")):
            raise RuntimeError("no devel space with setup.bash for %s (found: %s)" % (PKG, nodes))
        return devel

    @classmethod
    def probe_more(cls, machines):
        cls.node_ancestors = {node: ancestors(pid) for node, pid in cls.graph["pids"].items()
                              if pid is not None}

    def test_remote_nodes_were_started_by_the_robot_sshd(self):
        self.assertIn(self.sshd.pid, self.ns_pids["robot"], "sshd is not in the robot namespace")
        for node in self.REMOTE:
            self.assertIn(self.sshd.pid, self.node_ancestors.get(node, []),
                          "%s (pid %s) is no descendant of the robot's sshd (pid %d)"
                          % (node, self.graph["pids"].get(node), self.sshd.pid))
        self.assertNotIn(self.sshd.pid, self.node_ancestors.get("/plant_simulator", [None]))


# The scenario checkers' own JUnit files, next to this test's (<name>_scenario.xml and
# <name>_ssh_scenario.xml): run_tests counts their cases too.
SCENARIO_XML_BASE = re.sub(r"\.xml$", "", prerequisites.result_path(sys.argv, "multimachine"))

def run_as_root_or_skip():
    """Network namespaces need root: another user runs this file again through password-less
    sudo (in the devel space's environment, which sudo would otherwise reset), or, without it,
    reports every case as skipped, saying why."""
    if os.geteuid() == 0:
        return
    if shutil.which("sudo") and subprocess.run(["sudo", "-n", "true"], stdout=subprocess.DEVNULL,
                                               stderr=subprocess.DEVNULL).returncode == 0:
        env_sh = os.path.join(Ssh.devel_space(), "env.sh")
        print("multimachine: not root, running again through sudo -n", flush=True)
        os.execvp("sudo", ["sudo", "-n", env_sh, "/usr/bin/python3", os.path.abspath(__file__)]
                  + sys.argv[1:])
    reason = ("needs root for network namespaces: run as root or as a user with password-less "
              "sudo (sudo -n true failed)")
    prerequisites.skip_all("multimachine", (ByHand, Ssh), reason)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "probe-graph":
        probe_graph()
    elif len(sys.argv) > 1 and sys.argv[1] == "wait-master":
        sys.exit(wait_for_master(15.0))
    elif len(sys.argv) > 1 and sys.argv[1] == "probe-connect":
        probe_connect(sys.argv[2:])
    else:
        # SIGTERM (a killed run) ends through the finally blocks, which remove the namespaces.
        os.environ["PATH"] = "/usr/sbin:/sbin:/usr/bin:" + os.environ.get("PATH", "")  # ip
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
        run_as_root_or_skip()
        import rosunit
        # Both cases (ByHand, then Ssh), or one: --only Ssh
        only = sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv else None
        rosunit.unitrun(PKG, "multimachine", "__main__" + ("." + only if only else ""))
        for case in (ByHand, Ssh):  # exits 1 above on a failure: logs only of failed runs
            if getattr(case, "workdir", None):
                shutil.rmtree(case.workdir, ignore_errors=True)
