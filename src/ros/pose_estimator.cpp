#include "continuum_navigation/ros/pose_estimator.hpp"

#include "continuum_navigation/ros/conversions.hpp"
#include "continuum_navigation/ros/diagnostics.hpp"
#include "continuum_navigation/ros/markers.hpp"
#include "continuum_navigation/ros/parameters.hpp"
#include "continuum_navigation/ros/world_frame.hpp"
#include "continuum_navigation/validation.hpp"

#include <boost/make_shared.hpp>
#include <continuum_navigation/TendonState.h>

#include <visualization_msgs/MarkerArray.h>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cstdio>

namespace continuum_navigation {
namespace ros_glue {
namespace {

/// Ellipsoid of a 3 x 3 position covariance: half axes scale * standard deviations.
visualization_msgs::Marker covarianceMarker(const std_msgs::Header& header, int id,
                                            const Eigen::Vector3d& centre,
                                            const Eigen::Matrix3d& covariance, double scale,
                                            const std::string& ns) {
  visualization_msgs::Marker m =
      makeMarker(header, ns, id, visualization_msgs::Marker::SPHERE, colors::covariance());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(
      0.5 * (covariance + covariance.transpose()));
  Eigen::Matrix3d axes = solver.eigenvectors();
  if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);  // a rotation, not a reflection
  const Eigen::Vector3d stddev = solver.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const Eigen::Quaterniond q(axes);
  m.pose.position = toPoint(centre);
  m.pose.orientation.w = q.w();
  m.pose.orientation.x = q.x();
  m.pose.orientation.y = q.y();
  m.pose.orientation.z = q.z();
  // A floor keeps a converged ellipsoid visible.
  m.scale.x = std::max(2.0 * scale * stddev[0], 1e-4);
  m.scale.y = std::max(2.0 * scale * stddev[1], 1e-4);
  m.scale.z = std::max(2.0 * scale * stddev[2], 1e-4);
  return m;
}

}  // namespace

PoseEstimator::PoseEstimator(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle)
    : node_handle_(node_handle),
      private_node_handle_(private_node_handle),
      updater_(node_handle, private_node_handle) {
  const ParameterReader reader(private_node_handle_);
  const ManipulatorParameters manipulator = loadManipulatorParameters(reader);
  const EstimatorParameters parameters =
      loadEstimatorParameters(reader, manipulator.segment_length);
  following_parameters_ = loadFollowingCheckParameters(reader);
  std::string frame_prefix = "estimated";
  double expected_rate = 1.0 / parameters.dt;
  reader.get("world_frame", &world_frame_);
  reader.get("frame_prefix", &frame_prefix);
  reader.get("command_timeout", &command_timeout_);
  reader.get("command_wait", &command_wait_);
  reader.get("covariance_scale", &covariance_scale_);
  reader.get("expected_rate", &expected_rate);
  reader.get("sample_covariance", &sample_covariance_);
  reader.get("tracker_timeout", &tracker_timeout_);
  reader.get("max_frame_interval", &max_frame_interval_);
  reader.get("time_jump_tolerance", &time_jump_tolerance_);
  std::string input = "command";
  reader.get("input", &input);
  if (input != "command" && input != "measured_state") {
    throw ParameterError("parameter " + reader.resolve("input") + " = '" + input +
                         "' is not one of 'command', 'measured_state'");
  }
  measured_input_ = input == "measured_state";
  validateParameters(reader, [&] {
    using namespace validation;
    requirePositive(reader.resolve("command_timeout"), command_timeout_);
    requireNonNegative(reader.resolve("command_wait"), command_wait_);
    requirePositive(reader.resolve("covariance_scale"), covariance_scale_);
    requirePositive(reader.resolve("expected_rate"), expected_rate);
    requirePositive(reader.resolve("tracker_timeout"), tracker_timeout_);
    requireInRange(reader.resolve("max_frame_interval"), max_frame_interval_, 1e-6, 3600.0);
    requireNonNegative(reader.resolve("time_jump_tolerance"), time_jump_tolerance_);
  });
  nominal_interval_ = 1.0 / expected_rate;
  const std::uint32_t queue_size = loadQueueSize(reader);
  reader.declare("diagnostic_period");  // read by diagnostic_updater
  reader.refuseUnknown();

  world_ = std::make_unique<WorldFrame>(world_frame_);
  kinematics_ = std::make_unique<Kinematics>(manipulator);
  estimator_ = std::make_unique<MultiStageEkf>(*kinematics_, parameters);
  tf_publisher_ = std::make_unique<BackboneTfPublisher>(*kinematics_, world_frame_, frame_prefix);
  following_check_ = std::make_unique<FollowingCheck>(
      manipulator.num_segments, parameters.measurement_noise, following_parameters_);
  check_chain_ = std::make_unique<ChainState>(*kinematics_);
  command_ = Eigen::VectorXd::Zero(kinematics_->stateSize());
  tuning_ = std::make_unique<LiveTuning<EstimatorParameters>>(
      private_node_handle_, parameters,
      [this](const EstimatorParameters& parameters) { retune(parameters); });

  state_publisher_ = node_handle_.advertise<TendonState>("estimated_state", queue_size);
  covariance_publisher_ = private_node_handle_.advertise<visualization_msgs::MarkerArray>(
      "tip_covariance", queue_size);
  body_covariance_publisher_ = private_node_handle_.advertise<visualization_msgs::MarkerArray>(
      "body_covariance", queue_size);
  tracker_subscriber_ = node_handle_.subscribe("tracker/tip_positions", queue_size,
                                               &PoseEstimator::onTipPositions, this,
                                               ros::TransportHints().tcpNoDelay());
  command_subscriber_ =
      node_handle_.subscribe("tendon_velocity", queue_size, &PoseEstimator::onCommand, this,
                             ros::TransportHints().tcpNoDelay());
  if (measured_input_) {
    measured_subscriber_ =
        node_handle_.subscribe("measured_state", queue_size, &PoseEstimator::onMeasuredState,
                               this, ros::TransportHints().tcpNoDelay());
  }

  // Diagnostics: the estimator's own state, the tracker input rate, the output rate.
  min_frequency_ = 0.9 * expected_rate;
  max_frequency_ = 1.1 * expected_rate;
  updater_.setHardwareID("none");
  updater_.add("pose estimation", this, &PoseEstimator::diagnose);
  const diagnostic_updater::FrequencyStatusParam frequency(&min_frequency_, &max_frequency_, 0.0,
                                                           40);
  input_diagnostic_ = std::make_unique<diagnostic_updater::HeaderlessTopicDiagnostic>(
      "tracker/tip_positions input", updater_, frequency);
  output_diagnostic_ = std::make_unique<diagnostic_updater::TopicDiagnostic>(
      "estimated_state output", updater_, frequency,
      diagnostic_updater::TimeStampStatusParam(-1.0, 0.5));
  // ROS time: follows /clock, so a lock-step run that waits is not a silent tracker.
  diagnostic_timer_ = node_handle_.createTimer(
      ros::Duration(silenceCheckPeriod(parameters.dt, tracker_timeout_)),
      &PoseEstimator::onDiagnosticTimer, this);
  ROS_INFO("pose estimator: %s activation, %d segments", toString(parameters.activation).c_str(),
           manipulator.num_segments);
}

void PoseEstimator::onTipPositions(const TipPositions::ConstPtr& msg) {
  input_diagnostic_->tick();
  frame_time_ = ros::Time::now();
  TrackerFrame frame;
  std::string reason;
  if (!fromMsg(*msg, kinematics_->numSegments(), &frame, &reason)) {
    ++rejected_frames_;
    ROS_WARN_THROTTLE(1.0, "pose estimator: ignoring tracker frame (%ld so far): %s",
                      rejected_frames_, reason.c_str());
    return;
  }
  Eigen::Isometry3d world_from_frame;
  if (!world_->lookup(msg->header.frame_id, &world_from_frame, &reason)) {
    ++unknown_frame_frames_;
    frame_error_ = reason;
    ROS_ERROR_THROTTLE(1.0, "pose estimator: ignoring tracker frame (%ld so far): %s",
                       unknown_frame_frames_, reason.c_str());
    return;
  }
  frame_error_.clear();
  if (fromAbandonedTimeLine(msg->header.stamp)) {
    ++stale_frames_;
    ROS_WARN_THROTTLE(1.0, "pose estimator: ignoring tracker frame stamped %.3f s, %.3f s ahead of "
                      "the ROS time: from before the clock jumped back",
                      msg->header.stamp.toSec(),
                      secondsBetween(msg->header.stamp, ros::Time::now()));
    return;
  }
  transformFrame(world_from_frame, &frame);
  if (pending_) processPending();  // a newer frame: stop waiting for the older one's command
  if (have_previous_ && msg->header.stamp <= previous_stamp_) {
    const double back = secondsBetween(previous_stamp_, msg->header.stamp);
    if (back <= time_jump_tolerance_) {
      ++stale_frames_;
      ROS_WARN_THROTTLE(1.0, "pose estimator: ignoring tracker frame at %.3f s, not after %.3f s",
                        msg->header.stamp.toSec(), previous_stamp_.toSec());
      return;
    }
    restartAfterTimeJump(msg->header.stamp, back);
  }
  if (inputMissing(msg->header.stamp)) {
    pending_ = true;
    pending_frame_ = frame;
    pending_stamp_ = msg->header.stamp;
    wait_timer_ = node_handle_.createWallTimer(ros::WallDuration(command_wait_),
                                               &PoseEstimator::onCommandWait, this, true);
    return;
  }
  process(frame, msg->header.stamp);
}

void PoseEstimator::onCommand(const TendonVelocity::ConstPtr& msg) {
  Eigen::VectorXd u;
  std::string reason;
  if (!fromMsg(*msg, kinematics_->numSegments(), &u, &reason)) {
    ++rejected_commands_;
    ROS_WARN_THROTTLE(1.0, "pose estimator: ignoring command (%ld so far): %s", rejected_commands_,
                      reason.c_str());
    return;
  }
  command_ = u;
  command_stamp_ = msg->header.stamp;
  have_command_ = true;
  if (pending_ && !inputMissing(pending_stamp_)) processPending();
}

void PoseEstimator::onMeasuredState(const TendonState::ConstPtr& msg) {
  TendonStateData data;
  std::string reason;
  if (!fullStateFromMsg(*msg, kinematics_->numSegments(), &data, &reason)) {
    ++rejected_states_;
    ROS_WARN_THROTTLE(1.0, "pose estimator: ignoring measured state (%ld so far): %s",
                      rejected_states_, reason.c_str());
    return;
  }
  const double stamp = msg->header.stamp.toSec();
  if (!measured_.empty() && stamp < measured_.back().first - time_jump_tolerance_) {
    measured_.clear();  // a new time line, as for the tracker's stamps
  }
  if (!measured_.empty() && stamp <= measured_.back().first) return;
  measured_.emplace_back(stamp, data.deviations);
  // Two seconds of history cover any frame the estimator still waits for.
  while (measured_.size() > 2 && measured_.front().first < stamp - 2.0) measured_.pop_front();
  if (pending_ && !inputMissing(pending_stamp_)) processPending();
}

bool PoseEstimator::measuredAt(double t, Eigen::VectorXd* deviations) const {
  if (measured_.empty() || t < measured_.front().first) return false;
  if (t >= measured_.back().first) {
    *deviations = measured_.back().second;
    return true;
  }
  // Linear between the two states around t.
  std::size_t k = 1;
  while (measured_[k].first < t) ++k;
  const auto& [t0, l0] = measured_[k - 1];
  const auto& [t1, l1] = measured_[k];
  const double share = t1 > t0 ? (t - t0) / (t1 - t0) : 1.0;
  *deviations = l0 + share * (l1 - l0);
  return true;
}

Eigen::VectorXd PoseEstimator::measuredInput(const ros::Time& stamp, double interval) {
  Eigen::VectorXd now;
  Eigen::VectorXd before;
  if (!have_previous_) return Eigen::VectorXd::Zero(command_.size());
  if (!measuredAt(stamp.toSec(), &now) || !measuredAt(previous_stamp_.toSec(), &before)) {
    ++uncovered_intervals_;
    ROS_WARN_THROTTLE(1.0, "pose estimator: no measured state around t = %.3f s: predicting with "
                      "u = 0 (%ld such frames)", stamp.toSec(), uncovered_intervals_);
    return Eigen::VectorXd::Zero(command_.size());
  }
  // The measured displacement over the interval the filter predicts over.
  return (now - before) / interval;
}

void PoseEstimator::onCommandWait(const ros::WallTimerEvent&) {
  if (!pending_) return;
  ++late_commands_;
  ROS_WARN_THROTTLE(1.0,
                    "pose estimator: no %s for t = %.3f s after %g s (wall); using the "
                    "latest one (%ld so far)",
                    measured_input_ ? "measured state" : "command",
                    (measured_input_ ? pending_stamp_ : previous_stamp_).toSec(), command_wait_,
                    late_commands_);
  processPending();
}

bool PoseEstimator::inputMissing(const ros::Time& stamp) const {
  if (measured_input_) {
    return have_previous_ && measured_subscriber_.getNumPublishers() > 0 &&
           (measured_.empty() || measured_.back().first < stamp.toSec());
  }
  return have_previous_ && command_subscriber_.getNumPublishers() > 0 &&
         (!have_command_ || command_stamp_ < previous_stamp_);
}

void PoseEstimator::processPending() {
  pending_ = false;
  wait_timer_.stop();
  process(pending_frame_, pending_stamp_);
}

void PoseEstimator::restartAfterTimeJump(const ros::Time& stamp, double back) {
  ++time_jumps_;
  ROS_WARN("pose estimator: tracker time jumped back %.3f s (%.3f s -> %.3f s): restarting the "
           "estimate (%ld time jumps so far)",
           back, previous_stamp_.toSec(), stamp.toSec(), time_jumps_);
  estimator_->reset();
  following_check_->reset();
  last_jump_ = back;
  jump_time_ = ros::Time::now();
  have_previous_ = false;
  // Commands, measured states and the interval statistics belong to the old time line.
  have_command_ = false;
  measured_.clear();
  pending_ = false;
  wait_timer_.stop();
  mean_interval_ = 0.0;
}

double PoseEstimator::predictionInterval(const ros::Time& stamp) {
  if (!have_previous_) return nominal_interval_;  // the first frame: nothing to measure yet
  const double interval = secondsBetween(stamp, previous_stamp_);
  // Frames off the nominal rate are counted; the filter still predicts over their interval.
  if (interval < 0.5 * nominal_interval_ || interval > 2.0 * nominal_interval_) {
    ++off_rate_frames_;
  }
  if (interval <= max_frame_interval_) {
    // A gap is counted below, not taken for the tracker's rate.
    mean_interval_ = mean_interval_ > 0.0 ? 0.9 * mean_interval_ + 0.1 * interval : interval;
    return interval;
  }
  // The command over a gap is unknown (the controller held or stopped): bound the prediction.
  ++long_intervals_;
  ROS_WARN_THROTTLE(1.0,
                    "pose estimator: %.3f s since the last tracker frame; predicting over %g s "
                    "(~max_frame_interval, %ld such gaps so far)",
                    interval, max_frame_interval_, long_intervals_);
  return max_frame_interval_;
}

void PoseEstimator::process(const TrackerFrame& frame, const ros::Time& stamp) {
  const double interval = predictionInterval(stamp);
  // u_k applies from its stamp until the next frame; an old one means the controller stopped.
  const bool fresh = have_command_ && secondsBetween(stamp, command_stamp_) <= command_timeout_;
  const Eigen::VectorXd u = measured_input_ ? measuredInput(stamp, interval)
                            : fresh         ? command_
                                            : Eigen::VectorXd::Zero(command_.size());
  // The tips' commanded displacement over the interval, J u dt at the estimate before the step.
  check_chain_->update(estimator_->fullState());
  const int active_before = estimator_->activeSegments();
  const Eigen::VectorXd commanded = check_chain_->tipJacobian() * (interval * u);
  try {
    estimator_->step(u, frame, interval);
  } catch (const std::invalid_argument& e) {
    ++rejected_frames_;
    ROS_WARN_THROTTLE(1.0, "pose estimator: step rejected: %s", e.what());
    return;
  }
  // The tips of the estimated segments, without the readings the outlier gate dropped: the
  // others have no gate, and no command moves the arm before every segment is estimated.
  TrackerFrame checked = frame;
  for (int i = 0; i < kinematics_->numSegments(); ++i) {
    if (i >= active_before || estimator_->ekf().gatedInLastUpdate(i)) checked.valid[i] = false;
  }
  following_check_->add(commanded, checked);
  if (following_check_->faultyTips() > 0) {
    ROS_ERROR_THROTTLE(1.0, "pose estimator: %s", followingFault().c_str());
  }
  previous_stamp_ = stamp;
  have_previous_ = true;
  publish(stamp);
}

void PoseEstimator::publish(const ros::Time& stamp) {
  std_msgs::Header header;
  header.stamp = stamp;
  header.frame_id = world_frame_;
  const int n = estimator_->activeSegments();
  TendonStateData data;
  data.num_segments = estimator_->numSegments();
  data.active_segments = n;
  data.deviations = estimator_->state();
  data.covariance = estimator_->covariance();
  data.tip_positions = estimator_->tipPositions().head(3 * n);
  const bool want_markers = covariance_publisher_.getNumSubscribers() > 0;
  visualization_msgs::MarkerArray markers;
  for (int i = 0; i < n; ++i) {
    data.tip_covariance.push_back(estimator_->tipCovariance(i));
    if (want_markers) {
      markers.markers.push_back(covarianceMarker(header, i, data.tip_positions.segment<3>(3 * i),
                                                 data.tip_covariance.back(), covariance_scale_,
                                                 "tip_covariance"));
    }
  }
  data.estimation_error = estimator_->estimationError();
  // The whole estimated body, not only the tips: what an obstacle margin must allow for.
  const bool want_body = body_covariance_publisher_.getNumSubscribers() > 0;
  visualization_msgs::MarkerArray body;
  const ChainState& chain = estimator_->ekf().chain();
  int id = 0;
  const std::vector<BackbonePoint> samples =
      sample_covariance_ ? kinematics_->backboneSamples(n) : std::vector<BackbonePoint>{};
  for (const BackbonePoint& point : samples) {
    data.sample_covariance.push_back(estimator_->positionCovariance(point));
    if (want_body) {
      body.markers.push_back(covarianceMarker(header, id++, chain.position(point),
                                              data.sample_covariance.back(), covariance_scale_,
                                              "body_covariance"));
    }
  }
  // A shared pointer: in one nodelet manager the controller gets it without a copy.
  state_publisher_.publish(boost::make_shared<TendonState>(toMsg(data, header)));
  if (want_body) body_covariance_publisher_.publish(body);
  output_diagnostic_->tick(stamp);
  tf_publisher_->publish(estimator_->ekf().chain(), stamp);
  if (want_markers) covariance_publisher_.publish(markers);
}

std::string PoseEstimator::followingFault() const {
  std::string text;
  char buffer[200];
  for (int i = 0; i < kinematics_->numSegments(); ++i) {
    switch (following_check_->verdict(i)) {
      case FollowingCheck::Verdict::kFollows:
        continue;
      case FollowingCheck::Verdict::kFrozen:
        std::snprintf(buffer, sizeof(buffer), "sensor %d frozen (the same reading %d times)", i,
                      following_check_->repeatedReadings(i) + 1);
        break;
      case FollowingCheck::Verdict::kNotFollowing:
        std::snprintf(buffer, sizeof(buffer), "tip %d moved %.1f mm where the commands move it "
                      "%.1f mm", i, 1e3 * following_check_->measuredDisplacement(i),
                      1e3 * following_check_->commandedDisplacement(i));
        break;
    }
    text += (text.empty() ? "" : "; ") + std::string(buffer);
  }
  if (text.empty()) return text;
  return "the tracker does not show the commanded motion (a stalled actuator, an arm moved by "
         "something else, or a frozen sensor): " + text;
}

bool PoseEstimator::restartedRecently(const ros::Time& now) const {
  return last_jump_ > 0.0 &&
         (estimator_->activeSegments() < estimator_->numSegments() ||
          secondsBetween(now, jump_time_) < 1.0);
}

bool PoseEstimator::rateOff() const {
  return mean_interval_ > 0.0 &&
         (mean_interval_ < 0.5 * nominal_interval_ || mean_interval_ > 2.0 * nominal_interval_);
}

int PoseEstimator::trackerSilence(const ros::Time& now) const {
  if (frame_time_.isZero()) return 0;  // "no tracker frame yet" is its own status
  // Negative when the ROS clock went back (a looping bag): a fresh frame will follow.
  const double age = secondsBetween(now, frame_time_);
  return age > 10.0 * tracker_timeout_ ? 2 : age > tracker_timeout_ ? 1 : 0;
}

void PoseEstimator::onDiagnosticTimer(const ros::TimerEvent&) {
  const ros::Time now = ros::Time::now();
  if (now.isZero()) return;  // sim time before the first /clock
  const bool time_went_back = now < diagnostic_time_;
  diagnostic_time_ = now;
  // The silence of a tracker is counted on the new time line from the jump on.
  if (time_went_back && !frame_time_.isZero()) frame_time_ = now;
  updateDiagnostics(updater_,
                    std::make_tuple(trackerSilence(now), rateOff(), restartedRecently(now),
                                    frame_error_.empty(), following_check_->faultyTips()),
                    &reported_, time_went_back);
}

void PoseEstimator::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
  const int n = estimator_->activeSegments();
  const int total = estimator_->numSegments();
  const ros::Time now = ros::Time::now();
  const int silence = trackerSilence(now);
  if (frame_time_.isZero()) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no tracker frame yet");
  } else if (silence > 0) {
    status.summaryf(silence > 1 ? diagnostic_msgs::DiagnosticStatus::ERROR
                                : diagnostic_msgs::DiagnosticStatus::WARN,
                    "no tracker frame for %.3f s", secondsBetween(now, frame_time_));
  } else if (!frame_error_.empty()) {
    status.summaryf(diagnostic_msgs::DiagnosticStatus::ERROR, "tracker frames refused: %s",
                    frame_error_.c_str());
  } else if (!have_previous_) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no tracker frame processed yet");
  } else if (following_check_->faultyTips() > 0) {
    status.summary(diagnostic_msgs::DiagnosticStatus::ERROR, followingFault());
  } else if (rateOff()) {
    status.summaryf(diagnostic_msgs::DiagnosticStatus::WARN,
                    "tracker frames every %.1f ms, nominal %.1f ms (~expected_rate): predicting "
                    "over the measured interval",
                    1e3 * mean_interval_, 1e3 * nominal_interval_);
  } else if (restartedRecently(now)) {
    status.summaryf(diagnostic_msgs::DiagnosticStatus::WARN,
                    "estimate restarted: the tracker time jumped back %.3f s (%d of %d segments "
                    "estimated)",
                    last_jump_, n, total);
  } else if (n < total) {
    status.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "estimating %d of %d segments", n,
                    total);
  } else {
    status.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "all %d segments estimated", total);
  }
  status.add("active segments", n);
  status.add("segments", total);
  status.add("last tracker frame age [s]",
             frame_time_.isZero() ? -1.0 : secondsBetween(now, frame_time_));
  status.add("epsilon [m]", estimator_->estimationError());
  status.add("activation", toString(estimator_->parameters().activation));
  status.add("steps", estimator_->steps());
  status.add("rejected tracker frames", rejected_frames_);
  status.add("stale tracker frames", stale_frames_);
  status.add("tracker frames in a frame without a transform", unknown_frame_frames_);
  status.add("tracker time jumps (estimate restarted)", time_jumps_);
  status.add("frames off the nominal interval", off_rate_frames_);
  status.add("mean frame interval [s]", mean_interval_);
  status.add("gaps longer than max_frame_interval", long_intervals_);
  status.add("rejected tips (non-finite)", estimator_->rejectedMeasurements());
  status.add("missing tips (dropout)", estimator_->missingMeasurements());
  status.add("outlier tips (gated)", estimator_->gatedMeasurements());
  status.add("tips re-acquired after the gate", estimator_->reacquisitions());
  const Eigen::VectorXd& modes = estimator_->ekf().modeProbabilities();
  if (modes.size() > 1) {
    // Mode j walks with Q process_noise_mode_ratio^j: the first is the configured Q.
    std::string probabilities;
    for (Eigen::Index j = 0; j < modes.size(); ++j) {
      probabilities += (j ? " " : "") + std::to_string(modes[j]);
    }
    status.add("process noise mode probabilities (Q, Q ratio, ...)", probabilities);
  }
  status.add("rejected commands", rejected_commands_);
  status.add("tips not following the commands", following_check_->faultyTips());
  status.add("frames processed without their command", late_commands_);
  if (measured_input_) {
    status.add("input", "measured_state");
    status.add("rejected measured states", rejected_states_);
    status.add("frames without measured states around them", uncovered_intervals_);
  }
  tuning_->report(status);
}

void PoseEstimator::retune(const EstimatorParameters& parameters) {
  const double old_noise = estimator_->parameters().measurement_noise;
  estimator_->retune(parameters);  // validates all of it first
  if (parameters.measurement_noise != old_noise) {
    following_check_ = std::make_unique<FollowingCheck>(
        estimator_->numSegments(), parameters.measurement_noise, following_parameters_);
  }
}

}  // namespace ros_glue
}  // namespace continuum_navigation
