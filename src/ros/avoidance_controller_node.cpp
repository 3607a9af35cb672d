#include "continuum_navigation/ros/avoidance_controller_node.hpp"

#include "continuum_navigation/ros/conversions.hpp"
#include "continuum_navigation/ros/diagnostics.hpp"
#include "continuum_navigation/ros/markers.hpp"
#include "continuum_navigation/ros/parameters.hpp"
#include "continuum_navigation/ros/scenario.hpp"
#include "continuum_navigation/ros/world_frame.hpp"
#include "continuum_navigation/validation.hpp"

#include <boost/make_shared.hpp>
#include <continuum_navigation/TendonVelocity.h>

#include <visualization_msgs/InteractiveMarker.h>
#include <visualization_msgs/MarkerArray.h>

namespace continuum_navigation {
namespace ros_glue {
namespace {
/// A target this far [m] from where its last message's velocity put it is a new task (the
/// controller's modes restart); a streamed circle deviates by r w^2 dt^2 / 2, micrometres.
constexpr double kTargetJump = 1e-3;
/// How long a target in a frame without a transform yet is retried [s ROS time].
constexpr double kTransformWait = 1.0;
}  // namespace

AvoidanceControllerNode::AvoidanceControllerNode(ros::NodeHandle node_handle,
                                                 ros::NodeHandle private_node_handle)
    : node_handle_(node_handle),
      private_node_handle_(private_node_handle),
      updater_(node_handle, private_node_handle) {
  const ParameterReader reader(private_node_handle_);
  manipulator_parameters_ = loadManipulatorParameters(reader);
  avoidance_parameters_ = loadAvoidanceParameters(reader);
  std::string mode = "avoidance";
  std::vector<double> target;
  reader.get("mode", &mode);
  reader.get("target", &target);
  reader.get("world_frame", &world_frame_);
  reader.get("arrow_scale", &arrow_scale_);
  reader.get("interactive_target", &interactive_target_);
  std::string obstacle_fault = "hold";
  reader.get("estimate_timeout", &estimate_timeout_);
  reader.get("obstacle_timeout", &obstacle_timeout_);
  reader.get("obstacle_fault", &obstacle_fault);
  reader.get("actuator_timeout", &actuator_timeout_);
  validateParameters(reader, [&] {
    validation::requirePositive(reader.resolve("arrow_scale"), arrow_scale_);
    validation::requirePositive(reader.resolve("estimate_timeout"), estimate_timeout_);
    validation::requireNonNegative(reader.resolve("obstacle_timeout"), obstacle_timeout_);
    validation::requirePositive(reader.resolve("actuator_timeout"), actuator_timeout_);
    if (obstacle_fault != "hold" && obstacle_fault != "warn") {
      throw std::invalid_argument("parameter " + reader.resolve("obstacle_fault") + " = '" +
                                  obstacle_fault +
                                  "' is out of range: expected one of hold, warn");
    }
    if (mode != "avoidance" && mode != "zero") {
      throw std::invalid_argument("parameter " + reader.resolve("mode") + " = '" + mode +
                                  "' is out of range: expected one of avoidance, zero");
    }
    if (!target.empty() && target.size() != 3) {
      throw std::invalid_argument("parameter " + reader.resolve("target") + " has " +
                                  std::to_string(target.size()) +
                                  " entries, expected 3 (x, y, z) or none");
    }
    validation::requireFinite(
        reader.resolve("target"),
        Eigen::Map<const Eigen::VectorXd>(target.data(), static_cast<Eigen::Index>(target.size())));
  });
  zero_mode_ = mode == "zero";
  hold_on_obstacle_fault_ = obstacle_fault == "hold";
  const std::uint32_t queue_size = loadQueueSize(reader);
  reader.declare("diagnostic_period");  // read by diagnostic_updater
  workspace_ = loadWorkspace(reader);
  reader.refuseUnknown();

  world_ = std::make_unique<WorldFrame>(world_frame_);
  kinematics_ = std::make_unique<Kinematics>(manipulator_parameters_);
  controller_ = std::make_unique<AvoidanceController>(*kinematics_, avoidance_parameters_);
  chain_ = std::make_unique<ChainState>(*kinematics_);
  tuning_ = std::make_unique<LiveTuning<AvoidanceParameters>>(
      private_node_handle_, avoidance_parameters_,
      [this](const AvoidanceParameters& parameters) { retune(parameters); });
  if (target.size() == 3) {
    setTarget(Eigen::Vector3d(target[0], target[1], target[2]), Eigen::Vector3d::Zero(),
              ros::Time(), false);
  }

  command_publisher_ = node_handle_.advertise<TendonVelocity>("tendon_velocity", queue_size);
  marker_publisher_ =
      private_node_handle_.advertise<visualization_msgs::MarkerArray>("markers", queue_size);
  target_publisher_ =
      private_node_handle_.advertise<geometry_msgs::PointStamped>("active_target", queue_size);
  estimate_subscriber_ = node_handle_.subscribe("estimated_state", queue_size,
                                                &AvoidanceControllerNode::onEstimate, this,
                                                ros::TransportHints().tcpNoDelay());
  if (readsActuators()) {
    actuator_subscriber_ = node_handle_.subscribe("measured_state", queue_size,
                                                  &AvoidanceControllerNode::onActuatorState, this,
                                                  ros::TransportHints().tcpNoDelay());
  }
  obstacle_subscriber_ =
      node_handle_.subscribe("obstacles", queue_size, &AvoidanceControllerNode::onObstacles, this,
                             ros::TransportHints().tcpNoDelay());
  target_subscriber_ =
      node_handle_.subscribe("target", 10, &AvoidanceControllerNode::onTarget, this);
  target_state_subscriber_ =
      node_handle_.subscribe("target_state", queue_size, &AvoidanceControllerNode::onTargetState,
                             this, ros::TransportHints().tcpNoDelay());
  if (interactive_target_ && !zero_mode_) {
    // Where the marker first appears: the target, or the tip of the straight arm.
    createInteractiveMarker(have_target_
                                ? target_position_
                                : ChainState(*kinematics_,
                                             Eigen::VectorXd::Zero(kinematics_->stateSize()))
                                      .position(tipOf(kinematics_->numSegments() - 1)));
  }

  updater_.setHardwareID("none");
  updater_.add("avoidance controller", this, &AvoidanceControllerNode::diagnose);
  // ROS time, so that it follows /clock: in lock step the clock stands still while the plant
  // waits for a command, and a fresh estimate never looks stale there. At the control rate
  // while it holds (no estimate yet, or lost), else at the period that watches for a silence.
  watchdog_check_period_ = silenceCheckPeriod(manipulator_parameters_.dt, estimate_timeout_);
  watchdog_period_ = manipulator_parameters_.dt;
  watchdog_timer_ = node_handle_.createTimer(ros::Duration(watchdog_period_),
                                             &AvoidanceControllerNode::onWatchdog, this);
  if (have_target_) {
    ROS_INFO("avoidance controller: mode %s, target [%g %g %g] m", mode.c_str(),
             target_position_.x(), target_position_.y(), target_position_.z());
  } else {
    ROS_INFO("avoidance controller: mode %s, no target yet (u = 0 until one arrives on target "
             "or target_state)",
             mode.c_str());
  }
}

void AvoidanceControllerNode::createInteractiveMarker(const Eigen::Vector3d& position) {
  marker_server_ = std::make_unique<interactive_markers::InteractiveMarkerServer>(
      private_node_handle_.resolveName("target_marker"));
  visualization_msgs::InteractiveMarker marker;
  marker.header.frame_id = world_frame_;
  marker.name = "target";
  marker.description = "target";
  marker.scale = 0.05;
  marker.pose.position = toPoint(position);
  marker.pose.orientation.w = 1.0;
  visualization_msgs::InteractiveMarkerControl sphere;
  sphere.always_visible = true;
  sphere.interaction_mode = visualization_msgs::InteractiveMarkerControl::MOVE_3D;
  std_msgs::Header no_header;
  visualization_msgs::Marker ball =
      makeMarker(no_header, "", 0, visualization_msgs::Marker::SPHERE, colors::target());
  ball.scale.x = ball.scale.y = ball.scale.z = 0.012;
  sphere.markers.push_back(ball);
  marker.controls.push_back(sphere);
  const char* names[3] = {"move_x", "move_y", "move_z"};
  const double axes[3][4] = {{1, 1, 0, 0}, {1, 0, 0, 1}, {1, 0, 1, 0}};  // w x y z
  for (int i = 0; i < 3; ++i) {
    visualization_msgs::InteractiveMarkerControl control;
    control.name = names[i];
    control.orientation.w = axes[i][0];
    control.orientation.x = axes[i][1];
    control.orientation.y = axes[i][2];
    control.orientation.z = axes[i][3];
    control.interaction_mode = visualization_msgs::InteractiveMarkerControl::MOVE_AXIS;
    marker.controls.push_back(control);
  }
  marker_server_->insert(marker,
                         [this](const visualization_msgs::InteractiveMarkerFeedbackConstPtr& f) {
                           onMarkerFeedback(f);
                         });
  marker_server_->applyChanges();
}

void AvoidanceControllerNode::onMarkerFeedback(
    const visualization_msgs::InteractiveMarkerFeedbackConstPtr& feedback) {
  if (feedback->event_type != visualization_msgs::InteractiveMarkerFeedback::POSE_UPDATE) return;
  // The marker lives in world_frame_, so its pose is already a world position.
  setTarget(toEigen(feedback->pose.position), Eigen::Vector3d::Zero(), ros::Time(), false);
}

void AvoidanceControllerNode::refuseTarget(const std::string& reason) {
  ++rejected_targets_;
  target_error_ = reason;
  target_refused_ = true;
  ROS_ERROR_THROTTLE(1.0, "avoidance controller: ignoring target (%ld so far): %s",
                     rejected_targets_, reason.c_str());
}

void AvoidanceControllerNode::receiveTarget(const PendingTarget& target) {
  if (!target.position.allFinite() || !target.velocity.allFinite()) {
    refuseTarget("non-finite target");
    return;
  }
  pending_target_ = target;
  have_pending_target_ = true;
  retryPendingTarget(ros::Time::now());
}

void AvoidanceControllerNode::retryPendingTarget(const ros::Time& now) {
  if (!have_pending_target_) return;
  Eigen::Isometry3d world_from_frame;
  std::string reason;
  if (world_->lookup(pending_target_.frame, &world_from_frame, &reason)) {
    have_pending_target_ = false;
    setTarget(world_from_frame * pending_target_.position,
              world_from_frame.linear() * pending_target_.velocity, pending_target_.stamp, true);
    return;
  }
  // A target is often sent once: wait a little for a transform tf has not delivered yet (the
  // listener starts with the first message in another frame), but never on a callback.
  target_error_ = reason;
  target_refused_ = true;
  if (secondsBetween(now, pending_target_.arrival) > kTransformWait) {
    have_pending_target_ = false;
    refuseTarget(reason);
  }
}

void AvoidanceControllerNode::onTarget(const geometry_msgs::PointStamped::ConstPtr& msg) {
  receiveTarget({toEigen(msg->point), Eigen::Vector3d::Zero(), msg->header.frame_id,
                 msg->header.stamp, ros::Time::now()});
}

void AvoidanceControllerNode::onTargetState(const TargetState::ConstPtr& msg) {
  receiveTarget({toEigen(msg->position), toEigen(msg->velocity), msg->header.frame_id,
                 msg->header.stamp, ros::Time::now()});
}

void AvoidanceControllerNode::setTarget(const Eigen::Vector3d& position,
                                        const Eigen::Vector3d& velocity, const ros::Time& stamp,
                                        bool move_marker) {
  // A constrained local minimum (or a blocked attraction being counted) was one for the old
  // target; a target that moves on as announced is the same task.
  const Eigen::Vector3d expected =
      target_position_ + target_velocity_ * secondsBetween(stamp, target_stamp_);
  const bool jumped = !have_target_ || (position - expected).norm() > kTargetJump;
  if (jumped) controller_->resetModes();
  target_refused_ = false;
  have_target_ = true;
  target_position_ = position;
  target_velocity_ = velocity;
  target_stamp_ = stamp;
  if (jumped && velocity.isZero(0.0)) {
    ROS_INFO_THROTTLE(0.5, "avoidance controller: target set to [%.4f %.4f %.4f] m", position.x(),
                      position.y(), position.z());
  }
  if (move_marker && marker_server_ && velocity.isZero(0.0)) {
    geometry_msgs::Pose pose;
    pose.position = toPoint(position);
    pose.orientation.w = 1.0;
    marker_server_->setPose("target", pose);
    marker_server_->applyChanges();
  }
}

void AvoidanceControllerNode::onObstacles(const ObstacleArray::ConstPtr& msg) {
  std::vector<Obstacle> obstacles;
  std::string reason;
  if (!fromMsg(*msg, &obstacles, &reason)) {
    ++rejected_obstacles_;
    obstacles_rejected_ = true;
    obstacle_error_ = reason;
    ROS_WARN_THROTTLE(1.0, "avoidance controller: ignoring obstacles (%ld so far): %s",
                      rejected_obstacles_, reason.c_str());
    return;
  }
  Eigen::Isometry3d world_from_frame;
  if (!world_->lookup(msg->header.frame_id, &world_from_frame, &reason)) {
    ++rejected_obstacles_;
    obstacles_rejected_ = true;
    obstacle_error_ = reason;
    ROS_ERROR_THROTTLE(1.0, "avoidance controller: ignoring obstacles (%ld so far): %s",
                       rejected_obstacles_, reason.c_str());
    return;
  }
  transformObstacles(world_from_frame, &obstacles);
  obstacles_ = std::move(obstacles);
  have_obstacles_ = true;
  obstacles_rejected_ = false;
  obstacle_time_ = receiptTime(msg->header.stamp);
}

AvoidanceControllerNode::InputFaults AvoidanceControllerNode::inputFaults(
    const ros::Time& now) const {
  using Estimate = InputFaults::Estimate;
  using Obstacles = InputFaults::Obstacles;
  InputFaults faults;
  if (have_estimate_) {
    faults.estimate_age = secondsBetween(now, estimate_time_);
    faults.stamp_age = secondsBetween(now, estimate_stamp_);
    if (faults.estimate_age > estimate_timeout_) {
      faults.estimate = Estimate::kStale;
    } else if (std::abs(faults.stamp_age) > estimate_timeout_) {
      faults.estimate = Estimate::kOld;
    }
  } else {
    // Waiting is normal at start; "after the start" counts from the first valid ROS time.
    faults.estimate_age = start_time_.isZero() ? 0.0 : secondsBetween(now, start_time_);
    faults.estimate =
        faults.estimate_age > estimate_timeout_ ? Estimate::kMissing : Estimate::kWaiting;
  }
  faults.target_refused = target_refused_;
  if (readsActuators()) {
    if (actuator_state_.size() == 0) {
      faults.actuators = InputFaults::Actuators::kMissing;
    } else {
      faults.actuator_age = secondsBetween(now, actuator_time_);
      if (faults.actuator_age > actuator_timeout_) {
        faults.actuators = InputFaults::Actuators::kStale;
      }
    }
  }
  if (obstacles_rejected_) {
    faults.obstacles = Obstacles::kRejected;
  } else if (have_obstacles_ && obstacle_timeout_ > 0.0) {
    faults.obstacle_age = secondsBetween(now, obstacle_time_);
    if (faults.obstacle_age > obstacle_timeout_) faults.obstacles = Obstacles::kStale;
  }
  return faults;
}

void AvoidanceControllerNode::publishHold(const ros::Time& stamp) {
  std_msgs::Header header;
  header.stamp = stamp;
  header.frame_id = world_frame_;
  command_publisher_.publish(
      toMsg(Eigen::VectorXd::Zero(kinematics_->stateSize()), 0.0, header));
  ++hold_commands_;
  holding_ = true;
}

void AvoidanceControllerNode::updateDiagnostics(const InputFaults& faults, bool time_went_back) {
  ros_glue::updateDiagnostics(updater_,
                              std::make_tuple(faults, holding_, diagnostics_.obstacle_inside,
                                              diagnostics_.target_unreachable),
                              &reported_, time_went_back);
}

void AvoidanceControllerNode::onWatchdog(const ros::TimerEvent&) {
  const ros::Time now = ros::Time::now();
  if (now.isZero()) return;  // sim time before the first /clock
  const bool time_went_back = now < watchdog_time_;
  if (time_went_back) restartAfterClockJump(now);
  watchdog_time_ = now;
  if (start_time_.isZero()) start_time_ = now;
  retryPendingTarget(now);
  // Only without a fresh estimate: otherwise each estimate has its command (lock step), and an
  // obstacle fault turns that command into the hold (onEstimate).
  const InputFaults faults = inputFaults(now);
  if (faults.estimateLost()) {
    ROS_WARN_THROTTLE(1.0,
                      "avoidance controller: no estimate for %.3f s (> %g s): holding (u = 0)",
                      faults.estimate_age, estimate_timeout_);
    publishHold(now);
  }
  updateDiagnostics(faults, time_went_back);
  const double period =
      faults.estimateLost() ? manipulator_parameters_.dt : watchdog_check_period_;
  if (period != watchdog_period_) {
    watchdog_period_ = period;
    watchdog_timer_.setPeriod(ros::Duration(period));  // the next call one period from now
  }
}

void AvoidanceControllerNode::restartAfterClockJump(const ros::Time& now) {
  ++clock_jumps_;
  ROS_WARN("avoidance controller: ROS time jumped back %.3f s (%.3f s -> %.3f s): forgetting "
           "the estimate and the obstacles of the old time line",
           secondsBetween(watchdog_time_, now), watchdog_time_.toSec(), now.toSec());
  have_estimate_ = false;
  have_obstacles_ = false;
  obstacles_.clear();
  obstacles_rejected_ = false;
  actuator_state_.resize(0);
  start_time_ = now;
  target_stamp_ = now;  // a moving target goes on from where it is, not from the old stamp
  controller_->resetModes();
}

Eigen::VectorXd AvoidanceControllerNode::command(const TendonState& msg,
                                                 const Eigen::VectorXd& state,
                                                 const Eigen::MatrixXd& covariance, double epsilon,
                                                 Eigen::Vector3d* desired) {
  diagnostics_ = AvoidanceDiagnostics{};
  diagnostics_.epsilon = epsilon;
  diagnostics_.active_segments = msg.active_segments;
  if (zero_mode_ || !have_target_) return Eigen::VectorXd::Zero(kinematics_->stateSize());
  // The target and the obstacles where they are at the estimate's stamp.
  const double t = msg.header.stamp.toSec();
  *desired =
      target_position_ + target_velocity_ * secondsBetween(msg.header.stamp, target_stamp_);
  // The static workspace is avoided like the moving obstacles.
  std::vector<Obstacle> obstacles = obstaclesAt(obstacles_, t);
  obstacles.insert(obstacles.end(), workspace_.begin(), workspace_.end());
  const Eigen::VectorXd u = controller_->step(state, covariance, actuator_state_, epsilon,
                                              *desired, target_velocity_, obstacles,
                                              &diagnostics_);
  if (diagnostics_.escape_searched) ++escape_search_steps_;
  if (diagnostics_.escaping) ++escape_steps_;
  return u;
}

void AvoidanceControllerNode::onActuatorState(const TendonState::ConstPtr& msg) {
  TendonStateData data;
  std::string reason;
  if (!fullStateFromMsg(*msg, manipulator_parameters_.num_segments, &data, &reason)) {
    ++rejected_actuator_states_;
    ROS_WARN_THROTTLE(1.0, "avoidance controller: ignoring actuator state (%ld so far): %s",
                      rejected_actuator_states_, reason.c_str());
    return;
  }
  actuator_state_ = data.deviations;
  actuator_time_ = receiptTime(msg->header.stamp);
}

void AvoidanceControllerNode::onEstimate(const TendonState::ConstPtr& msg) {
  TendonStateData data;
  std::string reason;
  if (!fromMsg(*msg, manipulator_parameters_.num_segments, &data, &reason)) {
    ++rejected_estimates_;
    ROS_WARN_THROTTLE(1.0, "avoidance controller: ignoring estimate (%ld so far): %s",
                      rejected_estimates_, reason.c_str());
    return;
  }
  if (fromAbandonedTimeLine(msg->header.stamp)) {
    ++rejected_estimates_;
    ROS_WARN_THROTTLE(1.0,
                      "avoidance controller: ignoring estimate stamped %.3f s, %.3f s ahead of "
                      "the ROS time: from before the clock jumped back (%ld rejected so far)",
                      msg->header.stamp.toSec(),
                      secondsBetween(msg->header.stamp, ros::Time::now()), rejected_estimates_);
    return;
  }
  const ros::Time now = receiptTime(msg->header.stamp);
  if (start_time_.isZero()) start_time_ = now;
  // Back from a gap (e.g. a restarted estimator): the modes carried over belong to the old run.
  // A restarted estimator's first estimates cover n < N segments, and step() commands u = 0
  // until all are active again: the arm stays held until the new estimate is complete.
  if (inputFaults(now).estimateLost()) controller_->resetModes();
  have_estimate_ = true;
  estimate_time_ = now;
  estimate_stamp_ = msg->header.stamp;
  Eigen::Vector3d desired = target_position_;
  Eigen::VectorXd u;
  // The estimate has just arrived; its stamp (kOld) or an obstacle fault can still hold.
  const InputFaults faults = inputFaults(now);
  const bool hold = faults.hold(hold_on_obstacle_fault_);
  if (faults.estimate == InputFaults::Estimate::kOld) {
    ROS_WARN_THROTTLE(1.0,
                      "avoidance controller: estimate stamped %.3f s from the ROS time (> %g s): "
                      "holding (u = 0)",
                      faults.stamp_age, estimate_timeout_);
  }
  try {
    if (hold) {
      diagnostics_ = AvoidanceDiagnostics{};
      diagnostics_.epsilon = data.estimation_error;
      diagnostics_.active_segments = msg->active_segments;
      u = Eigen::VectorXd::Zero(kinematics_->stateSize());
      ++hold_commands_;
    } else {
      u = command(*msg, data.deviations, data.covariance, data.estimation_error, &desired);
    }
  } catch (const std::exception& e) {
    // Not a bad input (those were checked above): hold still rather than die mid-run.
    ++rejected_estimates_;
    ROS_ERROR_THROTTLE(1.0, "avoidance controller: step failed, commanding zero: %s", e.what());
    u = Eigen::VectorXd::Zero(kinematics_->stateSize());
  }
  std_msgs::Header header;
  header.stamp = msg->header.stamp;
  header.frame_id = world_frame_;
  // A shared pointer: in one nodelet manager the plant and the estimator get it without a copy.
  command_publisher_.publish(
      boost::make_shared<TendonVelocity>(toMsg(u, diagnostics_.gate, header)));
  ++commands_;
  holding_ = hold;
  if (have_target_ && !zero_mode_) {
    geometry_msgs::PointStamped target;
    target.header = header;
    target.point = toPoint(desired);
    target_publisher_.publish(target);
  }
  // Obstacles are moved to the estimate's stamp only when that stamp is current.
  const ros::Time obstacle_stamp =
      faults.estimate == InputFaults::Estimate::kOld ? now : msg->header.stamp;
  publishMarkers(header, data.deviations, desired, obstaclesAt(obstacles_, obstacle_stamp.toSec()));
  updateDiagnostics(faults);
}

void AvoidanceControllerNode::publishMarkers(const std_msgs::Header& header,
                                             const Eigen::VectorXd& state,
                                             const Eigen::Vector3d& desired,
                                             const std::vector<Obstacle>& obstacles) {
  if (marker_publisher_.getNumSubscribers() == 0) return;
  visualization_msgs::MarkerArray markers;
  // Repulsion arrows come and go: clear, then draw this step's set.
  markers.markers.push_back(deleteAllMarker(header, ""));
  chain_->update(state);
  // Half the body radius: the estimate shows as a core inside the see-through true body (drawn
  // by the plant simulator at the full radius) instead of hiding it where the two overlap.
  for (const auto& m :
       bodyMarkers(*kinematics_, *chain_, header, "estimated_body",
                   0.5 * manipulator_parameters_.body_radius, colors::estimatedBody())) {
    markers.markers.push_back(m);
  }
  std::vector<Eigen::Vector3d> psps;
  for (const BackbonePoint& p : controller_->psps()) {
    if (p.segment < chain_->numSegments()) psps.push_back(chain_->position(p));
  }
  markers.markers.push_back(pointsMarker(header, "psps", 0, psps, 0.008, colors::psp()));
  int id = 0;
  for (const ObstacleInfluence& o : diagnostics_.obstacles) {
    if (!o.active) continue;
    markers.markers.push_back(arrowMarker(header, "repulsion", id++, o.psp_position,
                                          o.psp_position + arrow_scale_ * o.repulsive_velocity,
                                          0.003, colors::repulsion()));
    markers.markers.push_back(arrowMarker(header, "nearest_points", id++, o.obstacle_point,
                                          o.body_point, 0.001, colors::repulsion()));
  }
  if (have_target_ && !zero_mode_) {
    markers.markers.push_back(pointsMarker(header, "target", 0, {desired}, 0.01, colors::target()));
  }
  for (const auto& m : obstacleMarkers(toMsg(obstacles, header), "obstacles", colors::obstacle())) {
    markers.markers.push_back(m);
  }
  for (const auto& m :
       obstacleMarkers(toMsg(workspace_, header), "workspace", colors::workspace())) {
    markers.markers.push_back(m);
  }
  marker_publisher_.publish(markers);
}

void AvoidanceControllerNode::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
  int repelling = 0;
  for (const ObstacleInfluence& o : diagnostics_.obstacles) repelling += o.active ? 1 : 0;
  using Estimate = InputFaults::Estimate;
  using Obstacles = InputFaults::Obstacles;
  using Status = diagnostic_msgs::DiagnosticStatus;
  const InputFaults faults = inputFaults(ros::Time::now());
  // A fault that holds the arm is an error; one that only warns (obstacle_fault: warn) a warning.
  const unsigned char obstacle_level = hold_on_obstacle_fault_
                                           ? static_cast<unsigned char>(Status::ERROR)
                                           : static_cast<unsigned char>(Status::WARN);
  const char* obstacle_action =
      hold_on_obstacle_fault_ ? "holding (u = 0)" : "commanding with the last valid obstacles";
  if (faults.estimate == Estimate::kWaiting) {
    status.summary(Status::WARN, "no estimate yet");
  } else if (faults.estimate == Estimate::kMissing) {
    status.summaryf(Status::ERROR, "no estimate yet after %.3f s: holding (u = 0)",
                    faults.estimate_age);
  } else if (faults.estimate == Estimate::kStale) {
    status.summaryf(Status::ERROR, "estimate stale (%.3f s): holding (u = 0)",
                    faults.estimate_age);
  } else if (faults.estimate == Estimate::kOld) {
    status.summaryf(Status::ERROR,
                    "estimate stamped %.3f s from the ROS time (clock or time jump): holding "
                    "(u = 0)",
                    faults.stamp_age);
  } else if (faults.actuators == InputFaults::Actuators::kMissing) {
    status.summary(Status::ERROR,
                   "no actuator state on measured_state yet (avoidance/tendon_limits: "
                   "actuators or avoidance/common_mode: held): holding (u = 0)");
  } else if (faults.actuators == InputFaults::Actuators::kStale) {
    status.summaryf(Status::ERROR, "actuator state stale (%.3f s): holding (u = 0)",
                    faults.actuator_age);
  } else if (faults.obstacles == Obstacles::kRejected) {
    status.summaryf(obstacle_level, "obstacle array rejected (%s): %s", obstacle_error_.c_str(),
                    obstacle_action);
  } else if (faults.obstacles == Obstacles::kStale) {
    status.summaryf(obstacle_level, "obstacles stale (%.3f s): %s", faults.obstacle_age,
                    obstacle_action);
  } else if (target_refused_) {
    status.summaryf(Status::WARN, "target refused (%s): %s", target_error_.c_str(),
                    have_target_ ? "keeping the previous target" : "no target, u = 0");
  } else if (zero_mode_) {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "mode zero: commanding u = 0");
  } else if (!have_target_) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "no target: commanding u = 0 until one arrives on target or target_state");
  } else if (diagnostics_.obstacle_inside) {
    std::string ids;
    for (const ObstacleInfluence& o : diagnostics_.obstacles) {
      if (o.inside) ids += (ids.empty() ? " '" : ", '") + o.id + "'";
    }
    status.summaryf(Status::ERROR, "obstacle inside the body%s: holding (u = 0)", ids.c_str());
  } else if (diagnostics_.target_unreachable) {
    status.summaryf(Status::WARN,
                    "target unreachable: %.3f m left (the tip stays at the closest point it "
                    "reaches)",
                    diagnostics_.target_distance);
  } else if (diagnostics_.gate <= 0.0) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "gate closed: waiting for the estimate to converge (Eq. 15)");
  } else if (diagnostics_.escaping) {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK,
                   "escaping: tendon limits blocked a repulsion, trying a way out");
  } else if (diagnostics_.unwinding) {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK,
                   "unwinding: tendon limits blocked the tip, returning toward mid-range");
  } else {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "commanding");
  }
  status.add("mode", zero_mode_ ? "zero" : "avoidance");
  status.add("target moving", !target_velocity_.isZero(0.0));
  status.add("gate w", diagnostics_.gate);
  status.add("epsilon [m]", diagnostics_.epsilon);
  status.add("active segments", diagnostics_.active_segments);
  status.add("obstacles", obstacles_.size());
  status.add("repelling obstacles", repelling);
  status.add("velocity limit scale", diagnostics_.limits.velocity_scale);
  status.add("body speed scale", diagnostics_.limits.body_speed_scale);
  status.add("tendons at a length limit", diagnostics_.limits.length_limited);
  status.add("unwinding", diagnostics_.unwinding);
  status.add("obstacle inside the body", diagnostics_.obstacle_inside);
  status.add("target unreachable", diagnostics_.target_unreachable);
  status.add("target distance [m]", diagnostics_.target_distance);
  status.add("escape search steps", escape_search_steps_);
  status.add("escape steps", escape_steps_);
  status.add("commands", commands_);
  status.add("hold commands (input missing or stale)", hold_commands_);
  status.add("tendon limits on",
             AvoidanceParameters::tendonLimitsName(avoidance_parameters_.tendon_limits));
  status.add("common mode", AvoidanceParameters::commonModeName(avoidance_parameters_.common_mode));
  if (readsActuators()) {
    status.add("actuator state age [s]", faults.actuator_age);
    status.add("rejected actuator states", rejected_actuator_states_);
  }
  status.add("estimate age [s]", faults.estimate_age);
  status.add("estimate stamp age [s]", faults.stamp_age);
  status.add("ROS time jumps back", clock_jumps_);
  status.add("obstacle fault", hold_on_obstacle_fault_ ? "hold" : "warn");
  status.add("rejected estimates", rejected_estimates_);
  status.add("rejected obstacle arrays", rejected_obstacles_);
  status.add("rejected targets", rejected_targets_);
  status.add("last rejected target", target_error_);
  tuning_->report(status);
}

void AvoidanceControllerNode::retune(const AvoidanceParameters& parameters) {
  parameters.validate();
  requireStartupFieldsUnchanged(avoidance_parameters_, parameters);
  controller_ = std::make_unique<AvoidanceController>(*kinematics_, parameters);
  avoidance_parameters_ = parameters;
}

}  // namespace ros_glue
}  // namespace continuum_navigation
