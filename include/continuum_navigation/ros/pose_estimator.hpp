/**
 * @file pose_estimator.hpp
 * @brief ROS node: the multi-stage EKF (Algorithm 1) on the EM tracker frames and the tendon
 *        velocity commands; estimated state, tf frames of the estimated body, tip covariance
 *        and diagnostics.
 *
 * Each tracker frame y_{k+1} (stamp t_{k+1}) is processed with the command u_k stamped t_k,
 * the one the plant applied between the two frames (Eq. 6). If that command has not arrived yet
 * while a controller is connected, the frame is held for at most ~command_wait wall seconds, so
 * the result does not depend on which of the two messages the network delivers first.
 *
 * The filter predicts over the interval between the frames' stamps (at most
 * `~max_frame_interval`); a stamp further back than `~time_jump_tolerance` restarts the estimate.
 * Frames in another frame than `~world_frame` are transformed with tf, never waiting. Beside the
 * filter, a FollowingCheck compares the tips' commanded and measured motion (stalled actuator,
 * frozen sensor). docs/fault_handling.md.
 *
 * The diagnostics go out from a ROS timer at the tracker rate, not from the frames, so that a
 * silent tracker shows on /diagnostics: WARN after `~tracker_timeout` without a frame, ERROR
 * after ten times that.
 *
 * The filter's noise, gates and activation thresholds (EstimatorParameters::visitLiveFields)
 * can change while it runs, through dynamic_reconfigure (LiveTuning, docs/live_tuning.md).
 */
#pragma once

#include "continuum_navigation/following_check.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/ros/backbone_tf.hpp"
#include "continuum_navigation/ros/live_tuning.hpp"
#include "continuum_navigation/ros/world_frame.hpp"

#include <continuum_navigation/TendonState.h>
#include <continuum_navigation/TendonVelocity.h>
#include <continuum_navigation/TipPositions.h>

#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/publisher.h>
#include <ros/ros.h>

#include <deque>
#include <memory>
#include <tuple>
#include <utility>

namespace continuum_navigation {
namespace ros_glue {

class PoseEstimator {
 public:
  /// @throws ParameterError on a bad parameter.
  PoseEstimator(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle);

 private:
  void onTipPositions(const TipPositions::ConstPtr& msg);
  void onCommand(const TendonVelocity::ConstPtr& msg);
  /// `~input: measured_state`: the arm's measured tendon deviations (the actuator bridge's).
  void onMeasuredState(const TendonState::ConstPtr& msg);
  /// The measured deviations at t [s], linear between the states around it (the newest one
  /// after it); false if the history does not reach back to t.
  bool measuredAt(double t, Eigen::VectorXd* deviations) const;
  /// u over the frame interval from the measured deviations at both of its ends [m/s].
  Eigen::VectorXd measuredInput(const ros::Time& stamp, double interval);
  void onCommandWait(const ros::WallTimerEvent& event);
  /// Diagnostics at the tracker rate; at once when the tracker's silence changes its level.
  void onDiagnosticTimer(const ros::TimerEvent& event);
  /// 0 fresh, 1 WARN (older than tracker_timeout_), 2 ERROR (older than 10 x), at ROS time now.
  int trackerSilence(const ros::Time& now) const;
  /// True if the input for the frame at `stamp` is yet to come: a controller is connected and
  /// its command for the previous frame is missing, or (`~input: measured_state`) no measured
  /// state has reached the frame's stamp yet.
  bool inputMissing(const ros::Time& stamp) const;
  void processPending();
  /// A frame stamped more than ~time_jump_tolerance before the previous one (a looping bag, a
  /// restarted driver): back to the start of Algorithm 1 on the new time line.
  void restartAfterTimeJump(const ros::Time& stamp, double back);
  /// The interval the filter predicts over for a frame at `stamp` [s]: since the previous
  /// frame, at most ~max_frame_interval; counts frames off the nominal rate.
  double predictionInterval(const ros::Time& stamp);
  /// What the following check reports, naming the tips (empty: every tip follows).
  std::string followingFault() const;
  /// Restarted by a time jump less than 1 s ago, or not fully active again since.
  bool restartedRecently(const ros::Time& now) const;
  /// The mean frame interval is off the nominal one (~expected_rate) by more than a factor 2.
  bool rateOff() const;
  void process(const TrackerFrame& frame, const ros::Time& stamp);
  void publish(const ros::Time& stamp);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);
  /// Live tuning: the filter keeps its state and stage (MultiStageEkf::retune); a new R also
  /// restarts the following check, whose thresholds scale with it.
  /// @throws std::invalid_argument naming the parameter; then nothing changes.
  void retune(const EstimatorParameters& parameters);

