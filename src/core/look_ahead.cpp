#include "continuum_navigation/look_ahead.hpp"

#include <algorithm>
#include <limits>
#include <utility>

namespace continuum_navigation {

void LookAhead::setObstacles(const std::vector<Obstacle>& obstacles, CollisionWorld* world) {
  if (!(horizon_ > 0.0)) {
    world->setObstacles(obstacles);
    return;
  }
  // The pieces are assigned into the last step's, whose strings and vectors keep their storage.
  std::size_t count = 0;
  const auto put = [this, &count](const Obstacle& piece) {
    if (count < swept_.size()) {
      swept_[count] = piece;
    } else {
      swept_.push_back(piece);
    }
    ++count;
  };
  first_piece_.clear();
  for (const Obstacle& obstacle : obstacles) {
    first_piece_.push_back(count);
    if (obstacle.moves()) {
      obstacle.sweptVolume(horizon_, &pieces_);
      for (const Obstacle& piece : pieces_) put(piece);
    } else {
      put(obstacle);  // a resting obstacle sweeps only itself
    }
  }
  first_piece_.push_back(count);
  swept_.resize(count);
  world->setObstacles(swept_);
}

BodyDistance LookAhead::distance(const CollisionWorld& world, std::size_t i) const {
  if (!(horizon_ > 0.0)) return world.distance(i);
  // rho to where the obstacle goes over the horizon: the closest of its swept pieces.
  BodyDistance d;
  d.distance = std::numeric_limits<double>::infinity();
  for (std::size_t k = first_piece_.at(i); k < first_piece_.at(i + 1); ++k) {
    BodyDistance piece = world.distance(k);
    if (piece.distance < d.distance) d = piece;
  }
  return d;
}

double LookAhead::distanceLowerBound(const CollisionWorld& world, std::size_t i) const {
  if (!(horizon_ > 0.0)) return world.distanceLowerBound(i);
  double bound = std::numeric_limits<double>::infinity();
  for (std::size_t k = first_piece_.at(i); k < first_piece_.at(i + 1); ++k) {
    bound = std::min(bound, world.distanceLowerBound(k));
  }
  return bound;
}

}  // namespace continuum_navigation
