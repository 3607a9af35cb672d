#!/usr/bin/python3
"""Speed of the three-node pipeline (docs/benchmarks_ros.md): latency, simulated-time speed-up,
CPU and memory per node.

  scripts/benchmark_ros.py realtime [--window 30] [--warmup 5]
      Runs avoidance_middle.launch at 40 Hz in wall-clock time (sim_time:=false, no rviz) and
      measures over --window seconds:
      * latency: wall-clock receipt of /tendon_velocity minus wall-clock receipt of the
        /tracker/tip_positions message with the same header stamp (the estimator stamps its
        estimate, and the controller its command, with the tracker frame's stamp), both taken in
        this probe's C-level receive path (rospy, TCP_NODELAY): it is the time from the tracker
        message reaching a subscriber to the command reaching one, so estimator + controller +
        two transports;
      * loop latency: the plant simulator's own ~loop_latency, the wall time from its publication
        of a tracker frame to its receipt of the command that answers it (estimator + controller
        + both hops to and from the plant), measured inside the plant, so this probe's own
        scheduling is not in it;
      * CPU: utime + stime of /proc/<pid>/stat of each node over the window / window length;
      * memory: VmRSS of /proc/<pid>/status sampled every 0.5 s (maximum) and VmHWM at the end.
  scripts/benchmark_ros.py fast [--duration 120] [--no-probe]
      Runs the same scenario in simulated time as fast as possible (sim_time:=true speed:=0) and
      checks end to end with this probe: the tracker frames' header seq has no gap and every
      frame's stamp comes back on a command (the estimator stamps its estimate, the controller
      its command, with the frame's stamp); the plant's own count of steps without a command is
      printed too. Speed-up = simulated time between the first and last command / wall time
      between their receipt by this probe, which reads only the messages' headers and not
      /clock (Probe raw). With --no-probe nothing subscribes: the speed-up and the steps
      without a command are the plant's own (its closing line), without the probe's cost (a
      Python subscriber to two messages per step).

Options of both modes:
  --load N          N busy-loop processes (nice 0) compete for the cores during the run, to
                    measure under a known load instead of whatever else the machine is doing;
  --realtime-priority P
                    start the three nodes with SCHED_FIFO priority P (the launch files'
                    node_prefix:="chrt -f P"; needs root or CAP_SYS_NICE) and run this probe at
                    the same priority, so that its receive timestamps are not delayed by the load;
  --nodelet         the three nodes as nodelets of one manager (nodelet:=true): CPU and memory
                    are the manager process's, all three together;
  --worker-threads  with --nodelet, the nodelets on the manager's worker threads
                    (nodelet_shared_thread:=false) instead of the one thread they share.

Each run uses its own ROS master on a free port. Results are printed as JSON (one line, prefix
RESULT) and a readable summary.
"""
import argparse
import json
import os
import re
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import xmlrpc.client

os.environ["PATH"] = "/usr/bin:" + os.environ.get("PATH", "")

NODES = ["/plant_simulator", "/pose_estimator", "/avoidance_controller"]
# With --nodelet the three run in this one process (the loaders of NODES only wait on a bond).
MANAGER = ["/continuum_navigation_manager"]
PKG = "continuum_navigation"
CLOCK_TICK = os.sysconf("SC_CLK_TCK")
PAGE = os.sysconf("SC_PAGE_SIZE")


