#include "continuum_navigation/ros/actuator_bridge.hpp"

#include "continuum_navigation/ros/conversions.hpp"
#include "continuum_navigation/ros/diagnostics.hpp"
#include "continuum_navigation/validation.hpp"

#include <continuum_navigation/TendonState.h>

#include <std_msgs/Float64.h>
#include <std_msgs/Float64MultiArray.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <unordered_map>

namespace continuum_navigation {
namespace ros_glue {
namespace {

/// A number field of a tendon entry, or the node-wide default.
double field(XmlRpc::XmlRpcValue& entry, const char* key, double fallback,
             const std::string& name) {
  return entry.hasMember(key) ? numberValue(entry[key], name + "/" + key) : fallback;
}

}  // namespace

ActuatorBridge::ActuatorBridge(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle)
    : node_handle_(node_handle),
      private_node_handle_(private_node_handle),
      updater_(node_handle, private_node_handle) {
  const ParameterReader reader(private_node_handle_);
  const ManipulatorParameters manipulator = loadManipulatorParameters(reader);
  std::string output = "group";
  std::string command_topic = "joint_group_velocity_controller/command";
  double rate = 50.0;
  reader.get("output", &output);
  reader.get("command_topic", &command_topic);
  reader.get("world_frame", &world_frame_);
  reader.get("command_timeout", &command_timeout_);
  reader.get("joint_state_timeout", &joint_state_timeout_);
  reader.get("zero_at_start", &zero_at_start_);
  reader.get("rate", &rate);
  if (output != "group" && output != "per_joint") {
    throw ParameterError("parameter " + reader.resolve("output") + " = '" + output +
                         "' is not one of 'group', 'per_joint'");
  }
  output_ = output == "group" ? Output::kGroup : Output::kPerJoint;
  validateParameters(reader, [&] {
    using namespace validation;
    requirePositive(reader.resolve("command_timeout"), command_timeout_);
    requirePositive(reader.resolve("joint_state_timeout"), joint_state_timeout_);
    requireInRange(reader.resolve("rate"), rate, 0.1, 10000.0);
  });
  kinematics_ = std::make_unique<Kinematics>(manipulator);
  loadTendons(reader, kinematics_->stateSize());
  const std::uint32_t queue_size = loadQueueSize(reader);
  reader.declare("diagnostic_period");  // read by diagnostic_updater
  reader.refuseUnknown();

  if (output_ == Output::kGroup) {
    group_publisher_ = node_handle_.advertise<std_msgs::Float64MultiArray>(command_topic, 1);
  }
  state_publisher_ = node_handle_.advertise<TendonState>("measured_state", queue_size);
  command_subscriber_ =
      node_handle_.subscribe("tendon_velocity", queue_size, &ActuatorBridge::onCommand, this,
                             ros::TransportHints().tcpNoDelay());
  joint_state_subscriber_ =
      node_handle_.subscribe("joint_states", queue_size, &ActuatorBridge::onJointState, this,
                             ros::TransportHints().tcpNoDelay());
  updater_.setHardwareID("motors");
  updater_.add("actuator bridge", this, &ActuatorBridge::diagnose);
  timer_ = node_handle_.createTimer(ros::Duration(1.0 / rate), &ActuatorBridge::onTimer, this);
  ROS_INFO("actuator bridge: %d tendons to %s", transmission_->size(),
           output_ == Output::kGroup ? command_topic.c_str() : "one topic per joint");
}

void ActuatorBridge::loadTendons(const ParameterReader& reader, int num_tendons) {
  TendonDrive fallback;
  reader.get("pulley_radius", &fallback.pulley_radius);
  reader.get("gear_ratio", &fallback.gear_ratio);
  reader.get("velocity_limit", &fallback.velocity_limit);
  XmlRpc::XmlRpcValue raw;
  const std::string list = reader.resolve("tendons");
  if (!reader.getRaw("tendons", &raw) || raw.getType() != XmlRpc::XmlRpcValue::TypeArray ||
      raw.size() != num_tendons) {
    throw ParameterError("parameter " + list + " must list the " + std::to_string(num_tendons) +
                         " tendons (segment-major: segment 1 tendons 1-3 first), each {joint: "
                         "<name>, ...}; see config/actuator_bridge.yaml");
  }
  std::vector<TendonDrive> drives;
  std::vector<std::string> topics;
  for (int i = 0; i < raw.size(); ++i) {
    const std::string name = list + "[" + std::to_string(i) + "]";
    XmlRpc::XmlRpcValue& entry = raw[i];
    if (entry.getType() != XmlRpc::XmlRpcValue::TypeStruct || !entry.hasMember("joint") ||
        entry["joint"].getType() != XmlRpc::XmlRpcValue::TypeString) {
      throw ParameterError("parameter " + name + " = " + valueText(entry) +
                           " needs 'joint': the motor's joint name");
    }
    for (auto it = entry.begin(); it != entry.end(); ++it) {
      static const std::vector<std::string> keys{"joint",      "topic",          "pulley_radius",
                                                 "gear_ratio", "sign",           "velocity_limit",
                                                 "zero_position"};
      if (std::find(keys.begin(), keys.end(), it->first) == keys.end()) {
        throw ParameterError("parameter " + name + "/" + it->first +
                             " is unknown: a tendon has joint, topic, pulley_radius, gear_ratio, "
                             "sign, velocity_limit, zero_position");
      }
    }
    joints_.push_back(static_cast<std::string>(entry["joint"]));
    topics.push_back(entry.hasMember("topic") ? static_cast<std::string>(entry["topic"])
                                              : joints_.back() + "_velocity_controller/command");
    TendonDrive d;
    d.pulley_radius = field(entry, "pulley_radius", fallback.pulley_radius, name);
    d.gear_ratio = field(entry, "gear_ratio", fallback.gear_ratio, name);
    d.sign = field(entry, "sign", 1.0, name);
    d.velocity_limit = field(entry, "velocity_limit", fallback.velocity_limit, name);
    d.zero_position = field(entry, "zero_position", 0.0, name);
    drives.push_back(d);
  }
  try {
    transmission_ = std::make_unique<TendonTransmission>(drives);
  } catch (const std::invalid_argument& e) {
    throw ParameterError(listEntryMessage(reader, "tendons", e.what()));
  }
  if (output_ == Output::kPerJoint) {
    for (const std::string& topic : topics) {
      joint_publishers_.push_back(node_handle_.advertise<std_msgs::Float64>(topic, 1));
    }
  }
}

void ActuatorBridge::onCommand(const TendonVelocity::ConstPtr& msg) {
  Eigen::VectorXd u;
  std::string reason;
  if (!fromMsg(*msg, kinematics_->numSegments(), &u, &reason)) {
    ++rejected_commands_;
    ROS_WARN_THROTTLE(1.0, "actuator bridge: ignoring command (%ld so far): %s",
                      rejected_commands_, reason.c_str());
    return;
  }
  double scale = 1.0;
  const Eigen::VectorXd omega = transmission_->motorVelocities(u, &scale);
  if (scale < 1.0) {
    ++scaled_commands_;
    ROS_WARN_THROTTLE(1.0, "actuator bridge: command beyond a motor's velocity limit, scaled by "
                      "%.3f (%ld so far)", scale, scaled_commands_);
  }
  last_scale_ = scale;
  command_time_ = ros::Time::now();
  ++commands_;
  holding_ = false;
  sendMotorVelocities(omega);
}

void ActuatorBridge::sendMotorVelocities(const Eigen::VectorXd& omega) {
  if (output_ == Output::kGroup) {
    std_msgs::Float64MultiArray msg;
    msg.data.assign(omega.data(), omega.data() + omega.size());
    group_publisher_.publish(msg);
    return;
  }
  for (int i = 0; i < omega.size(); ++i) {
    std_msgs::Float64 msg;
    msg.data = omega[i];
    joint_publishers_[i].publish(msg);
  }
}

void ActuatorBridge::onJointState(const sensor_msgs::JointState::ConstPtr& msg) {
  std::unordered_map<std::string, double> positions;
  for (std::size_t k = 0; k < msg->name.size() && k < msg->position.size(); ++k) {
    positions[msg->name[k]] = msg->position[k];
  }
  Eigen::VectorXd theta(transmission_->size());
  for (int i = 0; i < transmission_->size(); ++i) {
    const auto it = positions.find(joints_[i]);
    if (it == positions.end() || !std::isfinite(it->second)) {
      // Drivers may publish their joints in several messages: only complete ones count.
      ++incomplete_joint_states_;
      missing_joint_ = joints_[i];
      return;
    }
    theta[i] = it->second;
  }
  if (zero_at_start_ && !zeroed_) {
    transmission_->setZeroPositions(theta);
    zeroed_ = true;
    ROS_INFO("actuator bridge: the motors' positions at start are the straight arm");
  }
  joint_state_time_ = ros::Time::now();
  missing_joint_.clear();
  TendonStateData data;
  data.num_segments = kinematics_->numSegments();
  data.active_segments = data.num_segments;
  data.deviations = transmission_->tendonDeviations(theta);
  data.tip_positions = kinematics_->evaluate(data.deviations).tipPositions();
  std_msgs::Header header;
  header.stamp = msg->header.stamp.isZero() ? joint_state_time_ : msg->header.stamp;
  header.frame_id = world_frame_;
  state_publisher_.publish(toMsg(data, header));
}

void ActuatorBridge::onTimer(const ros::TimerEvent&) {
  const ros::Time now = ros::Time::now();
  const bool stale =
      command_time_.isZero() || secondsBetween(now, command_time_) > command_timeout_;
  if (stale) {
    if (!holding_) {
      ++timeouts_;
      ROS_WARN("actuator bridge: no command for %.3f s: holding the motors (zero velocity)",
               command_timeout_);
    }
    holding_ = true;
    sendMotorVelocities(Eigen::VectorXd::Zero(transmission_->size()));
  }
  const bool no_state = joint_state_time_.isZero() ||
                        secondsBetween(now, joint_state_time_) > joint_state_timeout_;
  updateDiagnostics(updater_, std::make_tuple(holding_, last_scale_ < 1.0, no_state),
                    &reported_);
}

void ActuatorBridge::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
  const ros::Time now = ros::Time::now();
  char text[200];
  if (holding_) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   command_time_.isZero() ? "no command yet: holding the motors"
                                          : "command stale: holding the motors");
  } else if (last_scale_ < 1.0) {
    std::snprintf(text, sizeof(text), "motor velocity limit: commands scaled by %.3f",
                  last_scale_);
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, text);
  } else {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "commanding");
  }
  if (joint_state_time_.isZero() || secondsBetween(now, joint_state_time_) > joint_state_timeout_) {
    status.mergeSummary(diagnostic_msgs::DiagnosticStatus::WARN,
                        missing_joint_.empty()
                            ? "no joint state"
                            : "joint states lack joint '" + missing_joint_ + "'");
  }
  status.add("commands", commands_);
  status.add("commands rejected", rejected_commands_);
  status.add("commands scaled to a motor limit", scaled_commands_);
  status.add("command timeouts", timeouts_);
  status.add("incomplete joint states", incomplete_joint_states_);
}

}  // namespace ros_glue
}  // namespace continuum_navigation
