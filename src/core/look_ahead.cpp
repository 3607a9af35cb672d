#include "continuum_navigation/look_ahead.hpp"

#include <limits>
#include <utility>

namespace continuum_navigation {

void LookAhead::setObstacles(const std::vector<Obstacle>& obstacles, CollisionWorld* world) {
  if (!(horizon_ > 0.0)) {
    world->setObstacles(obstacles);
    return;
  }
  swept_.clear();
  swept_owner_.clear();
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    for (Obstacle& piece : obstacles[i].sweptVolume(horizon_)) {
      swept_.push_back(std::move(piece));
      swept_owner_.push_back(i);
    }
  }
  world->setObstacles(swept_);
}

BodyDistance LookAhead::distance(const CollisionWorld& world, std::size_t i) const {
  if (!(horizon_ > 0.0)) return world.distance(i);
  // rho to where the obstacle goes over the horizon: the closest of its swept pieces.
  BodyDistance d;
  d.distance = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < swept_.size(); ++k) {
    if (swept_owner_[k] != i) continue;
    BodyDistance piece = world.distance(k);
    if (piece.distance < d.distance) d = piece;
  }
  return d;
}

}  // namespace continuum_navigation
