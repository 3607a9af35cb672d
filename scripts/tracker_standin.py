#!/usr/bin/python3
"""A stand-in for a tracker's ROS driver, fed by the simulator: what a real driver would publish.

It reads the simulated tracker's frames (`simulated_tracker/tip_positions`, the world frame, m)
and republishes every sensor as an NDI Aurora driver does: in the field generator's frame
`~tracker_frame`, which sits at `~world_from_tracker` (unknown to the rest of the pipeline: the
calibration finds it), in `~units`, with the frame's stamp, as
- `~output: tf`: a tf frame per sensor, `<~sensor_prefix><i>`, child of `~tracker_frame`;
- `pose`: a geometry_msgs/PoseStamped per sensor on `<~sensor_prefix><i>`;
- `pose_array`: one geometry_msgs/PoseArray on `tracker/pose_array`.
A sensor the simulator marks invalid is left out (tf, pose) or NaN (pose_array), as drivers do.
Sensors have the tracker frame's orientation and sit at the tips (no offset). `~num_sensors`
(default 3): the pose topics advertised at start.
"""
import math

import rospy
import tf2_ros
from continuum_navigation.msg import TipPositions
from geometry_msgs.msg import Pose, PoseArray, PoseStamped, Quaternion, TransformStamped

SCALE = {"m": 1.0, "mm": 1000.0}


def quaternion_matrix(x, y, z, w):
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


class TrackerStandIn(object):
    def __init__(self):
        self.output = rospy.get_param("~output", "tf")
        self.frame = rospy.get_param("~tracker_frame", "aurora")
        self.prefix = rospy.get_param("~sensor_prefix", "aurora_sensor_")
        self.scale = SCALE[rospy.get_param("~units", "mm")]
        registration = rospy.get_param("~world_from_tracker")
        x, y, z, w = registration["rotation"]
        norm = math.sqrt(x * x + y * y + z * z + w * w)
        self.rotation = quaternion_matrix(x / norm, y / norm, z / norm, w / norm)
        self.translation = registration["translation"]
        self.broadcaster = tf2_ros.TransformBroadcaster()
        # Created before the first frame: a subscriber connects before the first message.
        self.publishers = {}
        if self.output == "pose":
            for i in range(rospy.get_param("~num_sensors", 3)):
                name = "%s%d" % (self.prefix, i)
                self.publishers[name] = rospy.Publisher(name, PoseStamped, queue_size=100)
        self.array_publisher = rospy.Publisher("tracker/pose_array", PoseArray, queue_size=100)
        rospy.Subscriber("simulated_tracker/tip_positions", TipPositions, self.on_frame,
                         queue_size=100, tcp_nodelay=True)

    def to_tracker(self, p):
        """tracker <- world: R^T (p - t), in the driver's units."""
        d = [p.x - self.translation[0], p.y - self.translation[1], p.z - self.translation[2]]
        return [self.scale * sum(self.rotation[r][c] * d[r] for r in range(3)) for c in range(3)]

    def on_frame(self, msg):
        header = rospy.Header(stamp=msg.header.stamp, frame_id=self.frame)
        poses = []
        transforms = []
        for i, (p, valid) in enumerate(zip(msg.positions, msg.valid)):
            pose = Pose(orientation=Quaternion(0.0, 0.0, 0.0, 1.0))
            if valid:
                pose.position.x, pose.position.y, pose.position.z = self.to_tracker(p)
            else:
                pose.position.x = pose.position.y = pose.position.z = float("nan")
            poses.append(pose)
            if not valid:
                continue
            name = "%s%d" % (self.prefix, i)
            if self.output == "pose" and name in self.publishers:
                self.publishers[name].publish(PoseStamped(header=header, pose=pose))
            t = TransformStamped(header=header, child_frame_id=name)
            t.transform.translation.x = pose.position.x
            t.transform.translation.y = pose.position.y
            t.transform.translation.z = pose.position.z
            t.transform.rotation = pose.orientation
            transforms.append(t)
        if self.output == "tf" and transforms:
            self.broadcaster.sendTransform(transforms)
        if self.output == "pose_array":
            self.array_publisher.publish(PoseArray(header=header, poses=poses))


if __name__ == "__main__":
    rospy.init_node("tracker_standin")
    TrackerStandIn()
    rospy.spin()
