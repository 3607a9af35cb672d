/**
 * @file avoidance_controller_node.hpp
 * @brief ROS node: the PSP potential-field controller (Sec. III-B, Eq. 12-15) on the estimated
 *        state toward a target; rviz markers and an interactive target. It knows no scenario:
 *        its target comes from `~target`, the `target` topic (rviz "Publish Point", the
 *        interactive marker) or a stream on `target_state` (position and velocity, e.g. the
 *        simulated circle of Fig. 5), whichever came last; `~mode: zero` commands u = 0.
 *
 * One command per estimate, stamped with the estimate's stamp (so the plant simulator's lock
 * step and the estimator can pair them). Obstacles and a moving target are moved to that stamp
 * with their velocity (constant-velocity prediction), whichever message arrived last. Without a
 * target the command is 0.
 *
 * A watchdog on a ROS timer at the control rate holds the arm (u = 0, stamped with the current
 * time) while no estimate has arrived for `~estimate_timeout`, and, with `~obstacle_fault: hold`,
 * commands u = 0 while the obstacles are stale or their last array was rejected; it publishes
 * nothing while the estimates are fresh, so lock step keeps one command per estimate. After a
 * restart of either node the arm stays held until the estimate covers every segment again, since
 * AvoidanceController::step commands u = 0 while n < N. An estimate stamped more than
 * `~estimate_timeout` from the ROS time is not acted on (hold), and a ROS time that goes back
 * (a looping bag) makes the node forget the inputs of the old time line. Obstacles and targets
 * in other frames are transformed with tf without waiting (docs/fault_handling.md).
 *
 * With `~avoidance/tendon_limits: actuators` the tendon limits act on the actuators' deviations
 * from `measured_state` (TendonState, e.g. the actuator bridge's from the motors' encoders); while
 * none has arrived for `~actuator_timeout` the node holds (u = 0): without them it cannot keep the
 * actuators off their stops.
 *
 * The gains and margins of `~avoidance` (AvoidanceParameters::visitLiveFields) can change while
 * it runs, through dynamic_reconfigure (LiveTuning, docs/live_tuning.md).
 */
#pragma once

#include "continuum_navigation/avoidance_controller.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/ros/live_tuning.hpp"
#include "continuum_navigation/ros/parameters.hpp"
#include "continuum_navigation/ros/world_frame.hpp"

#include <continuum_navigation/ObstacleArray.h>
#include <continuum_navigation/TargetState.h>
#include <continuum_navigation/TendonState.h>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PointStamped.h>
#include <interactive_markers/interactive_marker_server.h>
#include <ros/ros.h>
#include <visualization_msgs/InteractiveMarkerFeedback.h>

#include <memory>
#include <tuple>
#include <utility>

namespace continuum_navigation {
namespace ros_glue {

class AvoidanceControllerNode {
 public:
  /// @throws ParameterError on a bad parameter.
  AvoidanceControllerNode(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle);

