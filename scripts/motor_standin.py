#!/usr/bin/python3
"""A stand-in for a ros_control arm, fed by the simulator: what a real motor driver would do.

It takes the motor velocities a JointGroupVelocityController would receive
(`joint_group_velocity_controller/command`, std_msgs/Float64MultiArray [rad/s], one per
tendon), turns them into the tendon rates its motors drive (v = s r omega / g, the
transmission of the actuator bridge's YAML, loaded into this node's namespace too) and sends
those to the simulated plant (`plant/tendon_velocity`, stamped with the current ROS time, so a
lock-step plant takes them as the command of its current frame). It publishes the motors'
positions as `joint_states` (theta = theta_0 + s g l / r from the plant's `true_state`: perfect
encoders), stamped like the state.
"""
import rospy
from continuum_navigation.msg import TendonState, TendonVelocity
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray


class MotorStandIn(object):
    def __init__(self):
        radius = rospy.get_param("~pulley_radius", 0.01)
        gear = rospy.get_param("~gear_ratio", 1.0)
        self.tendons = []
        for t in rospy.get_param("~tendons"):
            self.tendons.append((t["joint"], t.get("pulley_radius", radius),
                                 t.get("gear_ratio", gear), t.get("sign", 1.0),
                                 t.get("zero_position", 0.0)))
        self.plant = rospy.Publisher("plant/tendon_velocity", TendonVelocity, queue_size=100,
                                     tcp_nodelay=True)
        self.joints = rospy.Publisher("joint_states", JointState, queue_size=100,
                                      tcp_nodelay=True)
        rospy.Subscriber(rospy.get_param("~command_topic",
                                         "joint_group_velocity_controller/command"),
                         Float64MultiArray, self.on_command, queue_size=100, tcp_nodelay=True)
        rospy.Subscriber("true_state", TendonState, self.on_state, queue_size=100,
                         tcp_nodelay=True)

    def on_command(self, msg):
        if len(msg.data) != len(self.tendons):
            rospy.logwarn_throttle(1.0, "motor stand-in: %d motor velocities for %d motors"
                                   % (len(msg.data), len(self.tendons)))
            return
        rates = [s * r * omega / g for omega, (_, r, g, s, _) in zip(msg.data, self.tendons)]
        self.plant.publish(TendonVelocity(header=rospy.Header(stamp=rospy.Time.now()),
                                          velocities=rates, gate=1.0))

    def on_state(self, msg):
        positions = [zero + s * g * l / r
                     for l, (_, r, g, s, zero) in zip(msg.deviations, self.tendons)]
        self.joints.publish(JointState(header=rospy.Header(stamp=msg.header.stamp),
                                       name=[t[0] for t in self.tendons], position=positions))


if __name__ == "__main__":
    rospy.init_node("motor_standin")
    MotorStandIn()
    rospy.spin()
