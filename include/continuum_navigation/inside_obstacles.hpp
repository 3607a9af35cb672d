/**
 * @file inside_obstacles.hpp
 * @brief Obstacles inside the estimated body, an input the potential field cannot act on: an
 *        obstacle that, as it is now, reaches the backbone of the estimated body (a sphere
 *        centred in the body, or a 10 m sphere that contains the whole arm) when it is first
 *        seen, or from beyond rho0 within one step. The true body cannot be there unless the
 *        estimate is off by more than the body radius, and Eq. 13 has no direction out of it
 *        (none at all for an obstacle that contains the arm), so the controller holds (u = 0)
 *        while one is there.
 *
 * A shallower overlap (the obstacle reaches into the body capsules but not the backbone) is what
 * an estimate a few millimetres off beside a close obstacle looks like; Eq. 13 pushes it out along
 * d rho / d p as usual (CollisionWorld measures the depth exactly there). So is an obstacle that
 * reaches the backbone while the controller was already repelling it (within rho0 in the step
 * before): a collision under way (in simulation obstacles pass through the body), where holding
 * would only let it in deeper.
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
  /**
   * @param kinematics geometry; must outlive this object.
   * @param body_radius [m], > 0. @param rho0 range of influence of Eq. 13 [m], > 0.
   */
  InsideObstacles(const Kinematics& kinematics, double body_radius, double rho0);

  /**
   * @brief Which obstacles are inside the body this step: as they are now they reach its
   *        backbone (BodyDistance::reaches_backbone), and in the step before they were not
   *        within rho0 of it (or were inside). Obstacles are followed from step to step by id (by
   *        index when the id is empty).
   * @param chain the estimated body, all N segments.
   * @param obstacles the obstacles as they are now.
   * @param measured the controller's distance to each obstacle: to the obstacle itself, or with
   *        the look-ahead to the volume it sweeps, which contains it; only an obstacle whose
   *        measured volume reaches the backbone is measured again as it is now.
   * @param measured_now whether `measured` is to the obstacles as they are now (no look-ahead).
   * @param indices what follows an obstacle without an id from step to step, one per obstacle
   *        (a scene's indices when the obstacles are the part of it near the body); nullptr:
   *        its index in `obstacles`.
   * @return one flag per obstacle, in input order.
   * @throws std::invalid_argument if the sizes differ.
   */
  const std::vector<bool>& find(const ChainState& chain, const std::vector<Obstacle>& obstacles,
                                const std::vector<BodyDistance>& measured, bool measured_now,
                                const std::vector<std::size_t>* indices = nullptr);

  /// Forgets which obstacles were near the body (e.g. after a gap in the estimates).
  void reset() { near_.clear(); }

 private:
  double rho0_;
  CollisionWorld world_;  // the body and the obstacles as they are now, set only when needed
  std::vector<bool> inside_;
  // Obstacles (id, or "#index") within rho0 of the body in the last step, and not inside.
  std::set<std::string> near_, next_near_;
};

}  // namespace continuum_navigation
