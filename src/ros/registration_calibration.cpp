#include "continuum_navigation/ros/registration_calibration.hpp"

#include "continuum_navigation/ros/conversions.hpp"
#include "continuum_navigation/ros/parameters.hpp"
#include "continuum_navigation/validation.hpp"

#include <xmlrpcpp/XmlRpcValue.h>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <fstream>

namespace continuum_navigation {
namespace ros_glue {
namespace {

/// `~configurations`: a list of 3 N tendon deviations [m] each.
std::vector<Eigen::VectorXd> loadConfigurations(const ParameterReader& reader,
                                                const ManipulatorParameters& manipulator,
                                                double deviation) {
  XmlRpc::XmlRpcValue raw;
  if (!reader.getRaw("configurations", &raw)) {
    return calibrationConfigurations(manipulator.num_segments, deviation);
  }
  const std::string name = reader.resolve("configurations");
  if (raw.getType() != XmlRpc::XmlRpcValue::TypeArray || raw.size() < 2) {
    throw ParameterError("parameter " + name + " = " + valueText(raw) +
                         " must be a list of at least two states (3 N tendon deviations [m])");
  }
  std::vector<Eigen::VectorXd> configurations;
  const int size = 3 * manipulator.num_segments;
  for (int c = 0; c < raw.size(); ++c) {
    const std::string entry = name + "[" + std::to_string(c) + "]";
    XmlRpc::XmlRpcValue& list = raw[c];
    if (list.getType() != XmlRpc::XmlRpcValue::TypeArray || list.size() != size) {
      throw ParameterError("parameter " + entry + " = " + valueText(list) + " must have " +
                           std::to_string(size) + " tendon deviations [m]");
    }
    Eigen::VectorXd q(size);
    for (int k = 0; k < size; ++k) {
      q[k] = numberValue(list[k], entry + "[" + std::to_string(k) + "]");
      if (!(q[k] >= manipulator.tendon_min && q[k] <= manipulator.tendon_max)) {
        throw ParameterError("parameter " + entry + "[" + std::to_string(k) + "] = " +
                             validation::formatValue(q[k]) + " is outside the tendon limits [" +
                             validation::formatValue(manipulator.tendon_min) + ", " +
                             validation::formatValue(manipulator.tendon_max) + "] m");
      }
    }
    configurations.push_back(q);
  }
  return configurations;
}

}  // namespace

RegistrationCalibration::RegistrationCalibration(ros::NodeHandle node_handle,
                                                 ros::NodeHandle private_node_handle)
    : node_handle_(node_handle) {
  const ParameterReader reader(private_node_handle);
  const ManipulatorParameters manipulator = loadManipulatorParameters(reader);
  double bend = 0.005;
  reader.get("bend", &bend);
  reader.get("parent_frame", &parent_frame_);
  reader.get("output", &output_);
  reader.get("gain", &gain_);
  reader.get("tolerance", &tolerance_);
  reader.get("settle_time", &settle_time_);
  reader.get("move_timeout", &move_timeout_);
  reader.get("frames", &frames_);
  reader.get("min_spread", &min_spread_);
  validateParameters(reader, [&] {
    using namespace validation;
    requireInRange(reader.resolve("bend"), bend, 1e-4,
                   std::min(-manipulator.tendon_min, manipulator.tendon_max));
    requireInRange(reader.resolve("gain"), gain_, 1e-3, 1e3);
    requirePositive(reader.resolve("tolerance"), tolerance_);
    requireNonNegative(reader.resolve("settle_time"), settle_time_);
    requirePositive(reader.resolve("move_timeout"), move_timeout_);
    requireIntInRange(reader.resolve("frames"), frames_, 1, 100000);
    requireNonNegative(reader.resolve("min_spread"), min_spread_);
  });
  configurations_ = loadConfigurations(reader, manipulator, bend);
  const std::uint32_t queue_size = loadQueueSize(reader);
  reader.refuseUnknown();

  kinematics_ = std::make_unique<Kinematics>(manipulator);
  refuseDegenerate(reader);
  velocity_max_ = manipulator.tendon_velocity_max;
  reading_sum_ = Eigen::MatrixXd::Zero(3, manipulator.num_segments);
  reading_count_ = Eigen::VectorXi::Zero(manipulator.num_segments);
  state_sum_ = Eigen::VectorXd::Zero(kinematics_->stateSize());
  command_publisher_ = node_handle_.advertise<TendonVelocity>("tendon_velocity", queue_size);
  state_subscriber_ = node_handle_.subscribe("measured_state", queue_size,
                                             &RegistrationCalibration::onState, this,
                                             ros::TransportHints().tcpNoDelay());
  frame_subscriber_ = node_handle_.subscribe("tracker/tip_positions", queue_size,
                                             &RegistrationCalibration::onFrame, this,
                                             ros::TransportHints().tcpNoDelay());
  ROS_INFO("calibrate registration: %zu configurations, %d frames each; waiting for "
           "tracker/tip_positions and measured_state",
           configurations_.size(), frames_);
}

void RegistrationCalibration::refuseDegenerate(const ParameterReader& reader) const {
  // The tips the configurations give, registered onto themselves: what registerPoints would
  // refuse at the end (all on one line) is refused now, before the arm moves.
  const Eigen::Matrix3Xd tips = configurationTips(*kinematics_, configurations_);
  try {
    registerPoints(tips, tips, min_spread_);
  } catch (const std::invalid_argument& e) {
    throw ParameterError("parameter " + reader.resolve("configurations") + ": " + e.what());
  }
}

void RegistrationCalibration::onState(const TendonState::ConstPtr& msg) {
  TendonStateData data;
  std::string reason;
  if (!fullStateFromMsg(*msg, kinematics_->numSegments(), &data, &reason)) {
    ROS_WARN_THROTTLE(1.0, "calibrate registration: ignoring measured state: %s",
                      reason.c_str());
    return;
  }
  measured_ = data.deviations;
  have_state_ = true;
}

void RegistrationCalibration::onFrame(const TipPositions::ConstPtr& msg) {
  if (exit_status_ >= 0) return;
  const ros::Time now = ros::Time::now();
  if (phase_start_.isZero()) phase_start_ = now;
  if (!have_state_) {
    ROS_WARN_THROTTLE(2.0, "calibrate registration: tracker frames arrive, but no measured_state "
                      "yet: holding the arm");
  }
  const Eigen::VectorXd u =
      have_state_ ? step(*msg, now) : Eigen::VectorXd::Zero(kinematics_->stateSize());
  std_msgs::Header header;
  header.stamp = msg->header.stamp;  // the frame's: a lock-step plant waits for this stamp
  command_publisher_.publish(toMsg(u, 1.0, header));
}

Eigen::VectorXd RegistrationCalibration::step(const TipPositions& frame, const ros::Time& now) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(kinematics_->stateSize());
  const Eigen::VectorXd error = configurations_[current_] - measured_;
  const double elapsed = secondsBetween(now, phase_start_);
  switch (phase_) {
    case Phase::kMove:
      if (error.lpNorm<Eigen::Infinity>() <= tolerance_) {
        ROS_INFO("calibrate registration: configuration %zu of %zu reached", current_ + 1,
                 configurations_.size());
        phase_ = Phase::kSettle;
        phase_start_ = now;
        return zero;
      }
      if (elapsed > move_timeout_) {
        char text[200];
        std::snprintf(text, sizeof(text),
                      "configuration %zu not reached after %g s (a tendon still %.2f mm off): "
                      "is the arm following tendon_velocity?",
                      current_ + 1, move_timeout_, 1e3 * error.lpNorm<Eigen::Infinity>());
        fail(text);
        return zero;
      }
      return (gain_ * error).cwiseMax(-velocity_max_).cwiseMin(velocity_max_);
    case Phase::kSettle:
      if (elapsed >= settle_time_) {
        phase_ = Phase::kRecord;
        phase_start_ = now;
      }
      return zero;
    case Phase::kRecord:
      record(frame);
      return zero;
  }
  return zero;
}

void RegistrationCalibration::record(const TipPositions& frame) {
  const int n = kinematics_->numSegments();
  if (tracker_frame_.empty()) tracker_frame_ = frame.header.frame_id;
  if (frame.header.frame_id != tracker_frame_) {
    fail("tracker frames in '" + frame.header.frame_id + "' after '" + tracker_frame_ +
         "': one frame is needed");
    return;
  }
  for (int i = 0; i < n && i < static_cast<int>(frame.positions.size()); ++i) {
    const Eigen::Vector3d p = toEigen(frame.positions[i]);
    if (i >= static_cast<int>(frame.valid.size()) || !frame.valid[i] || !p.allFinite()) continue;
    reading_sum_.col(i) += p;
    ++reading_count_[i];
  }
  state_sum_ += measured_;
  if (++recorded_ >= frames_) finishConfiguration();
}

void RegistrationCalibration::finishConfiguration() {
  const ChainState chain = kinematics_->evaluate(state_sum_ / recorded_);
  const Eigen::VectorXd tips = chain.tipPositions();
  int used = 0;
  for (int i = 0; i < kinematics_->numSegments(); ++i) {
    // A sensor seen in fewer than half of the frames is not trusted for this configuration.
    if (2 * reading_count_[i] < recorded_) continue;
    tracker_points_.push_back(reading_sum_.col(i) / reading_count_[i]);
    base_points_.push_back(tips.segment<3>(3 * i));
    ++used;
  }
  ROS_INFO("calibrate registration: configuration %zu recorded, %d sensors", current_ + 1, used);
  reading_sum_.setZero();
  reading_count_.setZero();
  state_sum_.setZero();
  recorded_ = 0;
  if (++current_ < configurations_.size()) {
    phase_ = Phase::kMove;
    phase_start_ = ros::Time::now();
  } else {
    finish();
  }
}

void RegistrationCalibration::finish() {
  const int points = static_cast<int>(tracker_points_.size());
  Eigen::Matrix3Xd tracker(3, points);
  Eigen::Matrix3Xd base(3, points);
  for (int k = 0; k < points; ++k) {
    tracker.col(k) = tracker_points_[k];
    base.col(k) = base_points_[k];
  }
  try {
    const Registration registration = registerPoints(tracker, base, min_spread_);
    writeResult(registration, points);
    exit_status_ = 0;
  } catch (const std::exception& e) {
    fail(e.what());
    return;
  }
  ros::shutdown();
}

void RegistrationCalibration::fail(const std::string& why) {
  ROS_FATAL("calibrate registration failed: %s", why.c_str());
  exit_status_ = 1;
  ros::shutdown();
}

void RegistrationCalibration::writeResult(const Registration& registration, int points) const {
  const Eigen::Vector3d t = registration.base_from_tracker.translation();
  const Eigen::Quaterniond q(registration.base_from_tracker.rotation());
  char text[1200];
  std::snprintf(text, sizeof(text),
                "# The tracker bridge's registration (rosparam load into the bridge's namespace),\n"
                "# computed by calibrate_registration from %d points in %zu configurations:\n"
                "# residual rms %.2f mm, max %.2f mm.\n"
                "registration:\n"
                "  parent_frame: %s\n"
                "  child_frame: %s\n"
                "  translation: [%.9f, %.9f, %.9f]  # [m]\n"
                "  rotation: [%.9f, %.9f, %.9f, %.9f]  # [x, y, z, w]\n"
                "  rms_residual: %.6f  # [m]\n"
                "  max_residual: %.6f  # [m]\n",
                points, configurations_.size(), 1e3 * registration.rms_residual,
                1e3 * registration.max_residual, parent_frame_.c_str(), tracker_frame_.c_str(),
                t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w(), registration.rms_residual,
                registration.max_residual);
  ROS_INFO("calibrate registration: %s <- %s from %d points: residual rms %.2f mm, max %.2f mm\n"
           "  rosrun tf2_ros static_transform_publisher %.6f %.6f %.6f %.9f %.9f %.9f %.9f %s %s",
           parent_frame_.c_str(), tracker_frame_.c_str(), points,
           1e3 * registration.rms_residual, 1e3 * registration.max_residual, t.x(), t.y(), t.z(),
           q.x(), q.y(), q.z(), q.w(), parent_frame_.c_str(), tracker_frame_.c_str());
  if (output_.empty()) {
    ROS_INFO("calibrate registration: no ~output file given; the registration:\n%s", text);
    return;
  }
  std::ofstream file(output_);
  file << text;
  if (!file) throw std::runtime_error("cannot write " + output_);
  ROS_INFO("calibrate registration: written to %s", output_.c_str());
}

}  // namespace ros_glue
}  // namespace continuum_navigation
