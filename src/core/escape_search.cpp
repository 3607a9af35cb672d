#include "continuum_navigation/escape_search.hpp"

#include "continuum_navigation/potential_field.hpp"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace continuum_navigation {

bool pushPinned(const Eigen::Vector3d& gradient, const Eigen::Matrix3Xd& psp_jacobian,
                const Eigen::Vector3d& repulsive_velocity, double velocity_scale,
                double tendon_velocity_max, const Eigen::VectorXd& u) {
  // Only a pin by the length limits counts: the velocity limit lowers the push without blocking
  // it, so the reference is what the velocity limit alone would leave.
  const Eigen::RowVectorXd push_row = gradient.transpose() * psp_jacobian;
  const double wanted_push = std::min(velocity_scale * gradient.dot(repulsive_velocity),
                                      tendon_velocity_max * push_row.lpNorm<1>());
  const double realised_push = push_row.dot(u);
  return wanted_push > 0.0 && realised_push < kPinnedPushFraction * wanted_push;
}

PinTest pinTest(const std::vector<ObstacleInfluence>& obstacles,
                const std::vector<Eigen::Matrix3Xd>& psp_jacobians, std::size_t first,
                double velocity_scale, const AvoidanceParameters& parameters,
                const Eigen::VectorXd& u) {
  PinTest test;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const ObstacleInfluence& inf = obstacles[i];
    // A fixed obstacle cannot run into an arm that stands still: only a moving one pins it.
    if (!inf.active || !inf.moves || !(inf.rho < kPinRangeFraction * inf.range_of_influence)) {
      continue;
    }
    test.near = true;
    if (pushPinned(inf.gradient, psp_jacobians[first + i], inf.repulsive_velocity, velocity_scale,
                   parameters.tendon_velocity_max, u)) {
      test.pinned = true;
    }
  }
  return test;
}

EscapeSearch::EscapeSearch(const Kinematics& kinematics, const AvoidanceParameters& parameters)
    : parameters_(parameters),
      samples_per_segment_(kinematics.parameters().samples_per_segment),
      predicted_chains_(kEscapeInstants, ChainState(kinematics)),
      predicted_samples_(kEscapeInstants) {
  for (std::size_t k = 0; k < kEscapeInstants; ++k) {
    predicted_worlds_.push_back(
        std::make_unique<CollisionWorld>(kinematics, parameters.body_radius));
  }
  std::iota(order_.begin(), order_.end(), 0);
  instant_clearance_.fill(std::numeric_limits<double>::infinity());
}

double EscapeSearch::instant(std::size_t k) const {
  return double(k + 1) / kEscapeInstants * parameters_.escape_horizon;
}

void EscapeSearch::moveAhead(const std::vector<Obstacle>& obstacles) {
  ahead_.resize(kEscapeInstants);
  for (std::size_t k = 0; k < kEscapeInstants; ++k) {
    const double tau = instant(k);
    ahead_[k].clear();
    for (const Obstacle& o : obstacles) ahead_[k].push_back(o.at(o.reference_time + tau));
    predicted_worlds_[k]->setObstacles(ahead_[k]);
  }
}

double EscapeSearch::predictedClearance(const Eigen::VectorXd& estimated_state,
                                        const Eigen::VectorXd& u, double give_up) {
  std::iota(order_.begin(), order_.end(), 0);
  return clearanceInOrder(estimated_state, u, give_up);
}

double EscapeSearch::clearanceInOrder(const Eigen::VectorXd& estimated_state,
                                      const Eigen::VectorXd& u, double give_up) {
  const AvoidanceParameters& p = parameters_;
  instant_clearance_.fill(std::numeric_limits<double>::infinity());
  double worst = std::numeric_limits<double>::infinity();
  for (const std::size_t k : order_) {
    const double tau = instant(k);
    const Eigen::VectorXd q =
        (estimated_state + tau * u).cwiseMax(p.tendon_min).cwiseMin(p.tendon_max);
    ChainState& chain = predicted_chains_[k];
    try {
      chain.updatePose(q);
    } catch (const std::domain_error&) {
      // Limits so wide that a segment would shrink to nothing: not a pose to escape to.
      return -std::numeric_limits<double>::infinity();
    }
    chain.evenSamplePositions(samples_per_segment_, &predicted_samples_[k], chain.keptSegments());
    CollisionWorld& world = *predicted_worlds_[k];
    world.updateBody(predicted_samples_[k]);
    for (std::size_t i = 0; i < ahead_[k].size(); ++i) {
      // Broad phase: an obstacle whose lower bound cannot lower `worst` (a moving one) or reach
      // min_distance (a fixed one) needs no exact distance.
      const double bound = world.distanceLowerBound(i);
      if (ahead_[k][i].moves()) {
        if (bound < worst) {
          instant_clearance_[k] = std::min(instant_clearance_[k], world.clearance(i));
          worst = std::min(worst, instant_clearance_[k]);
        }
      } else if (!(bound > p.min_distance) && !(world.clearance(i) > p.min_distance)) {
        return -std::numeric_limits<double>::infinity();
      }
    }
    // The candidate can no longer beat the best one.
    if (worst <= give_up) break;
  }
  return worst;
}

Eigen::VectorXd EscapeSearch::command(const Eigen::VectorXd& estimated_state,
                                      const Eigen::VectorXd& u,
                                      const std::vector<Obstacle>& obstacles) {
  // A pinned pose: every direction that increases rho at the PSP is blocked by the limits. Look
  // a little further: one tendon moved at full speed may lead, through a closer pass now, to a
  // pose the obstacle misses (e.g. a segment bent sideways across the obstacle's path).
  const double v_max = parameters_.tendon_velocity_max;
  moveAhead(obstacles);
  Eigen::VectorXd best = u;
  double best_clearance =
      predictedClearance(estimated_state, u, -std::numeric_limits<double>::infinity()) +
      kEscapeMargin;
  // Only the order changes what is computed, not the result: a candidate that is not given up
  // is checked at every instant.
  std::sort(order_.begin(), order_.end(), [this](std::size_t a, std::size_t b) {
    return instant_clearance_[a] < instant_clearance_[b];
  });
  Eigen::VectorXd candidate(u.size());
  for (Eigen::Index j = 0; j < u.size(); ++j) {
    for (const double sign : {1.0, -1.0}) {
      candidate = u;
      candidate[j] = sign * v_max;
      const double clearance = clearanceInOrder(estimated_state, candidate, best_clearance);
      if (clearance > best_clearance) {
        best_clearance = clearance;
        best = candidate;
      }
    }
  }
  return potential_field::limitCommand(estimated_state, best, parameters_, nullptr);
}

}  // namespace continuum_navigation
