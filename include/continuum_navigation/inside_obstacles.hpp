/**
 * @file inside_obstacles.hpp
 * @brief Obstacles inside the estimated body, an input the potential field cannot act on: an
 *        obstacle that, as it is now, reaches the backbone of the estimated body (a sphere
 *        centred in the body, or a 10 m sphere that contains the whole arm) without having come
 *        there through the body's surface. The true body cannot be there unless the estimate is
 *        off by more than the body radius, and Eq. 13 has no direction out of it (none at all for
 *        an obstacle that contains the arm), so the controller holds (u = 0) while one is there.
 *
 * A shallower overlap (the obstacle reaches into the body capsules but not the backbone) is what
 * an estimate a few millimetres off beside a close obstacle looks like; Eq. 13 pushes it out along
 * d rho / d p as usual (CollisionWorld measures the depth exactly there). An obstacle that goes on
 * from such an overlap to the backbone (one that moves through the body: a collision under way)
 * is pushed out as well; it is inside only if it reaches the backbone from outside the body in
 * one step, or is there when first seen.
 */
#pragma once

#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/obstacle.hpp"

#include <set>
#include <string>
#include <vector>

namespace continuum_navigation {

class InsideObstacles {
 public:
  /// @param kinematics geometry; must outlive this object. @param body_radius [m], > 0.
  InsideObstacles(const Kinematics& kinematics, double body_radius);

  /**
   * @brief Which obstacles are inside the body this step: as they are now they reach its
   *        backbone (BodyDistance::reaches_backbone), and they did not overlap the body without
   *        being inside in the step before. Obstacles are followed from step to step by id (by
   *        index when the id is empty).
   * @param chain the estimated body, all N segments.
   * @param obstacles the obstacles as they are now.
   * @param measured the controller's distance to each obstacle: to the obstacle itself, or with
   *        the look-ahead to the volume it sweeps, which contains it; only an obstacle whose
   *        measured volume overlaps the body is measured again as it is now.
   * @param measured_now whether `measured` is to the obstacles as they are now (no look-ahead).
   * @return one flag per obstacle, in input order.
   * @throws std::invalid_argument if the sizes differ.
   */
  const std::vector<bool>& find(const ChainState& chain, const std::vector<Obstacle>& obstacles,
                                const std::vector<BodyDistance>& measured, bool measured_now);

  /// Forgets which obstacles overlapped the body (e.g. after a gap in the estimates).
  void reset() { overlapping_.clear(); }

 private:
  CollisionWorld world_;  // the body and the obstacles as they are now, set only when needed
  std::vector<bool> inside_;
  // Obstacles (id, or "#index") that overlapped the body in the last step without being inside.
  std::set<std::string> overlapping_, next_overlapping_;
};

}  // namespace continuum_navigation
