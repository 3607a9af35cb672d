/**
 * @file conversions.hpp
 * @brief Conversions between the package's messages and Eigen / core structs.
 *
 * Every fromMsg() checks sizes and finiteness and reports a reason instead of throwing, so that
 * a node can drop a bad input with a throttled warning and count it.
 */
#pragma once

#include "continuum_navigation/simulation/em_tracker.hpp"
#include "continuum_navigation/obstacle.hpp"

#include <continuum_navigation/ObstacleArray.h>
#include <continuum_navigation/TendonState.h>
#include <continuum_navigation/TendonVelocity.h>
#include <continuum_navigation/TipPositions.h>

#include <geometry_msgs/Point.h>
#include <geometry_msgs/Vector3.h>
#include <ros/time.h>
#include <std_msgs/Header.h>
#include <Eigen/Core>

#include <string>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

/// later - earlier [s]. Not through ros::Duration, which throws for stamps more than 2^31 s
/// apart: a stamp from a message must not end a node.
inline double secondsBetween(const ros::Time& later, const ros::Time& earlier) {
  return later.toSec() - earlier.toSec();
}

/// How far [s] a node's simulated clock can lag the stamps of the messages it receives: roscpp
/// takes /clock in its own thread, which under load falls behind by tens of steps. A stamp
/// further ahead is a lagging clock only if it also lies beyond the highest time the clock has
/// shown (leavesTimeLine()).
constexpr double kMaxClockLag = 2.0;

/// The largest lead [s] of a stamp that a lagging simulated clock explains: a /clock thread
/// starved for longer has stopped, and a stamp further ahead is of another clock (a driver
/// stamping wall-clock time into a simulated-time system).
constexpr double kMaxLaggingClockLead = 60.0;

/**
 * @brief Whether a stamp [s] ahead of the local clock now [s] is not of the clock's time line:
 *        it leads by more than kMaxLaggingClockLead, or it leads by more than kMaxClockLag, the
 *        clock has jumped back by more than kMaxClockLag from the highest time [s] it has shown,
 *        and the stamp lies within kMaxClockLag of that highest time, as a message sent before
 *        the jump does. Any other lead is the clock lagging (a starved /clock thread while a lock
 *        step runs at a hundred steps per second or more), also a lead of exactly kMaxClockLag.
 */
inline bool leavesTimeLine(double stamp, double now, double highest) {
  const double lead = stamp - now;
  if (!(lead > kMaxClockLag)) return false;
  if (lead > kMaxLaggingClockLead) return true;
  // Without a jump back (highest == now) the stamp can lie within kMaxClockLag of the highest
  // time only to rounding: the jump itself must exceed the lag a clock may have.
  return highest - now > kMaxClockLag && stamp - highest <= kMaxClockLag;
}

/**
 * @brief The ROS time at which a message stamped `stamp` counts as received.
 *
 * In simulated time every stamp is on the one /clock, so a stamp ahead of the local clock (and
 * not of a time line it has left, leavesTimeLine()) says the local clock lags, and the stamp is
 * used. In wall time, or for any other stamp: ros::Time::now().
 */
ros::Time receiptTime(const ros::Time& stamp);

/**
 * @brief In simulated time, whether a message stamped `stamp` belongs to a time line the local
 *        clock has left (it jumped back, e.g. a restarted simulation; leavesTimeLine() against
 *        the highest ROS time this process has seen here), which must not be answered (its
 *        answer would carry that future stamp).
 */
bool fromAbandonedTimeLine(const ros::Time& stamp);

geometry_msgs::Point toPoint(const Eigen::Vector3d& p);
geometry_msgs::Vector3 toVector3(const Eigen::Vector3d& v);
Eigen::Vector3d toEigen(const geometry_msgs::Point& p);
Eigen::Vector3d toEigen(const geometry_msgs::Vector3& v);

/// One tracker frame as a message; invalid sensors keep NaN positions and valid = false.
TipPositions toMsg(const TrackerFrame& frame, const std_msgs::Header& header);

/**
 * @brief Message -> tracker frame (3 N positions [m], NaN where a sensor is flagged invalid).
 * @return false (and *reason) on a wrong sensor count or a `valid` array of another length.
 *         A non-finite position flagged valid is passed on: the estimator drops and counts that
 *         tip (MultiStageEkf::rejectedMeasurements()).
 */
bool fromMsg(const TipPositions& msg, int num_segments, TrackerFrame* frame, std::string* reason);

/// Tendon velocity command u [m/s] with its gate weight w (Eq. 15).
TendonVelocity toMsg(const Eigen::VectorXd& velocities, double gate,
                     const std_msgs::Header& header);

/// @return false (and *reason) unless the command has 3 N finite entries.
bool fromMsg(const TendonVelocity& msg, int num_segments, Eigen::VectorXd* velocities,
             std::string* reason);

/// Contents of a TendonState message in Eigen form (true or estimated state).
struct TendonStateData {
  int num_segments = 0;                         ///< N
  int active_segments = 0;                      ///< n <= N
  Eigen::VectorXd deviations;                   ///< 3 n tendon deviations [m]
  Eigen::MatrixXd covariance;                   ///< 3n x 3n [m^2]; empty for the true state
  Eigen::VectorXd tip_positions;                ///< 3 n stacked tip positions in the world [m]
  std::vector<Eigen::Matrix3d> tip_covariance;  ///< n position covariances [m^2]; may be empty
  double estimation_error = 0.0;                ///< epsilon of Eq. 15 [m]
  /// Position covariance of every backbone sample of the active segments [m^2]; may be empty.
  std::vector<Eigen::Matrix3d> sample_covariance;
};

TendonState toMsg(const TendonStateData& data, const std_msgs::Header& header);

/**
 * @brief Message -> data, checking that n is in [1, N], every array has the size n implies
 *        (covariances may be empty) and every number is finite.
 */
bool fromMsg(const TendonState& msg, int num_segments, TendonStateData* data, std::string* reason);

/// fromMsg() of a state that must hold all N segments (a measured state of the actuators, not
/// a partial estimate).
bool fullStateFromMsg(const TendonState& msg, int num_segments, TendonStateData* data,
                      std::string* reason);

/// Obstacles at their reference_time as one array (each pose moved to the array's stamp by the
/// caller, e.g. with obstaclesAt()).
ObstacleArray toMsg(const std::vector<Obstacle>& obstacles, const std_msgs::Header& header);

/**
 * @brief Array -> core obstacles with reference_time = header.stamp [s], validated.
 * @return false (and *reason) on an unknown shape, a wrong dimension count or a non-finite or
 *         non-positive value.
 */
bool fromMsg(const ObstacleArray& msg, std::vector<Obstacle>* obstacles, std::string* reason);

/// True if every entry of the vector is finite.
bool allFinite(const std::vector<double>& values);

}  // namespace ros_glue
}  // namespace continuum_navigation
