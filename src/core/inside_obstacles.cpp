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
  next_overlapping_.clear();
  bool world_set = false;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    if (!measured[i].overlapping) continue;  // neither does the obstacle inside its volume
    BodyDistance now = measured[i];
    if (!measured_now) {
      if (!world_set) {
        world_.updateBody(chain);
        world_.setObstacles(obstacles);
        world_set = true;
      }
      now = world_.distance(i);
      if (!now.overlapping) continue;
    }
    const std::string key = obstacles[i].id.empty() ? "#" + std::to_string(i) : obstacles[i].id;
    // From an overlap of the body to its backbone: moved through the surface, pushed out.
    if (now.reaches_backbone && overlapping_.count(key) == 0) {
      inside_[i] = true;
    } else {
      next_overlapping_.insert(key);
    }
  }
  overlapping_.swap(next_overlapping_);
  return inside_;
}

}  // namespace continuum_navigation
