"""Test helper: records a short scenario run to a bag with the scenario launch file's record:=."""
import subprocess

PKG = "continuum_navigation"


def record_scenario(bag_path, duration, launch_file="avoidance_middle.launch", speed=1.0):
    """Runs launch_file headless in simulated time (lock step, at `speed` x real time) for
    `duration` [s] of simulated time, recording every topic to bag_path; returns when the run
    has ended. Real-time pace: rosbag record subscribes to each topic a little after start, and
    at full speed a short run would be over before it has subscribed to all of them."""
    subprocess.check_call(
        ["roslaunch", PKG, launch_file, "rviz:=false", "sim_time:=true", "speed:=%g" % speed,
         "duration:=%g" % duration, "output:=log", "record:=" + bag_path],
        stdout=subprocess.DEVNULL, timeout=60)