 private:
  /// The actuators' state is an input: the tendon limits are on it, or the common mode is held.
  bool readsActuators() const {
    return avoidance_parameters_.tendon_limits == AvoidanceParameters::TendonLimits::Actuators ||
           avoidance_parameters_.common_mode == AvoidanceParameters::CommonMode::Held;
  }
  void onEstimate(const TendonState::ConstPtr& msg);
  void onActuatorState(const TendonState::ConstPtr& msg);
  void onObstacles(const ObstacleArray::ConstPtr& msg);
  void onTarget(const geometry_msgs::PointStamped::ConstPtr& msg);
  void onTargetState(const TargetState::ConstPtr& msg);
  void onMarkerFeedback(const visualization_msgs::InteractiveMarkerFeedbackConstPtr& feedback);
  /// Holds (u = 0) while the estimate is missing or stale; diagnostics at once on a change.
  void onWatchdog(const ros::TimerEvent& event);
  /// A target as received, in its message's frame.
  struct PendingTarget {
    Eigen::Vector3d position;  // [m]
    Eigen::Vector3d velocity;  // [m/s]
    std::string frame;
    ros::Time stamp;
    ros::Time arrival;  // ROS time
  };
  /// Uses a target now if tf has its frame, else keeps it to retry (retryPendingTarget).
  void receiveTarget(const PendingTarget& target);
  /// Retries the kept target's transform without waiting; refuses it after kTransformWait.
  void retryPendingTarget(const ros::Time& now);
  /// Counts, logs (throttled) and reports a refused target; the previous one stays.
  void refuseTarget(const std::string& reason);
  /// A new target p_d [m], moving at velocity [m/s] from stamp on.
  void setTarget(const Eigen::Vector3d& position, const Eigen::Vector3d& velocity,
                 const ros::Time& stamp, bool move_marker);
  void createInteractiveMarker(const Eigen::Vector3d& position);
  /// u toward the target at the estimate's stamp (0 in zero mode or without a target); fills
  /// diagnostics_ and the desired tip position.
  Eigen::VectorXd command(const TendonState& msg, const Eigen::VectorXd& state,
                          const Eigen::MatrixXd& covariance, double epsilon,
                          Eigen::Vector3d* desired);
  void publishMarkers(const std_msgs::Header& header, const Eigen::VectorXd& state,
                      const Eigen::Vector3d& desired, const std::vector<Obstacle>& obstacles);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);
  /// Live tuning: a new controller with the requested parameters (its modes restart, as on a
  /// new target). @throws std::invalid_argument naming the parameter; then nothing changes.
  void retune(const AvoidanceParameters& parameters);

  /// What the inputs lack at ROS time now; ages in ROS seconds since the last accepted message.
  struct InputFaults {
    /// kOld: arrived in time, but stamped more than estimate_timeout from the ROS time.
    enum class Estimate { kFresh, kWaiting, kMissing, kStale, kOld } estimate = Estimate::kFresh;
    enum class Obstacles { kFine, kStale, kRejected } obstacles = Obstacles::kFine;
    /// With tendon_limits: actuators, the actuators' state: none yet, or older than
    /// actuator_timeout.
    enum class Actuators { kFine, kMissing, kStale } actuators = Actuators::kFine;
    double actuator_age = 0.0;   // [s]
    double estimate_age = 0.0;   // [s]
    double obstacle_age = 0.0;   // [s]
    double stamp_age = 0.0;      // [s] ROS time minus the last estimate's stamp
    bool target_refused = false;  // the last target was refused (or waits for its transform)
    /// No estimate to command from: the watchdog publishes the hold.
    bool estimateLost() const {
      return estimate == Estimate::kMissing || estimate == Estimate::kStale;
    }
    /// u = 0 instead of the controller's command.
    bool hold(bool hold_on_obstacles) const {
      return estimateLost() || estimate == Estimate::kOld || actuators != Actuators::kFine ||
             (hold_on_obstacles && obstacles != Obstacles::kFine);
    }
    bool operator==(const InputFaults& o) const {
      return estimate == o.estimate && obstacles == o.obstacles && actuators == o.actuators &&
             target_refused == o.target_refused;
    }
  };
  InputFaults inputFaults(const ros::Time& now) const;
  /// ROS time went back (a looping bag with /clock): the inputs of the old time line are
  /// forgotten, so nothing is commanded from them or moved to their stamps.
  void restartAfterClockJump(const ros::Time& now);
  /// Publishes u = 0 with the gate closed, stamped `stamp`.
  void publishHold(const ros::Time& stamp);
  /// Diagnostics at once when the faults, the kind of command (hold or not) or the controller's
  /// own faults (an obstacle inside the body, an unreachable target) changed, else when they are
  /// due: the first command after a fault clears shows without a period's delay.
  void updateDiagnostics(const InputFaults& faults, bool time_went_back = false);