def free_port():
    s = socket.socket()
    s.bind(("", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def start_pipeline(options, args, log_path):
    """roslaunch of the scenario on a fresh master; returns the Popen."""
    if options.realtime_priority:
        args = args + ["node_prefix:=chrt -f %d" % options.realtime_priority]
    args = args + list(options.launch_arg)
    if options.nodelet:
        args = args + ["nodelet:=true"]
        if options.worker_threads:
            args = args + ["nodelet_shared_thread:=false"]
    port = free_port()
    os.environ["ROS_MASTER_URI"] = "http://localhost:%d" % port
    os.environ["ROS_HOSTNAME"] = "localhost"
    log = open(log_path, "w")
    process = subprocess.Popen(["roslaunch", "--port", str(port), PKG, "avoidance_middle.launch",
                                "rviz:=false", "output:=screen"] + args,
                               stdout=log, stderr=subprocess.STDOUT)
    return process


def wait_for_master(timeout=30.0):
    import rosgraph
    deadline = time.time() + timeout
    while time.time() < deadline:
        if rosgraph.is_master_online():
            return
        time.sleep(0.2)
    raise RuntimeError("no ROS master came up")


def node_pid(name, timeout=30.0):
    import rosgraph
    master = rosgraph.Master("/benchmark")
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            code, _, pid = xmlrpc.client.ServerProxy(master.lookupNode(name)).getPid("/benchmark")
            if code == 1:
                return int(pid)
        except (rosgraph.MasterError, OSError):  # node not registered yet
            pass
        time.sleep(0.2)
    raise RuntimeError("node %s did not come up" % name)


def cpu_seconds(pid):
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / float(CLOCK_TICK)  # utime, stime


def status_kib(pid, key):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return 0


def percentile(values, p):
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    k = min(len(ordered) - 1, max(0, int(round(p / 100.0 * (len(ordered) - 1)))))
    return ordered[k]


def header_of(raw):
    """(seq, stamp [ns]) of a serialised message that begins with its std_msgs/Header."""
    seq, secs, nsecs = struct.unpack_from("<III", raw._buff)
    return seq, secs * 1000000000 + nsecs


class Probe(object):
    """Wall-clock receipt times of tracker frames and commands, keyed by header stamp.

    raw: subscribe as rospy.AnyMsg and read only the headers (no deserialisation of the
    messages' arrays in Python), and drop rospy's own /clock subscription (this probe reads wall
    time only): in lock step that is two messages less of Python work per step on the cores the
    pipeline runs on."""

    def __init__(self, tracker=True, raw=False, loop_latency=False, commands=True):
        import rospy
        from continuum_navigation.msg import TendonVelocity, TipPositions
        if raw:
            import rospy.impl.simtime
            if rospy.impl.simtime._clock_sub is not None:
                rospy.impl.simtime._clock_sub.unregister()
            TendonVelocity = TipPositions = rospy.AnyMsg
        self.raw = raw
        self.lock = threading.Lock()
        self.tracker = {}
        self.command = {}
        self.tracker_seqs = []  # (seq, stamp [ns]) of every frame received
        self.command_stamps = []
        self.recording = False
        self.first_command = None  # (wall, stamp)
        self.last_command = None
        self.commands = 0
        self.loop_latencies = []  # [s], the plant's ~loop_latency while recording
        self.subscribers = []
        if commands:
            self.subscribers.append(rospy.Subscriber("/tendon_velocity", TendonVelocity,
                                                     self.on_command, queue_size=100000,
                                                     tcp_nodelay=True))
        if tracker:
            self.subscribers.append(rospy.Subscriber("/tracker/tip_positions", TipPositions,
                                                     self.on_tracker, queue_size=1000,
                                                     tcp_nodelay=True))
        if loop_latency:
            from std_msgs.msg import Float64
            self.subscribers.append(rospy.Subscriber("/plant_simulator/loop_latency", Float64,
                                                     self.on_loop_latency, queue_size=1000))

    def header(self, msg):
        if self.raw:
            return header_of(msg)
        return msg.header.seq, msg.header.stamp.to_nsec()

    def on_tracker(self, msg):
        now = time.perf_counter()
        seq, stamp = self.header(msg)
        self.tracker_seqs.append((seq, stamp))
        if self.recording:
            with self.lock:
                self.tracker[stamp] = now

    def on_command(self, msg):
        now = time.perf_counter()
        _, stamp_ns = self.header(msg)
        stamp = 1e-9 * stamp_ns
        with self.lock:
            if self.recording:
                self.command[stamp_ns] = now
            if self.first_command is None:
                self.first_command = (now, stamp)
            self.last_command = (now, stamp)
            self.commands += 1
            self.command_stamps.append(stamp_ns)

    def on_loop_latency(self, msg):
        if self.recording:
            with self.lock:
                self.loop_latencies.append(msg.data)

    def latencies_ms(self):
        with self.lock:
            return [1e3 * (self.command[s] - self.tracker[s]) for s in self.tracker
                    if s in self.command]


def realtime(options):
    import rospy
    log = tempfile.NamedTemporaryFile(prefix="benchmark_realtime_", suffix=".log", delete=False)
    total = options.warmup + options.window + 5.0
    launch = start_pipeline(options, ["sim_time:=false", "duration:=%g" % total], log.name)
    try:
        wait_for_master()
        probe_priority(options)
        rospy.init_node("benchmark", anonymous=False, disable_signals=True)
        nodes = MANAGER if options.nodelet else NODES
        pids = {name: node_pid(name) for name in nodes}
        # --no-probe: only the plant's loop latency, which arrives after the loop it measures.
        probe = Probe(tracker=not options.no_probe, commands=not options.no_probe,
                      loop_latency=True)
        time.sleep(options.warmup)
        cpu0 = {n: cpu_seconds(p) for n, p in pids.items()}
        wall0 = time.perf_counter()
        probe.recording = True
        rss = {n: 0 for n in pids}
        while time.perf_counter() - wall0 < options.window:
            for n, p in pids.items():
                rss[n] = max(rss[n], status_kib(p, "VmRSS"))
            time.sleep(0.5)
        probe.recording = False
        wall = time.perf_counter() - wall0
        cpu = {n: 100.0 * (cpu_seconds(p) - cpu0[n]) / wall for n, p in pids.items()}
        hwm = {n: status_kib(p, "VmHWM") for n, p in pids.items()}
        latencies = probe.latencies_ms()
        with probe.lock:
            loop = [1e3 * v for v in probe.loop_latencies]
        tracker_rate = len(probe.tracker) / wall
    finally:
        launch.send_signal(subprocess.signal.SIGINT)
        launch.wait(timeout=30)
    result = {
        "mode": "realtime", "window_s": round(wall, 2), "tracker_rate_hz": round(tracker_rate, 2),
        "latency_samples": len(latencies),
        "latency_ms": {"p50": percentile(latencies, 50), "p90": percentile(latencies, 90),
                       "p99": percentile(latencies, 99), "max": max(latencies or [float("nan")]),
                       "share_within_2ms": (sum(1 for v in latencies if v <= 2.0) /
                                            float(max(1, len(latencies))))},
        "loop_latency_samples": len(loop),
        "loop_latency_ms": {"p50": percentile(loop, 50), "p90": percentile(loop, 90),
                            "p99": percentile(loop, 99), "max": max(loop or [float("nan")]),
                            "share_within_2ms": (sum(1 for v in loop if v <= 2.0) /
                                                 float(max(1, len(loop))))},
        "cpu_percent": cpu, "rss_max_mib": {n: v / 1024.0 for n, v in rss.items()},
        "hwm_mib": {n: v / 1024.0 for n, v in hwm.items()}, "log": log.name}
    print("tracker frames: %.2f Hz over %.1f s; latency tracker -> command [ms]: p50 %.3f  p90 "
          "%.3f  p99 %.3f  max %.3f (%d pairs, %.1f %% within 2 ms)" % (
              tracker_rate, wall, result["latency_ms"]["p50"], result["latency_ms"]["p90"],
              result["latency_ms"]["p99"], result["latency_ms"]["max"], len(latencies),
              100.0 * result["latency_ms"]["share_within_2ms"]))
    print("loop latency, the plant's (frame published -> its command received) [ms]: p50 %.3f  "
          "p90 %.3f  p99 %.3f  max %.3f (%d commands, %.1f %% within 2 ms)" % (
              result["loop_latency_ms"]["p50"], result["loop_latency_ms"]["p90"],
              result["loop_latency_ms"]["p99"], result["loop_latency_ms"]["max"], len(loop),
              100.0 * result["loop_latency_ms"]["share_within_2ms"]))
    for n in nodes:
        print("%-22s CPU %5.2f %% of one core  RSS max %6.1f MiB  (VmHWM %6.1f MiB)" % (
            n, cpu[n], rss[n] / 1024.0, hwm[n] / 1024.0))
    return result


def plant_summary(log_path):
    """The plant simulator's closing line from the launch log, and its numbers."""
    line = None
    with open(log_path) as f:
        for text in f:
            if "steps without a command" in text:
                line = text.strip().split("]: ", 1)[-1].replace("\x1b[0m", "")
    if line is None:
        return None, {}
    found = re.search(r"finished after ([0-9.]+) s \((\d+) steps\) in ([0-9.]+) s wall .*"
                      r", (\d+) steps without a command", line)
    if not found:
        return line, {}
    simulated, steps, wall, missed = found.groups()
    numbers = {"simulated_s": float(simulated), "steps": int(steps), "wall_s": float(wall),
               "steps_without_command": int(missed)}
    loop = re.search(r"loop latency .* p50 ([0-9.]+) ms, p99 ([0-9.]+) ms, max ([0-9.]+) ms", line)
    if loop:
        numbers["loop_latency_ms"] = {"p50": float(loop.group(1)), "p99": float(loop.group(2)),
                                      "max": float(loop.group(3))}
    return line, numbers


def fast(options):
    log = tempfile.NamedTemporaryFile(prefix="benchmark_fast_", suffix=".log", delete=False)
    launch = start_pipeline(
        options, ["sim_time:=true", "speed:=0", "duration:=%g" % options.duration], log.name)
    probe = None
    try:
        wait_for_master()
        if not options.no_probe:
            import rospy
            probe_priority(options)
            rospy.init_node("benchmark", anonymous=False, disable_signals=True)
            probe = Probe(raw=True)
        launch.wait(timeout=600)
    finally:
        if launch.poll() is None:
            launch.send_signal(subprocess.signal.SIGINT)
            launch.wait(timeout=30)
    plant, numbers = plant_summary(log.name)
    if probe is None:
        # The plant's own account: its wall time, and every step that waited out the lock-step
        # timeout instead of receiving its command.
        wall, simulated = numbers.get("wall_s", float("nan")), numbers.get("simulated_s", 0.0)
        result = {"mode": "fast", "probe": False, "simulated_s": simulated, "wall_s": wall,
                  "speedup": simulated / wall if wall > 0 else float("nan"),
                  "steps_without_command": numbers.get("steps_without_command"),
                  "loop_latency_ms": numbers.get("loop_latency_ms"),
                  "plant_summary": plant, "log": log.name}
        print("simulated %.1f s in %.2f s wall (the plant's clock): %.1fx real time; %s steps "
              "without a command" % (simulated, wall, result["speedup"],
                                     result["steps_without_command"]))
        print("plant: %s" % plant)
        return result
    wall = probe.last_command[0] - probe.first_command[0]
    simulated = probe.last_command[1] - probe.first_command[1]
    # End to end: every tracker frame this probe saw (seq without a gap) has its command (same
    # stamp), from the first frame it saw to the last one of the run (which has no command).
    seqs = [q for q, _ in probe.tracker_seqs]
    gaps = sum(1 for a, b in zip(seqs, seqs[1:]) if b != a + 1)
    commands = set(probe.command_stamps)
    without = sum(1 for _, stamp in probe.tracker_seqs[:-1] if stamp not in commands)
    result = {"mode": "fast", "probe": True, "simulated_s": round(simulated, 3),
              "wall_s": round(wall, 3),
              "speedup": simulated / wall if wall > 0 else float("nan"),
              "tracker_frames": len(seqs), "tracker_seq_gaps": gaps, "commands": probe.commands,
              "frames_without_command": without,
              "steps_without_command": numbers.get("steps_without_command"),
              "plant_summary": plant, "log": log.name}
    print("simulated %.1f s in %.2f s wall: %.1fx real time; %d tracker frames (%d seq gaps), "
          "%d commands, %d frames without their command" % (
              simulated, wall, result["speedup"], len(seqs), gaps, probe.commands, without))
    print("plant: %s" % plant)
    return result


def normal_priority():
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))