  ros::NodeHandle node_handle_;
  ros::NodeHandle private_node_handle_;
  std::unique_ptr<Kinematics> kinematics_;
  std::unique_ptr<MultiStageEkf> estimator_;
  std::unique_ptr<BackboneTfPublisher> tf_publisher_;
  std::unique_ptr<FollowingCheck> following_check_;  // tracker motion vs commanded motion
  FollowingCheckParameters following_parameters_;
  std::unique_ptr<LiveTuning<EstimatorParameters>> tuning_;  // dynamic_reconfigure (~estimator)
  std::unique_ptr<ChainState> check_chain_;          // the estimate before a step
  std::unique_ptr<WorldFrame> world_;  // tracker frames in another frame are moved into it
  std::string world_frame_ = "world";
  double command_timeout_ = 0.1;   // [s] ROS time: older commands count as zero
  double command_wait_ = 0.2;      // [s] wall: longest hold of a frame for its command
  double covariance_scale_ = 3.0;  // ellipsoid half axes in standard deviations [-]
  double tracker_timeout_ = 0.1;   // [s] ROS time: 4 tracker periods without a frame: WARN
  double max_frame_interval_ = 0.1;   // [s] longest interval the filter predicts over
  double time_jump_tolerance_ = 0.5;  // [s] a stamp further back than this restarts the estimate
  double nominal_interval_ = 0.025;   // [s] 1 / ~expected_rate

  ros::Publisher state_publisher_;
  ros::Publisher covariance_publisher_;
  ros::Publisher body_covariance_publisher_;  // ellipsoids at every backbone sample
  bool sample_covariance_ = true;  // ~sample_covariance: fill TendonState.sample_covariance
  ros::Subscriber tracker_subscriber_;
  ros::Subscriber command_subscriber_;
  ros::Subscriber measured_subscriber_;
  bool measured_input_ = false;  // ~input: measured_state instead of the commands
  std::deque<std::pair<double, Eigen::VectorXd>> measured_;  // (stamp [s], deviations [m])
  long rejected_states_ = 0;
  long uncovered_intervals_ = 0;  // frames without measured states around both ends
  ros::WallTimer wait_timer_;

  diagnostic_updater::Updater updater_;
  ros::Timer diagnostic_timer_;
  ros::Time frame_time_;            // ROS time the last tracker frame arrived (zero: none yet)
  /// trackerSilence(), rateOff(), restartedRecently(), no frame refused, faulty tips, as of the
  /// last diagnostics.
  std::tuple<int, bool, bool, bool, int> reported_{0, false, false, true, 0};
  double min_frequency_ = 0.0;
  double max_frequency_ = 0.0;
  std::unique_ptr<diagnostic_updater::HeaderlessTopicDiagnostic> input_diagnostic_;
  std::unique_ptr<diagnostic_updater::TopicDiagnostic> output_diagnostic_;

  Eigen::VectorXd command_;
  ros::Time command_stamp_;
  bool have_command_ = false;
  ros::Time previous_stamp_;
  bool have_previous_ = false;
  bool pending_ = false;
  TrackerFrame pending_frame_;
  ros::Time pending_stamp_;
  long rejected_frames_ = 0;
  long rejected_commands_ = 0;
  long late_commands_ = 0;
  long stale_frames_ = 0;
  long time_jumps_ = 0;
  long unknown_frame_frames_ = 0;  // frames refused: no transform from their frame_id
  std::string frame_error_;        // why the last frame was refused for its frame, or empty
  double last_jump_ = 0.0;      // [s] how far the last time jump went back (0: none)
  ros::Time jump_time_;         // ROS time of the restart: reported for 1 s, or until n = N
  ros::Time diagnostic_time_;   // ROS time of the last diagnostics tick
  long off_rate_frames_ = 0;    // intervals outside [0.5, 2] x the nominal one
  long long_intervals_ = 0;     // intervals bounded to max_frame_interval_
  double mean_interval_ = 0.0;  // [s] exponential mean of the frame intervals (0: none yet)
};

}  // namespace ros_glue
}  // namespace continuum_navigation
