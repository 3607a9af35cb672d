/**
 * @file look_ahead.hpp
 * @brief Look-ahead (AvoidanceParameters::prediction_horizon, not in the paper): rho and
 *        d rho / d p of Eq. 13 measured to the volume each obstacle sweeps over the horizon
 *        (Obstacle::sweptVolume), so that the arm gives way before the obstacle arrives.
 */
#pragma once

#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/obstacle.hpp"

#include <cstddef>
#include <vector>

namespace continuum_navigation {

class LookAhead {
 public:
  /// @param horizon look-ahead h [s], >= 0 (0: the obstacles as they are now, Eq. 13).
  explicit LookAhead(double horizon) : horizon_(horizon) {}

  /// Puts into `world` the obstacles, or with h > 0 the pieces of the volumes they sweep over
  /// the next h seconds at their current velocities.
  void setObstacles(const std::vector<Obstacle>& obstacles, CollisionWorld* world);

  /**
   * @brief Distance from the body of `world` to obstacle i of the last setObstacles(): to the
   *        closest of its swept pieces with h > 0 (rho [m], d rho / d p, nearest points).
   */
  BodyDistance distance(const CollisionWorld& world, std::size_t i) const;

  /// A lower bound on distance(world, i).distance [m] (CollisionWorld::distanceLowerBound of
  /// its pieces).
  double distanceLowerBound(const CollisionWorld& world, std::size_t i) const;

  double horizon() const { return horizon_; }

 private:
  double horizon_;
  std::vector<Obstacle> swept_;   // pieces of the swept volumes (h > 0)
  std::vector<Obstacle> pieces_;  // one obstacle's pieces, storage kept between steps
  // Obstacle i's pieces are swept_[first_piece_[i]] to swept_[first_piece_[i + 1] - 1].
  std::vector<std::size_t> first_piece_;
};

}  // namespace continuum_navigation
