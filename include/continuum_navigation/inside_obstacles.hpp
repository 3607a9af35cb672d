/**
 * @file inside_obstacles.hpp
 * @brief Obstacles inside the estimated body, an input the potential field cannot act on: an
 *        obstacle that, as it is now, reaches the backbone of the estimated body (a sphere
 *        centred in the body, or a 10 m sphere that contains the whole arm). The true body
 *        cannot be there unless the estimate is off by more than the body radius, and Eq. 13 has
 *        no direction out of it (none at all for an obstacle that contains the arm), so the
 *        controller holds (u = 0) while one is there.
 *
 * A shallower overlap (the obstacle reaches into the body capsules but not the backbone) is what
 * an estimate a few millimetres off beside a close obstacle looks like; Eq. 13 pushes it out along
 * d rho / d p as usual (CollisionWorld measures the depth exactly there).
 */
#pragma once

#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/obstacle.hpp"

#include <vector>

namespace continuum_navigation {

class InsideObstacles {
 public:
  /// @param kinematics geometry; must outlive this object. @param body_radius [m], > 0.
  InsideObstacles(const Kinematics& kinematics, double body_radius);

  /**
   * @brief Which obstacles, as they are now, reach the backbone of the body
   *        (BodyDistance::reaches_backbone).
   * @param chain the estimated body, all N segments.
   * @param obstacles the obstacles as they are now.
   * @param measured the controller's distance to each obstacle: to the obstacle itself, or with
   *        the look-ahead to the volume it sweeps, which contains it; only an obstacle whose
   *        measured volume reaches the backbone is measured again as it is now.
   * @param measured_now whether `measured` is to the obstacles as they are now (no look-ahead).
   * @return one flag per obstacle, in input order.
   * @throws std::invalid_argument if the sizes differ.
   */
  const std::vector<bool>& find(const ChainState& chain, const std::vector<Obstacle>& obstacles,
                                const std::vector<BodyDistance>& measured, bool measured_now);

 private:
  CollisionWorld world_;  // the body and the obstacles as they are now, set only when needed
  std::vector<bool> inside_;
};

}  // namespace continuum_navigation
