#!/usr/bin/python3
"""Plays a bag with `rosbag play --clock`, leaving out the bag's own /clock.

A bag recorded with `rosbag record --all` under use_sim_time holds the simulator's /clock. Played
back next to the player's --clock, the two interleave slightly out of order and the clock jumps
back, which makes tf listeners (rviz) clear their buffers. So every topic but /clock is played.

Usage: play_bag.py BAG [rosbag play options, e.g. --rate 2 --loop --start 5 --duration 1]
"""
import os
import sys

import rosbag


def main(argv):
    # ROS remappings (__name:=, __log:= from roslaunch) go on to the player node itself; they
    # must stay out of the way of --topics, which takes every argument after it.
    remaps = [a for a in argv[1:] if ":=" in a]
    args = [a for a in argv[1:] if ":=" not in a]
    if not args or args[0].startswith("-"):
        sys.stderr.write(__doc__)
        return 2
    bag_path, options = os.path.expanduser(args[0]), args[1:]
    if not os.path.isfile(bag_path):
        sys.stderr.write("play_bag.py: bag '%s' does not exist\n" % bag_path)
        return 1
    with rosbag.Bag(bag_path) as bag:
        topics = sorted(t for t in bag.get_type_and_topic_info().topics if t != "/clock")
    if not topics:
        sys.stderr.write("play_bag.py: bag '%s' holds no topic besides /clock\n" % bag_path)
        return 1
    command = ["rosbag", "play", "--clock"] + options + remaps + [bag_path, "--topics"] + topics
    os.execvp(command[0], command)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
