/**
 * @file lateral_escape.hpp
 * @brief Sideways escape (AvoidanceParameters::lateral_escape, not in the paper): the push of
 *        Eq. 13 turned out of the path of an obstacle that comes toward the body point.
 */
#pragma once

#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/obstacle.hpp"

#include <Eigen/Core>

namespace continuum_navigation {
namespace lateral_escape {

/**
 * @brief The push direction: d rho / d p without `lateral` times its component along the
 *        obstacle's velocity, when the obstacle comes toward the body point; unchanged for a
 *        static or receding obstacle. Unit.
 * @param obstacle its velocity at distance.obstacle_point decides the path [m/s].
 * @param distance body-obstacle distance with d rho / d p as `normal` (unit).
 * @param lateral fraction of the along-path component removed [-], in [0, 1].
 */
Eigen::Vector3d lateralNormal(const Obstacle& obstacle, const BodyDistance& distance,
                              double lateral);

}  // namespace lateral_escape
}  // namespace continuum_navigation
