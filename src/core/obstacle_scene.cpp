#include "continuum_navigation/obstacle_scene.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <utility>

namespace continuum_navigation {

ObstacleScene::ObstacleScene(std::vector<Obstacle> obstacles) { set(std::move(obstacles)); }

void ObstacleScene::set(std::vector<Obstacle> obstacles) {
  validateObstacles(obstacles);
  std::vector<Bound> bounds;
  bounds.reserve(obstacles.size());
  for (const Obstacle& o : obstacles) {
    bounds.push_back({o.pose.translation(), o.boundingRadius(), o.linear_velocity.norm(),
                      o.reference_time, o.range_of_influence});
  }
  obstacles_ = std::move(obstacles);
  bounds_ = std::move(bounds);
  // One counter for every scene: a scene set at the address of another has another version.
  static std::atomic<std::uint64_t> last_version{0};
  version_ = ++last_version;
}

void ObstacleScene::near(const std::vector<Eigen::AlignedBox3d>& boxes, double time,
                         double sweep, double body_radius, double rho0, double margin,
                         std::vector<std::size_t>* indices) const {
  indices->clear();
  Eigen::AlignedBox3d all;
  for (const Eigen::AlignedBox3d& box : boxes) all.extend(box);
  for (std::size_t i = 0; i < bounds_.size(); ++i) {
    const Bound& b = bounds_[i];
    // The farthest its origin gets from where it was at reference_time within the interval.
    const double travel = b.speed * std::max(std::abs(time - b.reference_time),
                                             std::abs(time + sweep - b.reference_time));
    // Farther than this from the origin's start, no part of it reaches.
    const double reach =
        std::max(b.range_of_influence, rho0) + margin + b.radius + travel + body_radius;
    if (!(all.exteriorDistance(b.centre) < reach)) continue;
    const bool within =
        std::any_of(boxes.begin(), boxes.end(), [&](const Eigen::AlignedBox3d& box) {
          return box.exteriorDistance(b.centre) < reach;
        });
    if (within) indices->push_back(i);
  }
}

}  // namespace continuum_navigation
