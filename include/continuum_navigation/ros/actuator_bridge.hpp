/**
 * @file actuator_bridge.hpp
 * @brief ROS node: the controller's `tendon_velocity` as motor velocity commands for a motor
 *        driver (a ros_control JointGroupVelocityController's Float64MultiArray, or one Float64
 *        topic per joint), and the motors' `joint_states` as the arm's measured tendon
 *        deviations (`measured_state`). docs/hardware.md.
 *
 * A TendonTransmission per tendon (pulley radius, gear ratio, sign, velocity limit, the motor
 * position of the straight arm) does the arithmetic; a command beyond a motor's limit is scaled
 * as a whole. Without a fresh command (older than `~command_timeout`, ROS time) the bridge
 * sends zero velocities at `~rate`, since a velocity controller keeps its last command.
 */
#pragma once

#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/ros/parameters.hpp"
#include "continuum_navigation/tendon_transmission.hpp"

#include <continuum_navigation/TendonVelocity.h>

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>

#include <memory>
#include <string>
#include <tuple>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

class ActuatorBridge {
 public:
  /// Where the motor commands go (`~output`).
  enum class Output { kGroup, kPerJoint };

  /// @throws ParameterError on a bad parameter.
  ActuatorBridge(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle);

 private:
  void loadTendons(const ParameterReader& reader, int num_tendons);
  void onCommand(const TendonVelocity::ConstPtr& msg);
  void onJointState(const sensor_msgs::JointState::ConstPtr& msg);
  /// Zero commands while the controller's are stale; diagnostics.
  void onTimer(const ros::TimerEvent& event);
  void sendMotorVelocities(const Eigen::VectorXd& omega);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);

  ros::NodeHandle node_handle_;
  ros::NodeHandle private_node_handle_;
  Output output_ = Output::kGroup;
  std::string world_frame_ = "world";
  double command_timeout_ = 0.1;      // [s] ROS time
  double joint_state_timeout_ = 0.1;  // [s] ROS time without joint states: WARN
  bool zero_at_start_ = false;        // the first joint state is the straight arm
  std::vector<std::string> joints_;   // per tendon, segment-major
  std::unique_ptr<TendonTransmission> transmission_;
  std::unique_ptr<Kinematics> kinematics_;

  ros::Publisher group_publisher_;
  std::vector<ros::Publisher> joint_publishers_;
  ros::Publisher state_publisher_;
  ros::Subscriber command_subscriber_;
  ros::Subscriber joint_state_subscriber_;
  ros::Timer timer_;
  diagnostic_updater::Updater updater_;

  ros::Time command_time_;       // ROS time the last valid command arrived (zero: none)
  ros::Time joint_state_time_;   // ROS time the last complete joint state arrived
  bool zeroed_ = false;          // zero_at_start: the zeros are set
  bool holding_ = true;          // zero commands are being sent
  double last_scale_ = 1.0;      // of the last command (1: within every motor's limit)
  long commands_ = 0;
  long rejected_commands_ = 0;
  long scaled_commands_ = 0;
  long timeouts_ = 0;
  long incomplete_joint_states_ = 0;
  std::string missing_joint_;    // a configured joint the last joint state lacked
  std::tuple<bool, bool, bool> reported_{true, false, false};  // holding, scaled, no state
};

}  // namespace ros_glue
}  // namespace continuum_navigation