def probe_priority(options):
    """The probe's receive threads (created by rospy.init_node) at the nodes' priority."""
    if options.realtime_priority:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(options.realtime_priority))


def start_load(count):
    """count busy-loop processes at normal priority (killed by stop_load)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"],
                             preexec_fn=normal_priority) for _ in range(count)]


def stop_load(processes):
    for p in processes:
        p.kill()
        p.wait()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="mode", required=True)
    rt = sub.add_parser("realtime")
    rt.add_argument("--window", type=float, default=30.0, help="measurement window [s]")
    rt.add_argument("--warmup", type=float, default=5.0, help="wait before measuring [s]")
    fa = sub.add_parser("fast")
    fa.add_argument("--duration", type=float, default=120.0, help="simulated duration [s]")
    fa.add_argument("--no-probe", action="store_true",
                    help="no probe subscribed: the speed-up and the steps without a command "
                         "from the plant simulator's own closing line")
    rt.add_argument("--no-probe", action="store_true",
                    help="the probe subscribes to the plant's loop latency only, not to the "
                         "tracker frames and commands: its own wake-ups do not compete with "
                         "the loop it measures")
    for p in (rt, fa):
        p.add_argument("--load", type=int, default=0, help="busy-loop processes during the run")
        p.add_argument("--realtime-priority", type=int, default=0,
                       help="SCHED_FIFO priority of the nodes and the probe (0 = normal)")
        p.add_argument("--nodelet", action="store_true",
                       help="the three nodes as nodelets of one manager (nodelet:=true); CPU "
                            "and memory are then the manager's, all three together")
        p.add_argument("--worker-threads", action="store_true",
                       help="with --nodelet: the manager's worker threads, not the shared thread")
        p.add_argument("--launch-arg", action="append", default=[], metavar="NAME:=VALUE",
                       help="an argument of avoidance_middle.launch (repeatable), e.g. "
                            "process_noise_modes:=1")
    options = parser.parse_args()
    if options.worker_threads and not options.nodelet:
        parser.error("--worker-threads needs --nodelet")
    if options.realtime_priority:
        # Fails here, before anything starts, without the privilege; the probe takes the priority
        # only after roslaunch and the load have started (children inherit the policy).
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(options.realtime_priority))
        normal_priority()
    load = os.getloadavg()
    load_processes = start_load(options.load)
    try:
        result = realtime(options) if options.mode == "realtime" else fast(options)
    finally:
        stop_load(load_processes)
    result["load_processes"] = options.load
    result["realtime_priority"] = options.realtime_priority
    result["nodelet"] = options.nodelet
    result["worker_threads"] = options.worker_threads
    result["loadavg_before"] = load
    result["loadavg_after"] = os.getloadavg()
    result["command"] = " ".join(["scripts/benchmark_ros.py"] + sys.argv[1:])
    print("RESULT " + json.dumps(result))


if __name__ == "__main__":
    main()
