/**
 * @file registration_calibration.hpp
 * @brief ROS node `calibrate_registration`: drives the arm through known configurations, records
 *        the tracker's readings at each, and computes the tracker-to-base registration by least
 *        squares (registerPoints), which it writes as the tracker bridge's `registration`
 *        parameter file. docs/hardware.md.
 *
 * The arm is driven on `tendon_velocity`, one command per tracker frame stamped with the
 * frame's stamp (so it also runs a lock-step simulation), toward each configuration by a
 * proportional law on the measured tendon deviations (`measured_state`: the actuator bridge's
 * or the simulator's), at most the manipulator's velocity limit. Once there it holds for
 * `~settle_time` and averages `~frames` readings per sensor; the base-frame points are the
 * kinematics' tips at the mean measured state.
 */
#pragma once

#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/registration.hpp"
#include "continuum_navigation/ros/parameters.hpp"

#include <continuum_navigation/TendonState.h>
#include <continuum_navigation/TipPositions.h>

#include <ros/ros.h>
#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

class RegistrationCalibration {
 public:
  /// @throws ParameterError on a bad parameter.
  RegistrationCalibration(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle);

  /// 0 once the registration is written, 1 if the calibration failed; -1 while it runs.
  int exitStatus() const { return exit_status_; }

 private:
  enum class Phase { kMove, kSettle, kRecord };

  /// @throws ParameterError if the configurations' tips all lie on one line.
  void refuseDegenerate(const ParameterReader& reader) const;
  void onFrame(const TipPositions::ConstPtr& msg);
  void onState(const TendonState::ConstPtr& msg);
  /// The command for this frame [m/s], advancing the phases.
  Eigen::VectorXd step(const TipPositions& frame, const ros::Time& now);
  void record(const TipPositions& frame);
  /// The recorded configuration's points; on to the next configuration or the result.
  void finishConfiguration();
  void finish();
  void fail(const std::string& why);
  void writeResult(const Registration& registration, int points) const;

  ros::NodeHandle node_handle_;
  std::unique_ptr<Kinematics> kinematics_;
  std::vector<Eigen::VectorXd> configurations_;
  std::string parent_frame_ = "world";
  std::string output_;                 // the YAML file written (empty: printed only)
  double gain_ = 2.0;                  // [1/s] of the proportional move
  double tolerance_ = 2e-4;            // [m] reached when every tendon is this close
  double settle_time_ = 0.5;           // [s] ROS time held before recording
  double move_timeout_ = 30.0;         // [s] ROS time to reach a configuration
  int frames_ = 40;                    // readings averaged per configuration
  double min_spread_ = 0.005;          // [m] of the points across their principal line
  double velocity_max_ = 0.05;         // [m/s] the manipulator's tendon velocity limit

  ros::Publisher command_publisher_;
  ros::Subscriber frame_subscriber_;
  ros::Subscriber state_subscriber_;

  std::size_t current_ = 0;            // configuration index
  Phase phase_ = Phase::kMove;
  ros::Time phase_start_;
  Eigen::VectorXd measured_;           // latest measured deviations [m]
  bool have_state_ = false;
  std::string tracker_frame_;          // frame id of the first reading
  // Sums over the recorded frames of the current configuration.
  Eigen::MatrixXd reading_sum_;        // 3 x N, tracker frame [m]
  Eigen::VectorXi reading_count_;      // N
  Eigen::VectorXd state_sum_;
  int recorded_ = 0;
  std::vector<Eigen::Vector3d> tracker_points_;
  std::vector<Eigen::Vector3d> base_points_;
  int exit_status_ = -1;
};

}  // namespace ros_glue
}  // namespace continuum_navigation
