#!/usr/bin/python3
"""rostest node: record then replay keeps every message.

1. Runs launch/avoidance_middle.launch (rviz off, simulated time, speed 0, ~duration seconds)
   with record:= on this test's master and waits for it to end (the plant is required).
2. Checks the bag: the pipeline's topics are there, and their header sequence numbers have no
   gap (the recorder missed nothing while it was recording).
3. Plays the bag with scripts/play_bag.py (as replay.launch does) and counts, per topic, the
   messages that come from the player: every topic's count equals the bag's.
"""
import os
import shutil
import subprocess
import tempfile
import threading
import time
import unittest

import rosbag
import rosgraph_msgs.msg
import rospy
import rostest
from scenario_bag import record_scenario

PKG = "continuum_navigation"
HERE = os.path.dirname(os.path.abspath(__file__))
PLAY_BAG = os.path.join(HERE, "..", "..", "scripts", "play_bag.py")
PLAYER = "record_replay_player"
PIPELINE = ["/tracker/tip_positions", "/estimated_state", "/tendon_velocity", "/true_state",
            "/obstacles", "/tf"]


class Counter(object):
    """Counts the messages of one topic published by the player (not by anyone else)."""

    def __init__(self, topic, log_topic):
        self.count = 0
        self.lock = threading.Lock()
        self.log_topic = log_topic
        msg_class = rosgraph_msgs.msg.Log if log_topic else rospy.AnyMsg
        self.subscriber = rospy.Subscriber(topic, msg_class, self.callback, queue_size=10000,
                                           tcp_nodelay=True)

    def callback(self, msg):
        if msg._connection_header.get("callerid") != "/" + PLAYER:
            return
        # The player's own log lines also go to /rosout; the bag's carry the recorded node names.
        if self.log_topic and msg.name == "/" + PLAYER:
            return
        with self.lock:
            self.count += 1


class RecordReplayTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("record_replay_test")
        cls.directory = tempfile.mkdtemp(prefix="record_replay_")
        cls.bag_path = os.path.join(cls.directory, "run.bag")
        duration = rospy.get_param("~duration", 3.0)
        record_scenario(cls.bag_path, duration)
        with rosbag.Bag(cls.bag_path) as bag:
            info = bag.get_type_and_topic_info().topics
            cls.recorded = {t: info[t].message_count for t in info if t != "/clock"}
            cls.gaps = {}
            for topic in ["/tracker/tip_positions", "/estimated_state", "/tendon_velocity"]:
                seqs = [m.header.seq for _, m, _ in bag.read_messages(topics=[topic])]
                cls.gaps[topic] = [(a, b) for a, b in zip(seqs, seqs[1:]) if b != a + 1]
        print("recorded: %s" % cls.recorded)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.directory, ignore_errors=True)

    def test_recording_complete(self):
        for topic in PIPELINE:
            self.assertIn(topic, self.recorded, "topic %s not recorded" % topic)
        # 40 Hz over at least half the simulated duration.
        self.assertGreater(self.recorded["/tracker/tip_positions"],
                           0.5 * 40 * rospy.get_param("~duration", 3.0))
        for topic, gaps in self.gaps.items():
            self.assertEqual(gaps, [], "%s: sequence gaps %s" % (topic, gaps[:5]))

    def test_replay_keeps_every_message(self):
        counters = {t: Counter(t, t == "/rosout") for t in self.recorded}
        player = subprocess.Popen(
            [PLAY_BAG, self.bag_path, "--quiet", "--rate", str(rospy.get_param("~rate", 2.0)),
             "--delay", "0.05", "--wait-for-subscribers", "__name:=" + PLAYER],
            stdout=subprocess.DEVNULL)
        self.assertEqual(player.wait(timeout=60), 0)
        # Let the last messages through, until every count stops changing.
        previous = None
        for _ in range(50):
            time.sleep(0.2)
            current = {t: c.count for t, c in counters.items()}
            if current == previous:
                break
            previous = current
        replayed = {t: c.count for t, c in counters.items()}
        for c in counters.values():
            c.subscriber.unregister()
        print("replayed: %s" % replayed)
        self.assertEqual(replayed, self.recorded)


if __name__ == "__main__":
    rostest.rosrun(PKG, "record_replay", RecordReplayTest)
