/**
 * @file avoidance_controller_node.hpp
 * @brief ROS node: the PSP potential-field controller (Sec. III-B, Eq. 12-15) on the estimated
 *        state, or the circle-following (Fig. 5) / zero-input (Figs. 3, 4) command of the
 *        estimation scenarios; rviz markers and an interactive target.
 *
 * One command per estimate, stamped with the estimate's stamp (so the plant simulator's lock
 * step and the estimator can pair them). Obstacles are moved to that stamp with their velocity
 * (constant-velocity prediction), whichever obstacle message arrived last.
 */
#pragma once

#include "continuum_navigation/avoidance_controller.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/ros/scenario.hpp"

#include <continuum_navigation/ObstacleArray.h>
#include <continuum_navigation/TendonState.h>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PointStamped.h>
#include <interactive_markers/interactive_marker_server.h>
#include <ros/ros.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/InteractiveMarkerFeedback.h>

#include <memory>

namespace continuum_navigation {
namespace ros_glue {

class AvoidanceControllerNode {
 public:
  /// @throws ParameterError on a bad parameter.
  AvoidanceControllerNode(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle);

 private:
  void onEstimate(const TendonState::ConstPtr& msg);
  void onObstacles(const ObstacleArray::ConstPtr& msg);
  void onTarget(const geometry_msgs::PointStamped::ConstPtr& msg);
  void onMarkerFeedback(const visualization_msgs::InteractiveMarkerFeedbackConstPtr& feedback);
  /// Target (avoidance) or circle centre (circle mode) [m].
  void setGoal(const Eigen::Vector3d& goal, bool move_marker);
  void createInteractiveMarker();
  /// u of the current mode; fills diagnostics_ and the desired tip position.
  Eigen::VectorXd command(const TendonState& msg, const Eigen::VectorXd& state, double epsilon,
                          double tau, Eigen::Vector3d* desired);
  void publishMarkers(const std_msgs::Header& header, const Eigen::VectorXd& state,
                      const Eigen::Vector3d& desired, const std::vector<Obstacle>& obstacles);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);

  ros::NodeHandle node_handle_;
  ros::NodeHandle private_node_handle_;
  ManipulatorParameters manipulator_parameters_;
  AvoidanceParameters avoidance_parameters_;
  SimulationScenario scenario_;
  std::unique_ptr<Kinematics> kinematics_;
  std::unique_ptr<AvoidanceController> controller_;
  std::unique_ptr<ChainState> chain_;
  std::string world_frame_ = "world";
  double arrow_scale_ = 0.5;  // [s]: a repulsion velocity v is drawn as an arrow of length v * s
  bool interactive_target_ = true;

  ros::Publisher command_publisher_;
  ros::Publisher marker_publisher_;
  ros::Publisher target_publisher_;
  ros::Subscriber estimate_subscriber_;
  ros::Subscriber obstacle_subscriber_;
  ros::Subscriber target_subscriber_;
  std::unique_ptr<interactive_markers::InteractiveMarkerServer> marker_server_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;  // created on the first target in another frame
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  diagnostic_updater::Updater updater_;

  Eigen::Vector3d goal_;
  std::vector<Obstacle> obstacles_;  // reference_time = stamp of their message [s]
  bool have_obstacles_ = false;
  ros::Time first_stamp_;
  AvoidanceDiagnostics diagnostics_;
  long commands_ = 0;
  long rejected_estimates_ = 0;
  long rejected_obstacles_ = 0;
  long rejected_targets_ = 0;
  long escape_search_steps_ = 0;  // steps that ran the escape search (a pinned push)
  long escape_steps_ = 0;         // steps whose command was an escape move (escape_horizon)
};

}  // namespace ros_glue
}  // namespace continuum_navigation
