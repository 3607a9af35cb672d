/**
 * @file obstacle_scene.hpp
 * @brief Obstacles kept from one control step to the next (a room, a rack, a crowd that is
 *        measured less often than the controller runs): validated once when set, moved to a
 *        step's time only when they may come near the body.
 *
 * AvoidanceController::step with a scene measures only the obstacles near() returns; every
 * other one lies beyond its reach of the body, where Eq. 13 pushes nothing, and costs one
 * bounding-sphere test against a box around the body (docs/avoidance.md#kept-obstacles).
 */
#pragma once

#include "continuum_navigation/obstacle.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace continuum_navigation {

class ObstacleScene {
 public:
  ObstacleScene() = default;
  /// set(obstacles).
  explicit ObstacleScene(std::vector<Obstacle> obstacles);

  /**
   * @brief Keeps the obstacles, each with its pose at its own reference_time (it moves on at
   *        its velocities, Obstacle::poseAt); replaces what was kept.
   * @throws std::invalid_argument as validateObstacles(); the scene is then unchanged.
   */
  void set(std::vector<Obstacle> obstacles);

  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  std::size_t size() const { return obstacles_.size(); }
  /// Unique to what set() kept, across every scene of the process (0: nothing set yet): a step
  /// that checks what depends on its own parameters (a range of influence against
  /// min_distance) does so once per version.
  std::uint64_t version() const { return version_; }

  /**
   * @brief The obstacles that may come within their reach of a body inside `boxes` at some
   *        instant of [time, time + sweep]; every other one stays farther.
   *
   * Obstacle i is left out when its bounding sphere (Obstacle::boundingRadius about its origin,
   * which rotation does not move), grown by how far its origin can travel from its
   * reference_time to any instant of the interval, lies farther than reach_i + body_radius from
   * every box: reach_i = max(range_of_influence_i, rho0) + margin. The box around all of them
   * is tried first, so that a far obstacle costs one point-to-box distance.
   * @param boxes boxes whose union contains the backbone (e.g. one per segment) [m].
   * @param time [s]. @param sweep [s], >= 0.
   * @param body_radius [m]. @param rho0 the controller's range of influence [m].
   * @param margin what any distance may be lowered by (AvoidanceController's margins) [m].
   * @param indices the indices into obstacles() of those that may, in increasing order.
   */
  void near(const std::vector<Eigen::AlignedBox3d>& boxes, double time, double sweep,
            double body_radius, double rho0, double margin,
            std::vector<std::size_t>* indices) const;

 private:
  /// What near() reads of an obstacle, kept contiguous for the loop over a large scene.
  struct Bound {
    Eigen::Vector3d centre;     // origin at reference_time [m]
    double radius;              // boundingRadius() [m]
    double speed;               // |linear_velocity| [m/s]
    double reference_time;      // [s]
    double range_of_influence;  // its own rho0, or 0 [m]
  };

  std::vector<Obstacle> obstacles_;
  std::vector<Bound> bounds_;
  std::uint64_t version_ = 0;
};

}  // namespace continuum_navigation
