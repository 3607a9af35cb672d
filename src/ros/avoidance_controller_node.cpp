#include "continuum_navigation/ros/avoidance_controller_node.hpp"

#include "continuum_navigation/ros/conversions.hpp"
#include "continuum_navigation/ros/diagnostics.hpp"
#include "continuum_navigation/ros/markers.hpp"
#include "continuum_navigation/ros/parameters.hpp"
#include "continuum_navigation/validation.hpp"

#include <continuum_navigation/TendonVelocity.h>

#include <tf2_eigen/tf2_eigen.h>
#include <visualization_msgs/InteractiveMarker.h>
#include <visualization_msgs/MarkerArray.h>

namespace continuum_navigation {
namespace ros_glue {
namespace {
/// A target this far [m] from where its last message's velocity put it is a new task (the
/// controller's modes restart); a streamed circle deviates by r w^2 dt^2 / 2, micrometres.
constexpr double kTargetJump = 1e-3;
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
  validateParameters(reader, [&] {
    validation::requirePositive(reader.resolve("arrow_scale"), arrow_scale_);
    validation::requirePositive(reader.resolve("estimate_timeout"), estimate_timeout_);
    validation::requireNonNegative(reader.resolve("obstacle_timeout"), obstacle_timeout_);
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
  reader.refuseUnknown();

  kinematics_ = std::make_unique<Kinematics>(manipulator_parameters_);
  controller_ = std::make_unique<AvoidanceController>(*kinematics_, avoidance_parameters_);
  chain_ = std::make_unique<ChainState>(*kinematics_);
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
  // waits for a command, and a fresh estimate never looks stale there.
  watchdog_timer_ = node_handle_.createTimer(ros::Duration(manipulator_parameters_.dt),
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

bool AvoidanceControllerNode::worldFromFrame(const std::string& frame,
                                             Eigen::Isometry3d* world_from_frame) {
  if (frame.empty() || frame == world_frame_) {
    world_from_frame->setIdentity();
    return true;
  }
  if (!tf_buffer_) {
    tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
    tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
  }
  try {
    *world_from_frame = tf2::transformToEigen(
        tf_buffer_->lookupTransform(world_frame_, frame, ros::Time(0), ros::Duration(0.5)));
    return true;
  } catch (const tf2::TransformException& e) {
    ++rejected_targets_;
    ROS_WARN("avoidance controller: ignoring target in frame '%s': %s", frame.c_str(), e.what());
    return false;
  }
}

void AvoidanceControllerNode::onTarget(const geometry_msgs::PointStamped::ConstPtr& msg) {
  const Eigen::Vector3d p = toEigen(msg->point);
  if (!p.allFinite()) {
    ++rejected_targets_;
    ROS_WARN_THROTTLE(1.0, "avoidance controller: ignoring non-finite target");
    return;
  }
  Eigen::Isometry3d world_from_frame;
  if (!worldFromFrame(msg->header.frame_id, &world_from_frame)) return;
  setTarget(world_from_frame * p, Eigen::Vector3d::Zero(), msg->header.stamp, true);
}

void AvoidanceControllerNode::onTargetState(const TargetState::ConstPtr& msg) {
  const Eigen::Vector3d p = toEigen(msg->position), v = toEigen(msg->velocity);
  if (!p.allFinite() || !v.allFinite()) {
    ++rejected_targets_;
    ROS_WARN_THROTTLE(1.0, "avoidance controller: ignoring non-finite target state");
    return;
  }
  Eigen::Isometry3d world_from_frame;
  if (!worldFromFrame(msg->header.frame_id, &world_from_frame)) return;
  setTarget(world_from_frame * p, world_from_frame.linear() * v, msg->header.stamp, true);
}

void AvoidanceControllerNode::setTarget(const Eigen::Vector3d& position,
                                        const Eigen::Vector3d& velocity, const ros::Time& stamp,
                                        bool move_marker) {
  // A constrained local minimum (or a blocked attraction being counted) was one for the old
  // target; a target that moves on as announced is the same task.
  const Eigen::Vector3d expected =
      target_position_ + target_velocity_ * (stamp - target_stamp_).toSec();
  const bool jumped = !have_target_ || (position - expected).norm() > kTargetJump;
  if (jumped) controller_->resetModes();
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
    ROS_WARN_THROTTLE(1.0, "avoidance controller: ignoring obstacles (%ld so far): %s",
                      rejected_obstacles_, reason.c_str());
    return;
  }
  obstacles_ = std::move(obstacles);
  have_obstacles_ = true;
  obstacles_rejected_ = false;
  obstacle_time_ = ros::Time::now();
}

AvoidanceControllerNode::InputFaults AvoidanceControllerNode::inputFaults(
    const ros::Time& now) const {
  using Estimate = InputFaults::Estimate;
  using Obstacles = InputFaults::Obstacles;
  InputFaults faults;
  if (have_estimate_) {
    faults.estimate_age = (now - estimate_time_).toSec();
    if (faults.estimate_age > estimate_timeout_) faults.estimate = Estimate::kStale;
  } else {
    // Waiting is normal at start; "after the start" counts from the first valid ROS time.
    faults.estimate_age = start_time_.isZero() ? 0.0 : (now - start_time_).toSec();
    faults.estimate =
        faults.estimate_age > estimate_timeout_ ? Estimate::kMissing : Estimate::kWaiting;
  }
  if (obstacles_rejected_) {
    faults.obstacles = Obstacles::kRejected;
  } else if (have_obstacles_ && obstacle_timeout_ > 0.0) {
    faults.obstacle_age = (now - obstacle_time_).toSec();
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

void AvoidanceControllerNode::updateDiagnostics(const InputFaults& faults) {
  ros_glue::updateDiagnostics(updater_,
                              std::make_tuple(faults, holding_, diagnostics_.obstacle_inside,
                                              diagnostics_.target_unreachable),
                              &reported_);
}

void AvoidanceControllerNode::onWatchdog(const ros::TimerEvent&) {
  const ros::Time now = ros::Time::now();
  if (now.isZero()) return;  // sim time before the first /clock
  if (start_time_.isZero()) start_time_ = now;
  // Only without a fresh estimate: otherwise each estimate has its command (lock step), and an
  // obstacle fault turns that command into the hold (onEstimate).
  const InputFaults faults = inputFaults(now);
  if (faults.estimateLost()) {
    ROS_WARN_THROTTLE(1.0,
                      "avoidance controller: no estimate for %.3f s (> %g s): holding (u = 0)",
                      faults.estimate_age, estimate_timeout_);
    publishHold(now);
  }
  updateDiagnostics(faults);
}

Eigen::VectorXd AvoidanceControllerNode::command(const TendonState& msg,
                                                 const Eigen::VectorXd& state, double epsilon,
                                                 Eigen::Vector3d* desired) {
  diagnostics_ = AvoidanceDiagnostics{};
  diagnostics_.epsilon = epsilon;
  diagnostics_.active_segments = msg.active_segments;
  if (zero_mode_ || !have_target_) return Eigen::VectorXd::Zero(kinematics_->stateSize());
  // The target and the obstacles where they are at the estimate's stamp.
  const double t = msg.header.stamp.toSec();
  *desired = target_position_ + target_velocity_ * (msg.header.stamp - target_stamp_).toSec();
  const std::vector<Obstacle> obstacles = obstaclesAt(obstacles_, t);
  const Eigen::VectorXd u =
      controller_->step(state, epsilon, *desired, target_velocity_, obstacles, &diagnostics_);
  if (diagnostics_.escape_searched) ++escape_search_steps_;
  if (diagnostics_.escaping) ++escape_steps_;
  return u;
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
  const ros::Time now = ros::Time::now();
  if (start_time_.isZero()) start_time_ = now;
  // Back from a gap (e.g. a restarted estimator): the modes carried over belong to the old run.
  // A restarted estimator's first estimates cover n < N segments, and step() commands u = 0
  // until all are active again: the arm stays held until the new estimate is complete.
  if (inputFaults(now).estimateLost()) controller_->resetModes();
  have_estimate_ = true;
  estimate_time_ = now;
  Eigen::Vector3d desired = target_position_;
  Eigen::VectorXd u;
  // The estimate is fresh now; only an obstacle fault can hold (~obstacle_fault: hold).
  const InputFaults faults = inputFaults(now);
  const bool hold = faults.hold(hold_on_obstacle_fault_);
  try {
    if (hold) {
      diagnostics_ = AvoidanceDiagnostics{};
      diagnostics_.epsilon = data.estimation_error;
      diagnostics_.active_segments = msg->active_segments;
      u = Eigen::VectorXd::Zero(kinematics_->stateSize());
      ++hold_commands_;
    } else {
      u = command(*msg, data.deviations, data.estimation_error, &desired);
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
  command_publisher_.publish(toMsg(u, diagnostics_.gate, header));
  ++commands_;
  holding_ = hold;
  if (have_target_ && !zero_mode_) {
    geometry_msgs::PointStamped target;
    target.header = header;
    target.point = toPoint(desired);
    target_publisher_.publish(target);
  }
  publishMarkers(header, data.deviations, desired,
                 obstaclesAt(obstacles_, msg->header.stamp.toSec()));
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
  } else if (faults.obstacles == Obstacles::kRejected) {
    status.summaryf(obstacle_level, "obstacle array rejected: %s", obstacle_action);
  } else if (faults.obstacles == Obstacles::kStale) {
    status.summaryf(obstacle_level, "obstacles stale (%.3f s): %s", faults.obstacle_age,
                    obstacle_action);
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
  status.add("tendons at a length limit", diagnostics_.limits.length_limited);
  status.add("unwinding", diagnostics_.unwinding);
  status.add("obstacle inside the body", diagnostics_.obstacle_inside);
  status.add("target unreachable", diagnostics_.target_unreachable);
  status.add("target distance [m]", diagnostics_.target_distance);
  status.add("escape search steps", escape_search_steps_);
  status.add("escape steps", escape_steps_);
  status.add("commands", commands_);
  status.add("hold commands (input missing or stale)", hold_commands_);
  status.add("estimate age [s]", faults.estimate_age);
  status.add("obstacle fault", hold_on_obstacle_fault_ ? "hold" : "warn");
  status.add("rejected estimates", rejected_estimates_);
  status.add("rejected obstacle arrays", rejected_obstacles_);
  status.add("rejected targets", rejected_targets_);
}

}  // namespace ros_glue
}  // namespace continuum_navigation
