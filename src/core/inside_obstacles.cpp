#include "continuum_navigation/inside_obstacles.hpp"

#include "continuum_navigation/validation.hpp"

namespace continuum_navigation {

InsideObstacles::InsideObstacles(const Kinematics& kinematics, double body_radius, double rho0)
    : rho0_(rho0), world_(kinematics, body_radius) {
  validation::requirePositive("avoidance.rho0", rho0);
}

const std::vector<bool>& InsideObstacles::find(const ChainState& chain,
                                               const std::vector<Obstacle>& obstacles,
                                               const std::vector<BodyDistance>& measured,
                                               bool measured_now,
                                               const std::vector<std::size_t>* indices) {
  validation::requireSize("measured obstacle distances",
                          static_cast<Eigen::Index>(measured.size()),
                          static_cast<Eigen::Index>(obstacles.size()));
  if (indices) {
    validation::requireSize("obstacle indices", static_cast<Eigen::Index>(indices->size()),
                            static_cast<Eigen::Index>(obstacles.size()));
  }
  inside_.assign(obstacles.size(), false);
  next_near_.clear();
  bool world_set = false;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const std::string key = obstacles[i].id.empty()
                                ? "#" + std::to_string(indices ? (*indices)[i] : i)
                                : obstacles[i].id;
    // An obstacle the controller was repelling that reaches the backbone: a collision under way.
    // Neither does the obstacle inside a volume that does not reach it.
    if (measured[i].reaches_backbone && near_.count(key) == 0) {
      if (measured_now) {
        inside_[i] = true;
      } else {
        if (!world_set) {
          world_.updateBody(chain);
          world_.setObstacles(obstacles);
          world_set = true;
        }
        inside_[i] = world_.distance(i).reaches_backbone;
      }
    }
    if (!inside_[i] && measured[i].distance < rho0_) next_near_.insert(key);
  }
  near_.swap(next_near_);
  return inside_;
}

}  // namespace continuum_navigation
