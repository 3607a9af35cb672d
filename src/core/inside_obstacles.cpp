#include "continuum_navigation/inside_obstacles.hpp"

#include "continuum_navigation/validation.hpp"

namespace continuum_navigation {

InsideObstacles::InsideObstacles(const Kinematics& kinematics, double body_radius)
    : world_(kinematics, body_radius) {}

const std::vector<bool>& InsideObstacles::find(const ChainState& chain,
                                               const std::vector<Obstacle>& obstacles,
                                               const std::vector<BodyDistance>& measured,
                                               bool measured_now) {
  validation::requireSize("measured obstacle distances",
                          static_cast<Eigen::Index>(measured.size()),
                          static_cast<Eigen::Index>(obstacles.size()));
  inside_.assign(obstacles.size(), false);
  bool world_set = false;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    if (!measured[i].reaches_backbone) continue;  // neither does the obstacle inside its volume
    if (measured_now) {
      inside_[i] = true;
      continue;
    }
    if (!world_set) {
      world_.updateBody(chain);
      world_.setObstacles(obstacles);
      world_set = true;
    }
    inside_[i] = world_.distance(i).reaches_backbone;
  }
  return inside_;
}

}  // namespace continuum_navigation