  ros::NodeHandle node_handle_;
  ros::NodeHandle private_node_handle_;
  ManipulatorParameters manipulator_parameters_;
  AvoidanceParameters avoidance_parameters_;
  bool zero_mode_ = false;  // ~mode: zero (u = 0) instead of avoidance
  std::unique_ptr<Kinematics> kinematics_;
  std::unique_ptr<AvoidanceController> controller_;
  std::unique_ptr<ChainState> chain_;
  std::unique_ptr<LiveTuning<AvoidanceParameters>> tuning_;  // dynamic_reconfigure (~avoidance)
  std::string world_frame_ = "world";
  double arrow_scale_ = 0.5;  // [s]: a repulsion velocity v is drawn as an arrow of length v * s
  bool interactive_target_ = true;
  double estimate_timeout_ = 0.1;  // [s] ROS time: 4 tracker periods without an estimate: hold
  double obstacle_timeout_ = 0.5;  // [s] ROS time: obstacles older than this are stale; 0 = never
  bool hold_on_obstacle_fault_ = true;  // ~obstacle_fault: hold (true) | warn
  double actuator_timeout_ = 0.1;  // [s] ROS time: actuator state older than this: hold

  ros::Publisher command_publisher_;
  ros::Publisher marker_publisher_;
  ros::Publisher target_publisher_;
  ros::Subscriber estimate_subscriber_;
  ros::Subscriber actuator_subscriber_;  // measured_state, with tendon_limits: actuators
  ros::Subscriber obstacle_subscriber_;
  ros::Subscriber target_subscriber_;
  ros::Subscriber target_state_subscriber_;
  std::unique_ptr<interactive_markers::InteractiveMarkerServer> marker_server_;
  std::unique_ptr<WorldFrame> world_;  // obstacles and targets in other frames move into it
  diagnostic_updater::Updater updater_;
  ros::Timer watchdog_timer_;
  double watchdog_period_ = 0.025;        // [s] ROS time, the timer's current period
  double watchdog_check_period_ = 0.05;   // [s] ROS time, the period while estimates arrive

  // The target: p_d at target_stamp_, moving on at target_velocity_ (0 for a static one).
  bool have_target_ = false;
  Eigen::Vector3d target_position_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_velocity_ = Eigen::Vector3d::Zero();
  ros::Time target_stamp_;
  std::vector<Obstacle> obstacles_;  // reference_time = stamp of their message [s]
  std::vector<Obstacle> workspace_;  // static obstacles (~workspace), world frame
  bool have_obstacles_ = false;
  bool obstacles_rejected_ = false;  // the last obstacle array was refused entirely
  std::string obstacle_error_;       // why
  std::string target_error_;         // why the last refused target was refused
  bool target_refused_ = false;      // the last target message was refused
  PendingTarget pending_target_;     // waits for a transform of its frame
  bool have_pending_target_ = false;
  ros::Time obstacle_time_;          // ROS time the last accepted obstacle array arrived
  Eigen::VectorXd actuator_state_;  // the last measured_state's deviations, 3N [m] (or empty)
  ros::Time actuator_time_;          // ROS time it arrived
  long rejected_actuator_states_ = 0;
  bool have_estimate_ = false;
  ros::Time estimate_time_;          // ROS time the last accepted estimate arrived
  ros::Time estimate_stamp_;         // its header stamp
  ros::Time watchdog_time_;          // ROS time of the last watchdog tick
  long clock_jumps_ = 0;             // times the ROS time went back
  ros::Time start_time_;             // first non-zero ROS time the node saw
  bool holding_ = false;             // the last command was a hold (u = 0 for a fault)
  // Faults, holding_ and the controller's obstacle_inside and target_unreachable as of the last
  // diagnostics.
  std::tuple<InputFaults, bool, bool, bool> reported_;
  long hold_commands_ = 0;           // u = 0 published for a missing or stale input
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
