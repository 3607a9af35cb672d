/**
 * @file plant_simulator.hpp
 * @brief ROS node: the simulated manipulator (Eq. 6), its EM tracker, the scenario's moving
 *        obstacles and, optionally, the simulation clock.
 *
 * Two ways of running (docs/ros.md):
 * - `~publish_clock: false`: a ros::Timer at plant/dt steps the true state with the latest
 *   command (zero if it is older than ~command_timeout) and publishes; real time (or the time of
 *   another /clock).
 * - `~publish_clock: true` (needs /use_sim_time): the node owns /clock and runs in lock step:
 *   it publishes frame k at t_k, waits until the command stamped t_k arrives (at most
 *   ~lockstep_timeout wall seconds, checked every quarter of it, so 3/4 to all of it; then it
 *   applies zero), steps, advances the clock by dt.
 *   ~speed bounds the pace to speed x real time (0 = as fast as the pipeline answers), so a
 *   scenario runs faster than real time without dropping a message, deterministically.
 */
#pragma once

#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/simulation/em_tracker.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/simulation/plant.hpp"
#include "continuum_navigation/simulation/true_body.hpp"
#include "continuum_navigation/ros/backbone_tf.hpp"
#include "continuum_navigation/ros/scenario.hpp"

#include <continuum_navigation/TendonVelocity.h>

#include <ros/ros.h>

#include <array>
#include <cstdint>
#include <limits>
#include <memory>

namespace continuum_navigation {
namespace ros_glue {

class PlantSimulator {
 public:
  /// @throws ParameterError on a bad parameter.
  PlantSimulator(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle);

 private:
  void onCommand(const TendonVelocity::ConstPtr& msg);
  void onTimer(const ros::TimerEvent& event);
  void onStartupPoll(const ros::WallTimerEvent& event);
  void onLockstepTimeout(const ros::WallTimerEvent& event);
  /// Lock step: publishes the next frame at the pace ~speed allows.
  void scheduleNextStep();
  void publishNextStep();
  void stop();
  /// Steps the true state with u (lock step: the command of the frame just published).
  void advance(const Eigen::VectorXd& u);
  /// Publishes /clock (lock step), tracker frame, true state, obstacles, clearance, tf, markers
  /// for the current step; stops the run when the scenario's duration is over.
  void publishStep(const ros::Time& stamp);
  double scenarioTime() const { return step_ * plant_parameters_.dt; }
  /// Period [s, wall] of the lock step's check for a missing command: a quarter of the timeout.
  double lockstepCheckPeriod() const { return 0.25 * lockstep_timeout_; }
  /// The loop latency of a command that answers the last tracker frame: wall time from the
  /// frame's publication to the command's receipt [s]; published on ~loop_latency, counted.
  void noteLoopLatency(const ros::Time& command_stamp);
  /// Percentile p in [0, 1] of the loop latencies so far, to the histogram's bin [s].
  double loopLatencyPercentile(double p) const;

  ros::NodeHandle node_handle_;
  ros::NodeHandle private_node_handle_;
  ManipulatorParameters manipulator_parameters_;
  PlantParameters plant_parameters_;
  FixedScenario scenario_;
  std::vector<Obstacle> workspace_;  // static obstacles (~workspace), in the clearance
  std::unique_ptr<Kinematics> kinematics_;
  std::unique_ptr<Plant> plant_;
  std::unique_ptr<EmTracker> tracker_;
  std::unique_ptr<CollisionWorld> collision_world_;
  std::vector<Eigen::Vector3d> true_samples_;  // the true body's collision samples [m]
  std::unique_ptr<BackboneTfPublisher> tf_publisher_;
  std::unique_ptr<TrueBody> body_;  // ~plant/model: the chain, or the Cosserat rod

  std::string world_frame_ = "world";
  bool publish_clock_ = false;
  double speed_ = 1.0;
  bool recording_ = false;  // a recorder listens (launch: record:=); refuses speed 0 in lock step
  double command_timeout_ = 0.1;   // [s] ROS time
  double lockstep_timeout_ = 1.0;  // [s] wall
  double startup_timeout_ = 20.0;  // [s] wall
  double startup_delay_ = 0.5;     // [s] wall
  double start_time_ = 1.0;        // [s] first stamp of the simulated clock
  int wait_for_subscribers_ = 0;   // lock step: subscribers of true_state needed to start
  bool publish_measured_state_ = false;   // the true deviations also on measured_state
  int wait_for_encoder_subscribers_ = 0;  // ... and subscribers of measured_state needed to start

  ros::Publisher clock_publisher_;
  ros::Publisher tracker_publisher_;
  ros::Publisher state_publisher_;
  ros::Publisher encoder_publisher_;
  ros::Publisher obstacle_publisher_;
  ros::Publisher target_publisher_;
  bool target_published_ = false;  // a static target is sent once
  ros::Publisher clearance_publisher_;
  ros::Publisher loop_latency_publisher_;
  ros::Publisher marker_publisher_;
  ros::Subscriber command_subscriber_;
  ros::Timer timer_;
  ros::WallTimer startup_timer_;
  ros::WallTimer lockstep_timer_;
  ros::WallTimer pace_timer_;
  ros::WallTimer stop_timer_;

  long step_ = 0;
  ros::Time start_stamp_;
  ros::Time current_stamp_;
  ros::WallTime startup_begin_;
  ros::WallTime connected_since_;
  ros::WallTime last_step_wall_;
  ros::WallTime run_begin_;
  bool waiting_for_command_ = false;
  bool finished_ = false;
  Eigen::VectorXd command_;
  ros::Time command_stamp_;
  double min_clearance_ = std::numeric_limits<double>::infinity();
  long rejected_commands_ = 0;
  long missed_commands_ = 0;

  // Loop latency: the last tracker frame (stamp, wall time of its publication) and a histogram
  // of the latencies of the commands that answered frames, bins of kLatencyBin up to the last
  // bin (which holds everything beyond): bounded memory however long the run.
  static constexpr double kLatencyBin = 1e-5;  // [s]
  static constexpr std::size_t kLatencyBins = 10000;
  ros::Time frame_stamp_;
  ros::WallTime frame_wall_;
  bool frame_answered_ = true;
  std::array<std::uint32_t, kLatencyBins> latency_histogram_{};
  long latency_count_ = 0;
  double latency_max_ = 0.0;  // [s]
};

}  // namespace ros_glue
}  // namespace continuum_navigation
