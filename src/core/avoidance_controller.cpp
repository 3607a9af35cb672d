#include "continuum_navigation/avoidance_controller.hpp"

#include "continuum_navigation/validation.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace continuum_navigation {

namespace {
const AvoidanceParameters& validated(const AvoidanceParameters& p) {
  p.validate();
  return p;
}
}  // namespace

AvoidanceController::AvoidanceController(const Kinematics& kinematics,
                                         const AvoidanceParameters& parameters)
    : kinematics_(&kinematics),
      parameters_(validated(parameters)),
      psps_(kinematics.psps()),
      chain_(kinematics),
      world_(kinematics, parameters.body_radius),
      jacobian_(3, kinematics.stateSize()) {}

int AvoidanceController::closestPsp(const BackbonePoint& point) const {
  // Position along the backbone in segments: segment index + fraction.
  const double g = point.segment + point.fraction;
  int best = 0;
  double best_gap = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < psps_.size(); ++a) {
    const double gap = std::abs(psps_[a].segment + psps_[a].fraction - g);
    if (gap < best_gap) {
      best_gap = gap;
      best = static_cast<int>(a);
    }
  }
  return best;
}

Eigen::VectorXd AvoidanceController::step(const Eigen::VectorXd& estimated_state, double epsilon,
                                          const Eigen::Vector3d& target,
                                          const std::vector<Obstacle>& obstacles,
                                          AvoidanceDiagnostics* diagnostics) {
  const int big_n = kinematics_->numSegments();
  if (estimated_state.size() == 0 || estimated_state.size() % 3 != 0 ||
      estimated_state.size() > 3 * big_n) {
    throw std::invalid_argument("estimated state has " + std::to_string(estimated_state.size()) +
                                " entries, expected 3 n with 1 <= n <= " + std::to_string(big_n));
  }
  validation::requireFinite("estimated state", estimated_state);
  if (!std::isfinite(epsilon) || epsilon < 0.0) {
    throw std::invalid_argument("estimation error epsilon = " + validation::formatValue(epsilon) +
                                " is out of range: expected [0, inf)");
  }
  validation::requireFinite("target", target);
  validateObstacles(obstacles);

  const AvoidanceParameters& p = parameters_;
  const int n = static_cast<int>(estimated_state.size() / 3);
  AvoidanceDiagnostics diag;
  diag.epsilon = epsilon;
  diag.active_segments = n;
  diag.target = target;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(3 * big_n);

  if (n < big_n) {
    // Only part of the body is estimated: neither its tip nor its distances are known (Eq. 15).
    diag.gate = 0.0;
    chain_.update(estimated_state);
    diag.tip_position = chain_.position(tipOf(n - 1));
    for (const Obstacle& o : obstacles) {
      ObstacleInfluence inf;
      inf.id = o.id;
      inf.rho = std::numeric_limits<double>::infinity();
      inf.tendon_velocity = Eigen::VectorXd::Zero(3 * big_n);
      diag.obstacles.push_back(inf);
    }
    diag.unlimited_command = u;
    if (diagnostics) *diagnostics = std::move(diag);
    return u;
  }

  chain_.update(estimated_state);
  const double w = potential_field::gate(epsilon, p.omega);
  diag.gate = w;

  // Eq. 12 at the tip, mapped by J_e^+ (first term of Eq. 14).
  Eigen::Vector3d tip;
  chain_.positionAndJacobian(tipOf(big_n - 1), &tip, &jacobian_);
  diag.tip_position = tip;
  diag.attractive_velocity = potential_field::attractiveVelocity(tip, target, p.c, w);
  u += potential_field::dampedInverseTimes(jacobian_, diag.attractive_velocity, p.damping);

  // Eq. 13 at the PSP closest to each obstacle, mapped by J_a^+ (second term of Eq. 14).
  world_.updateBody(chain_);
  world_.setObstacles(obstacles);
  diag.obstacles.reserve(obstacles.size());
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const BodyDistance d = world_.distance(i);
    ObstacleInfluence inf;
    inf.id = obstacles[i].id;
    inf.rho = d.distance;
    inf.overlapping = d.overlapping;
    inf.body_point = d.body_point;
    inf.obstacle_point = d.obstacle_point;
    inf.gradient = d.normal;
    inf.backbone_point = d.backbone_point;
    inf.psp_index = closestPsp(d.backbone_point);
    Eigen::Vector3d psp;
    chain_.positionAndJacobian(psps_[inf.psp_index], &psp, &jacobian_);
    inf.psp_position = psp;
    inf.repulsive_velocity =
        potential_field::repulsiveVelocity(d.distance, d.normal, p.eta, p.rho0, p.min_distance, w);
    inf.active = inf.repulsive_velocity.squaredNorm() > 0.0;
    inf.tendon_velocity =
        potential_field::dampedInverseTimes(jacobian_, inf.repulsive_velocity, p.damping);
    u += inf.tendon_velocity;
    diag.obstacles.push_back(std::move(inf));
  }

  diag.unlimited_command = u;
  u = potential_field::limitCommand(estimated_state, u, p, &diag.limits);
  if (diagnostics) *diagnostics = std::move(diag);
  return u;
}

}  // namespace continuum_navigation
