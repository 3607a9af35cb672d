/**
 * @file escape_search.hpp
 * @brief Escape from a pinned pose (AvoidanceParameters::escape_horizon, not in the paper): when
 *        the tendon length limits block every direction that would increase rho, each tendon in
 *        turn is tried at full speed, and the candidate whose predicted pose keeps the largest
 *        clearance to the obstacles moved ahead replaces the command.
 */
#pragma once

#include "continuum_navigation/avoidance_diagnostics.hpp"
#include "continuum_navigation/avoidance_parameters.hpp"
#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/obstacle.hpp"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <memory>
#include <vector>

namespace continuum_navigation {

/// Instants at which a candidate's pose is checked, evenly over the horizon: enough that an
/// obstacle crossing the arm within the horizon is not stepped over between two of them.
constexpr std::size_t kEscapeInstants = 8;
/// A candidate replaces the command only if its predicted clearance is larger by this much [m]:
/// smaller gains are within the distance noise and would make the command chatter.
constexpr double kEscapeMargin = 1e-3;
/// Only obstacles within this fraction of rho0 count as pinning: farther ones still leave time
/// for the ordinary command to free the arm.
constexpr double kPinRangeFraction = 0.5;
/// A push realised by less than this fraction of what the velocity limit alone would leave is
/// pinned: the length limits, not the velocity limit, are what holds it back.
constexpr double kPinnedPushFraction = 0.25;

/// What the pin test found among the active obstacles.
struct PinTest {
  bool near = false;    ///< an active moving obstacle within kPinRangeFraction of its rho0
  bool pinned = false;  ///< one of those has its push pinned (pushPinned)
};

/**
 * @brief Whether the push n^T J_a u of one repulsion is pinned by the length limits: less than
 *        kPinnedPushFraction of the smaller of Eq. 13's push after the uniform velocity scaling
 *        and the largest push any command within the velocity limit gives, v_max |n^T J_a|_1.
 * @param gradient n = d rho / d p (unit); @param psp_jacobian J_a, 3 x m [m/m].
 * @param repulsive_velocity w p_dot_O of Eq. 13 [m/s]; @param velocity_scale of the limits (<= 1).
 * @param tendon_velocity_max v_max [m/s]; @param u the limited command, m [m/s].
 */
bool pushPinned(const Eigen::Vector3d& gradient, const Eigen::Matrix3Xd& psp_jacobian,
                const Eigen::Vector3d& repulsive_velocity, double velocity_scale,
                double tendon_velocity_max, const Eigen::VectorXd& u);

/**
 * @brief The pin test over every active moving obstacle within kPinRangeFraction of its range of
 *        influence (ObstacleInfluence::range_of_influence). A fixed obstacle does not count: it
 *        cannot run into an arm that stands still.
 * @param psp_jacobians J_a of obstacle i at index first + i.
 */
PinTest pinTest(const std::vector<ObstacleInfluence>& obstacles,
                const std::vector<Eigen::Matrix3Xd>& psp_jacobians, std::size_t first,
                double velocity_scale, const AvoidanceParameters& parameters,
                const Eigen::VectorXd& u);

class EscapeSearch {
 public:
  /// @param kinematics geometry; must outlive the search. @param parameters validated.
  EscapeSearch(const Kinematics& kinematics, const AvoidanceParameters& parameters);

  /// Instant k of the look-ahead, (k + 1) h / kEscapeInstants [s].
  double instant(std::size_t k) const;

  /// Moves the obstacles to every instant; predictedClearance() checks against these.
  void moveAhead(const std::vector<Obstacle>& obstacles);

  /**
   * @brief The smallest clearance to the moving obstacles moved ahead (moveAhead) of the poses
   *        that u held for h/8, 2h/8, ..., h leads to (tendons clamped to their limits) [m].
   *        Stops at the first instant at or below `give_up` [m] and returns that clearance; -inf
   *        for a pose the kinematics cannot represent or that comes within avoidance.min_distance
   *        of a fixed obstacle (Obstacle::moves): those are constraints of the escape, not what
   *        it gets away from, so a move is not traded toward the sphere for room from a plate.
   * @param estimated_state q_hat [m]; @param u command [m/s].
   */
  double predictedClearance(const Eigen::VectorXd& estimated_state, const Eigen::VectorXd& u,
                            double give_up);

  /**
   * @brief The escape move: u with one tendon set to +-v_max whose predicted clearance beats
   *        that of u by more than kEscapeMargin (the best such), else u; within the limits.
   * @param estimated_state q_hat [m]; @param u the limited command [m/s].
   * @param obstacles at the current time.
   */
  Eigen::VectorXd command(const Eigen::VectorXd& estimated_state, const Eigen::VectorXd& u,
                          const std::vector<Obstacle>& obstacles);

 private:
  AvoidanceParameters parameters_;
  int samples_per_segment_;
  // The instants in the order a candidate is checked at, and the clearance u had at each: the
  // candidates are checked at u's closest instant first, where one that cannot beat the best
  // usually shows it.
  std::array<std::size_t, kEscapeInstants> order_;
  std::array<double, kEscapeInstants> instant_clearance_;
  // Per instant, the pose a candidate command leads to and its backbone samples: candidates
  // differ in one tendon, so the segments below it are kept from the candidate before.
  std::vector<ChainState> predicted_chains_;
  std::vector<std::vector<Eigen::Vector3d>> predicted_samples_;
  // One world per instant, holding the obstacles moved there: set once per search, only the
  // body moves from candidate to candidate.
  std::vector<std::unique_ptr<CollisionWorld>> predicted_worlds_;
  std::vector<std::vector<Obstacle>> ahead_;  // the obstacles at each instant

  // predictedClearance() with the instants in order_; each instant's clearance is noted in
  // instant_clearance_.
  double clearanceInOrder(const Eigen::VectorXd& estimated_state, const Eigen::VectorXd& u,
                          double give_up);
};

}  // namespace continuum_navigation
