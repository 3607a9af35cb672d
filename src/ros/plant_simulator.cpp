#include "continuum_navigation/ros/plant_simulator.hpp"

#include "continuum_navigation/ros/conversions.hpp"
#include "continuum_navigation/ros/markers.hpp"
#include "continuum_navigation/validation.hpp"

#include <boost/make_shared.hpp>
#include <continuum_navigation/TargetState.h>
#include <rosgraph_msgs/Clock.h>
#include <std_msgs/Float64.h>

#include <algorithm>
#include <cmath>

namespace continuum_navigation {
namespace ros_glue {

PlantSimulator::PlantSimulator(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle)
    : node_handle_(node_handle), private_node_handle_(private_node_handle) {
  const ParameterReader reader(private_node_handle_);
  manipulator_parameters_ = loadManipulatorParameters(reader);
  plant_parameters_ = loadPlantParameters(reader, manipulator_parameters_.segment_length);
  CosseratRodParameters cosserat_parameters = loadCosseratRodParameters(reader);
  std::string mount;
  reader.get("cosserat/mount", &mount);
  if (!mount.empty()) {
    validateParameters(reader, [&] {
      try {
        cosserat_parameters.setMount(mount);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("parameter " + reader.resolve("cosserat/mount") + ": " +
                                    e.what());
      }
    });
  }
  const TrackerParameters tracker_parameters = loadTrackerParameters(reader);
  scenario_ = loadScenario(reader, manipulator_parameters_.num_segments);
  workspace_ = loadWorkspace(reader);
  std::string frame_prefix = "true";
  reader.get("world_frame", &world_frame_);
  reader.get("frame_prefix", &frame_prefix);
  reader.get("publish_clock", &publish_clock_);
  reader.get("speed", &speed_);
  reader.get("recording", &recording_);
  reader.get("start_time", &start_time_);
  reader.get("command_timeout", &command_timeout_);
  reader.get("lockstep_timeout", &lockstep_timeout_);
  reader.get("startup_timeout", &startup_timeout_);
  reader.get("startup_delay", &startup_delay_);
  reader.get("wait_for_subscribers", &wait_for_subscribers_);
  reader.get("publish_measured_state", &publish_measured_state_);
  reader.get("wait_for_encoder_subscribers", &wait_for_encoder_subscribers_);
  validateParameters(reader, [&] {
    using namespace validation;
    requireInRange(reader.resolve("speed"), speed_, 0.0, 1e6);
    requireInRange(reader.resolve("start_time"), start_time_, 1e-3, 1e9);
    requirePositive(reader.resolve("command_timeout"), command_timeout_);
    requirePositive(reader.resolve("lockstep_timeout"), lockstep_timeout_);
    requireNonNegative(reader.resolve("startup_timeout"), startup_timeout_);
    requireNonNegative(reader.resolve("startup_delay"), startup_delay_);
    requireIntInRange(reader.resolve("wait_for_subscribers"), wait_for_subscribers_, 0, 1000);
    requireIntInRange(reader.resolve("wait_for_encoder_subscribers"),
                      wait_for_encoder_subscribers_, 0, 1000);
  });
  const std::uint32_t queue_size = loadQueueSize(reader);
  reader.declare("scenario_start");  // written by this node at the start of the scenario
  reader.refuseUnknown();
  if (publish_clock_ && recording_ && speed_ == 0.0) {
    // Lock step waits for the controller, not for rosbag record: at full pace the recorder's
    // clock falls behind and it drops messages (measured in docs/ros.md).
    throw ParameterError("parameter " + reader.resolve("speed") +
                         " = 0 (as fast as possible) with " + reader.resolve("recording") +
                         " = true: rosbag record cannot follow that pace and loses messages; "
                         "record at speed:=4 or slower");
  }
  if (publish_clock_ && !ros::Time::isSimTime()) {
    throw ParameterError("parameter " + reader.resolve("publish_clock") +
                         " = true needs /use_sim_time = true (start with sim_time:=true)");
  }
  if (wait_for_encoder_subscribers_ > 0 && !publish_measured_state_) {
    // Nothing could ever subscribe: the start would wait for startup_timeout every time.
    throw ParameterError("parameter " + reader.resolve("wait_for_encoder_subscribers") + " = " +
                         std::to_string(wait_for_encoder_subscribers_) + " needs " +
                         reader.resolve("publish_measured_state") + " = true");
  }

  kinematics_ = std::make_unique<Kinematics>(manipulator_parameters_);
  const int n = kinematics_->stateSize();
  const Eigen::VectorXd initial =
      scenario_.initial_state.size() > 0 ? scenario_.initial_state : Eigen::VectorXd::Zero(n);
  try {
    plant_ = std::make_unique<Plant>(plant_parameters_, manipulator_parameters_.segment_length,
                                     initial, plantNoiseSeed(tracker_parameters.seed));
  } catch (const std::invalid_argument& e) {
    throw ParameterError("parameter " + reader.resolve("scenario/initial_state") +
                         " is outside the plant's tendon limits: " + e.what());
  }
  tracker_ = std::make_unique<EmTracker>(*kinematics_, tracker_parameters);
  collision_world_ =
      std::make_unique<CollisionWorld>(*kinematics_, manipulator_parameters_.body_radius);
  tf_publisher_ = std::make_unique<BackboneTfPublisher>(*kinematics_, world_frame_, frame_prefix);
  body_ = std::make_unique<TrueBody>(*kinematics_, plant_parameters_, cosserat_parameters);
  command_ = Eigen::VectorXd::Zero(n);

  if (publish_clock_)
    clock_publisher_ = node_handle_.advertise<rosgraph_msgs::Clock>("/clock", queue_size);
  // Queues hold a few seconds of 40 Hz traffic: nothing is dropped when running fast.
  tracker_publisher_ =
      node_handle_.advertise<TipPositions>("tracker/tip_positions", queue_size);
  state_publisher_ = node_handle_.advertise<TendonState>("true_state", queue_size);
  // The simulated encoders, on the topic the actuator bridge publishes for a real arm: the
  // pipeline's readers of the tendons stay apart from the run's observers of true_state.
  if (publish_measured_state_) {
    encoder_publisher_ = node_handle_.advertise<TendonState>("measured_state", queue_size);
  }
  obstacle_publisher_ = node_handle_.advertise<ObstacleArray>("obstacles", queue_size);
  // Latched: a static target is published once, and a late controller still gets it.
  target_publisher_ = node_handle_.advertise<TargetState>("target_state", queue_size, true);
  clearance_publisher_ =
      private_node_handle_.advertise<std_msgs::Float64>("clearance", queue_size);
  loop_latency_publisher_ =
      private_node_handle_.advertise<std_msgs::Float64>("loop_latency", queue_size);
  marker_publisher_ =
      private_node_handle_.advertise<visualization_msgs::MarkerArray>("markers", queue_size);
  command_subscriber_ =
      node_handle_.subscribe("tendon_velocity", queue_size, &PlantSimulator::onCommand, this,
                             ros::TransportHints().tcpNoDelay());

  if (publish_clock_) {
    startup_begin_ = ros::WallTime::now();
    startup_timer_ =
        node_handle_.createWallTimer(ros::WallDuration(0.05), &PlantSimulator::onStartupPoll, this);
    // One periodic check rather than a timer per step: creating and stopping a ROS timer wakes
    // roscpp's timer thread each time.
    lockstep_timer_ = node_handle_.createWallTimer(ros::WallDuration(lockstepCheckPeriod()),
                                                   &PlantSimulator::onLockstepTimeout, this);
    ROS_INFO(
        "plant simulator: lock step on its own /clock at %g x real time (0 = as fast as "
        "possible), waiting for the estimator and the controller",
        speed_);
  } else {
    timer_ = node_handle_.createTimer(ros::Duration(plant_parameters_.dt), &PlantSimulator::onTimer,
                                      this);
    ROS_INFO("plant simulator: stepping every %g s of ROS time", plant_parameters_.dt);
  }
}

void PlantSimulator::onCommand(const TendonVelocity::ConstPtr& msg) {
  Eigen::VectorXd u;
  std::string reason;
  if (!fromMsg(*msg, manipulator_parameters_.num_segments, &u, &reason)) {
    ++rejected_commands_;
    ROS_WARN_THROTTLE(1.0, "plant simulator: ignoring command (%ld so far): %s", rejected_commands_,
                      reason.c_str());
    return;
  }
  noteLoopLatency(msg->header.stamp);
  command_ = u;
  command_stamp_ = msg->header.stamp;
  if (publish_clock_ && waiting_for_command_ && msg->header.stamp >= current_stamp_) {
    waiting_for_command_ = false;
    advance(u);
    scheduleNextStep();
  }
}

void PlantSimulator::onTimer(const ros::TimerEvent&) {
  if (finished_) return;
  const ros::Time now = ros::Time::now();
  if (step_ == 0 && start_stamp_.isZero()) {
    start_stamp_ = now;
    run_begin_ = ros::WallTime::now();
    private_node_handle_.setParam("scenario_start", start_stamp_.toSec());
    publishStep(now);
    return;
  }
  const bool fresh =
      !command_stamp_.isZero() && secondsBetween(now, command_stamp_) <= command_timeout_;
  if (!fresh && !command_stamp_.isZero()) {
    ++missed_commands_;
    ROS_WARN_THROTTLE(1.0, "plant simulator: last command is %.3f s old (> %g s): holding still",
                      secondsBetween(now, command_stamp_), command_timeout_);
  }
  advance(fresh ? command_ : Eigen::VectorXd::Zero(command_.size()));
  ++step_;
  publishStep(now);
}

void PlantSimulator::onStartupPoll(const ros::WallTimerEvent&) {
  const ros::WallTime now = ros::WallTime::now();
  // Hold the clock at the start time while waiting: ROS time becomes valid everywhere, which
  // some observers wait for before they subscribe (rosbag record --all).
  rosgraph_msgs::Clock clock;
  clock.clock = ros::Time(start_time_);
  clock_publisher_.publish(clock);
  // The estimator listens to the tracker, the controller publishes commands, and the observers
  // that asked to be waited for (monitor, recorder, tests) listen to true_state. A recorder
  // (rosbag record --all) must also have found the markers, or the bag shows no true body.
  const bool connected =
      tracker_publisher_.getNumSubscribers() > 0 && command_subscriber_.getNumPublishers() > 0 &&
      static_cast<int>(state_publisher_.getNumSubscribers()) >= wait_for_subscribers_ &&
      static_cast<int>(encoder_publisher_.getNumSubscribers()) >=
          wait_for_encoder_subscribers_ &&
      (!recording_ || marker_publisher_.getNumSubscribers() > 0);
  if (connected && connected_since_.isZero()) connected_since_ = now;
  const bool ready = connected && (now - connected_since_).toSec() >= startup_delay_;
  const bool timed_out = (now - startup_begin_).toSec() >= startup_timeout_;
  if (!ready && !timed_out) return;
  if (!ready) {
    ROS_WARN("plant simulator: no estimator/controller connected after %g s, starting anyway",
             startup_timeout_);
  }
  startup_timer_.stop();
  start_stamp_ = ros::Time(start_time_);
  run_begin_ = now;
  private_node_handle_.setParam("scenario_start", start_stamp_.toSec());
  current_stamp_ = start_stamp_;
  step_ = 0;
  last_step_wall_ = now;
  publishStep(current_stamp_);
}

void PlantSimulator::onLockstepTimeout(const ros::WallTimerEvent&) {
  // Checked every lockstepCheckPeriod(): the wait ends within one period before the timeout.
  if (!waiting_for_command_ ||
      (ros::WallTime::now() - frame_wall_).toSec() < lockstep_timeout_ - lockstepCheckPeriod()) {
    return;
  }
  waiting_for_command_ = false;
  ++missed_commands_;
  ROS_WARN_THROTTLE(1.0,
                    "plant simulator: no command for t = %.3f s within %g s (wall), applying zero "
                    "(%ld so far)",
                    current_stamp_.toSec(), lockstep_timeout_, missed_commands_);
  advance(Eigen::VectorXd::Zero(command_.size()));
  scheduleNextStep();
}

void PlantSimulator::advance(const Eigen::VectorXd& u) { plant_->step(u); }

void PlantSimulator::noteLoopLatency(const ros::Time& command_stamp) {
  // Only the first command that carries the last frame's stamp: the loop frame -> estimator ->
  // controller -> actuators, as the arm's side sees it.
  if (frame_answered_ || command_stamp != frame_stamp_) return;
  frame_answered_ = true;
  const double latency = (ros::WallTime::now() - frame_wall_).toSec();
  const auto bin = static_cast<std::size_t>(std::max(0.0, latency) / kLatencyBin);
  ++latency_histogram_[std::min(bin, kLatencyBins - 1)];
  ++latency_count_;
  latency_max_ = std::max(latency_max_, latency);
  if (loop_latency_publisher_.getNumSubscribers() > 0) {
    std_msgs::Float64 msg;
    msg.data = latency;
    loop_latency_publisher_.publish(msg);
  }
}

double PlantSimulator::loopLatencyPercentile(double p) const {
  if (latency_count_ == 0) return std::numeric_limits<double>::quiet_NaN();
  const auto rank = static_cast<long>(std::ceil(p * static_cast<double>(latency_count_)));
  long seen = 0;
  for (std::size_t bin = 0; bin + 1 < kLatencyBins; ++bin) {
    seen += latency_histogram_[bin];
    if (seen >= std::max(1L, rank)) return static_cast<double>(bin + 1) * kLatencyBin;
  }
  return latency_max_;
}

void PlantSimulator::scheduleNextStep() {
  if (finished_) return;
  if (speed_ <= 0.0) {
    publishNextStep();
    return;
  }
  const ros::WallTime due = last_step_wall_ + ros::WallDuration(plant_parameters_.dt / speed_);
  const ros::WallDuration wait = due - ros::WallTime::now();
  if (wait.toSec() <= 0.0) {
    publishNextStep();
  } else {
    pace_timer_ = node_handle_.createWallTimer(
        wait, [this](const ros::WallTimerEvent&) { publishNextStep(); }, true);
  }
}

void PlantSimulator::publishNextStep() {
  ++step_;
  current_stamp_ = start_stamp_ + ros::Duration(step_ * plant_parameters_.dt);
  last_step_wall_ = ros::WallTime::now();
  publishStep(current_stamp_);
}

void PlantSimulator::publishStep(const ros::Time& stamp) {
  if (publish_clock_) {
    rosgraph_msgs::Clock clock;
    clock.clock = stamp;
    clock_publisher_.publish(clock);
  }
  const double tau = scenarioTime();
  std_msgs::Header header;
  header.stamp = stamp;
  header.frame_id = world_frame_;

  body_->update(plant_->state());
  std::vector<Obstacle> obstacles = obstaclesAt(scenario_.obstacles, tau);
  // Shared pointers: in one nodelet manager the other nodelets get them without a copy.
  obstacle_publisher_.publish(boost::make_shared<ObstacleArray>(toMsg(obstacles, header)));
  // The true clearance counts the static workspace too (the controller has it from its own
  // configuration, not from this topic).
  obstacles.insert(obstacles.end(), workspace_.begin(), workspace_.end());
  if (!obstacles.empty()) {
    body_->samplePositions(&true_samples_);
    collision_world_->updateBody(true_samples_);
    collision_world_->setObstacles(obstacles);
    std_msgs::Float64 clearance;
    clearance.data = collision_world_->minClearance();
    min_clearance_ = std::min(min_clearance_, clearance.data);
    clearance_publisher_.publish(clearance);
  }

  // The scenario's target before the frame that leads to the command that follows it: the
  // moving circle of Fig. 5 every step, a static target once (it moves on at velocity 0).
  Eigen::Vector3d target, target_velocity;
  if (scenario_.targetAt(tau, &target, &target_velocity) &&
      (!target_published_ || !target_velocity.isZero(0.0))) {
    target_published_ = true;
    TargetState msg;
    msg.header = header;
    msg.position = toPoint(target);
    msg.velocity = toVector3(target_velocity);
    target_publisher_.publish(msg);
  }

  TendonStateData truth;
  truth.num_segments = truth.active_segments = manipulator_parameters_.num_segments;
  truth.deviations = plant_->state();
  truth.tip_positions = body_->tipPositions();
  const auto truth_msg = boost::make_shared<TendonState>(toMsg(truth, header));
  state_publisher_.publish(truth_msg);
  if (publish_measured_state_) encoder_publisher_.publish(truth_msg);  // ideal encoders
  // Frames and markers only for someone who looks (rviz, a recorder): they cost every step.
  const bool want_markers = marker_publisher_.getNumSubscribers() > 0;
  std::vector<Eigen::Isometry3d> sample_poses;
  if (want_markers || tf_publisher_->wanted()) {
    for (const BackbonePoint& p : kinematics_->backboneSamples()) {
      sample_poses.push_back(body_->pose(p));
    }
    tf_publisher_->publish(sample_poses, stamp);
  }
  if (want_markers) {
    visualization_msgs::MarkerArray markers;
    std::vector<Eigen::Vector3d> backbone, tips;
    for (const Eigen::Isometry3d& pose : sample_poses) backbone.push_back(pose.translation());
    for (int i = 0; i < kinematics_->numSegments(); ++i) {
      tips.push_back(body_->tipPositions().segment<3>(3 * i));
    }
    markers.markers = bodyMarkers(backbone, tips, header, "true_body",
                                  collision_world_->bodyRadius(), colors::trueBody());
    if (scenario_.mode == ScenarioMode::kCircle) {
      markers.markers.push_back(circleMarker(header, scenario_.circle));
    }
    marker_publisher_.publish(markers);
  }

  // Last: the tracker frame drives the estimator and, through it, the controller.
  const auto frame =
      boost::make_shared<TipPositions>(toMsg(tracker_->measureAt(body_->sensorPositions()), header));
  frame_stamp_ = stamp;
  frame_answered_ = false;
  frame_wall_ = ros::WallTime::now();
  tracker_publisher_.publish(frame);

  if (publish_clock_) waiting_for_command_ = true;
  if (scenario_.duration > 0.0 && tau >= scenario_.duration - 1e-9) stop();
}

void PlantSimulator::stop() {
  finished_ = true;
  waiting_for_command_ = false;
  lockstep_timer_.stop();
  timer_.stop();
  const double wall = (ros::WallTime::now() - run_begin_).toSec();
  ROS_INFO(
      "plant simulator: scenario '%s' finished after %.3f s (%ld steps) in %.3f s wall (%.1f x "
      "real time); minimum clearance %.4f m; %ld commands rejected, %ld steps without a command; "
      "loop latency (tracker frame published -> its command received, wall) p50 %.3f ms, p99 "
      "%.3f ms, max %.3f ms over %ld commands",
      scenario_.name.c_str(), scenarioTime(), step_, wall, wall > 0.0 ? scenarioTime() / wall : 0.0,
      min_clearance_, rejected_commands_, missed_commands_, 1e3 * loopLatencyPercentile(0.5),
      1e3 * loopLatencyPercentile(0.99), 1e3 * latency_max_, latency_count_);
  // Let the last messages leave before the node (required in the launch files) ends the run.
  stop_timer_ = node_handle_.createWallTimer(
      ros::WallDuration(1.0), [](const ros::WallTimerEvent&) { ros::shutdown(); }, true);
}

}  // namespace ros_glue
}  // namespace continuum_navigation
