#include "continuum_navigation/avoidance_controller.hpp"

#include "continuum_navigation/common_mode.hpp"
#include "continuum_navigation/lateral_escape.hpp"
#include "continuum_navigation/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace continuum_navigation {

namespace {
const AvoidanceParameters& validated(const AvoidanceParameters& p) {
  p.validate();
  return p;
}

bool anyActive(const AvoidanceDiagnostics& diag) {
  return std::any_of(diag.obstacles.begin(), diag.obstacles.end(),
                     [](const ObstacleInfluence& inf) { return inf.active; });
}

}  // namespace

Eigen::VectorXd AvoidanceController::finish(Eigen::VectorXd u, AvoidanceDiagnostics* diag,
                                            AvoidanceDiagnostics* diagnostics) {
  if (diagnostics) *diagnostics = std::move(*diag);
  terms_.previous_command = u;
  return u;
}

AvoidanceController::AvoidanceController(const Kinematics& kinematics,
                                         const AvoidanceParameters& parameters)
    : kinematics_(&kinematics),
      parameters_(validated(parameters)),
      psps_(kinematics.psps()),
      chain_(kinematics),
      world_(kinematics, parameters.body_radius),
      combination_(makeTaskCombination(parameters_)),
      look_ahead_(parameters_.prediction_horizon),
      unwinding_(parameters_),
      reach_radius_(reachRadius(kinematics, parameters_)),
      escape_search_(kinematics, parameters_),
      inside_obstacles_(kinematics, parameters_.body_radius, parameters_.rho0) {}

Eigen::Vector3d AvoidanceController::lateralNormal(const Obstacle& obstacle, const BodyDistance& d,
                                                   double lateral) {
  return lateral_escape::lateralNormal(obstacle, d, lateral);
}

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

void AvoidanceController::resetModes() {
  terms_.previous_command.resize(0);
  unwinding_.reset();
  inside_obstacles_.reset();
  escaping_ = false;
}

Eigen::VectorXd AvoidanceController::step(const Eigen::VectorXd& estimated_state, double epsilon,
                                          const Eigen::Vector3d& target,
                                          const std::vector<Obstacle>& obstacles,
                                          AvoidanceDiagnostics* diagnostics) {
  return step(estimated_state, epsilon, target, Eigen::Vector3d::Zero(), obstacles, diagnostics);
}

Eigen::VectorXd AvoidanceController::step(const Eigen::VectorXd& estimated_state, double epsilon,
                                          const Eigen::Vector3d& target,
                                          const Eigen::Vector3d& target_velocity,
                                          const std::vector<Obstacle>& obstacles,
                                          AvoidanceDiagnostics* diagnostics) {
  return step(estimated_state, Eigen::MatrixXd(), epsilon, target, target_velocity, obstacles,
              diagnostics);
}

Eigen::VectorXd AvoidanceController::step(const Eigen::VectorXd& estimated_state,
                                          const Eigen::MatrixXd& covariance, double epsilon,
                                          const Eigen::Vector3d& target,
                                          const Eigen::Vector3d& target_velocity,
                                          const std::vector<Obstacle>& obstacles,
                                          AvoidanceDiagnostics* diagnostics) {
  return step(estimated_state, covariance, Eigen::VectorXd(), epsilon, target, target_velocity,
              obstacles, diagnostics);
}

Eigen::VectorXd AvoidanceController::step(const Eigen::VectorXd& estimated_state,
                                          const Eigen::MatrixXd& covariance,
                                          const Eigen::VectorXd& actuator_state, double epsilon,
                                          const Eigen::Vector3d& target,
                                          const Eigen::Vector3d& target_velocity,
                                          const std::vector<Obstacle>& obstacles,
                                          AvoidanceDiagnostics* diagnostics) {
  validateInputs(estimated_state, covariance, actuator_state, epsilon, target, target_velocity);
  validateObstacles(obstacles);
  for (const Obstacle& o : obstacles) requireRangeOfInfluence(o);
  StepObstacles source;
  source.list = &obstacles;
  return run(estimated_state, covariance, actuator_state, epsilon, target, target_velocity,
             source, diagnostics);
}

Eigen::VectorXd AvoidanceController::step(const Eigen::VectorXd& estimated_state,
                                          const Eigen::MatrixXd& covariance,
                                          const Eigen::VectorXd& actuator_state, double epsilon,
                                          const Eigen::Vector3d& target,
                                          const Eigen::Vector3d& target_velocity,
                                          const ObstacleScene& scene, double time,
                                          AvoidanceDiagnostics* diagnostics) {
  validateInputs(estimated_state, covariance, actuator_state, epsilon, target, target_velocity);
  if (!std::isfinite(time)) {
    throw std::invalid_argument("step time = " + validation::formatValue(time) +
                                " s is not finite");
  }
  // The scene validated its obstacles when they were set; what depends on this controller's
  // parameters is checked once per version.
  if (scene.version() != checked_scene_version_) {
    for (const Obstacle& o : scene.obstacles()) requireRangeOfInfluence(o);
    checked_scene_version_ = scene.version();
  }
  StepObstacles source;
  source.scene = &scene;
  source.time = time;
  return run(estimated_state, covariance, actuator_state, epsilon, target, target_velocity,
             source, diagnostics);
}

Eigen::VectorXd AvoidanceController::run(const Eigen::VectorXd& estimated_state,
                                         const Eigen::MatrixXd& covariance,
                                         const Eigen::VectorXd& actuator_state, double epsilon,
                                         const Eigen::Vector3d& target,
                                         const Eigen::Vector3d& target_velocity,
                                         const StepObstacles& source,
                                         AvoidanceDiagnostics* diagnostics) {
  AvoidanceDiagnostics diag;
  diag.epsilon = epsilon;
  diag.active_segments = static_cast<int>(estimated_state.size() / 3);
  diag.target = target;
  if (diag.active_segments < kinematics_->numSegments()) {
    // Without the whole body there are no distances: a scene's obstacles are all left out.
    if (source.scene) {
      near_obstacles_.clear();
      diag.scene_left_out = source.scene->size();
    }
    return finish(partialStateCommand(estimated_state,
                                      source.list ? *source.list : near_obstacles_, &diag),
                  &diag, diagnostics);
  }
  chain_.update(estimated_state);
  world_.updateBody(chain_);
  // An upper bound on every PSP's distance margin: a scene's selection needs it first.
  std::optional<double> largest_margin;
  if (source.scene) largest_margin = largestMargin(covariance);
  const std::vector<Obstacle>& obstacles =
      source.list ? *source.list
                  : nearObstacles(*source.scene, source.time, *largest_margin, &diag);
  const double w = potential_field::gate(epsilon, parameters_.omega);
  diag.gate = w;
  attraction(target, target_velocity, w, obstacles.size(), &diag);
  // The base of segment 1 is the world origin.
  const bool reachable = target.norm() <= reach_radius_;
  diag.target_unreachable = !reachable;
  repulsions(obstacles, covariance, &largest_margin, w, &diag);
  if (diag.obstacle_inside) {
    // Eq. 13 has no direction out of an obstacle that reaches the backbone (none at all out of
    // one that contains the arm), and the true body cannot be inside a solid: hold until it is
    // gone.
    return finish(holdCommand(estimated_state, &diag), &diag, diagnostics);
  }
  // Where the tendon length limits are (AvoidanceParameters::tendon_limits).
  const Eigen::VectorXd& limit_state = limitsOnActuators() ? actuator_state : estimated_state;
  Eigen::VectorXd centre = centering(limit_state, w);
  if (commonModeHeld()) removeCommonMode(&centre);
  const bool any_active = anyActive(diag);
  if (unwinding_.continues(limit_state, any_active, w)) {
    return finish(unwindCommand(limit_state, centre, &diag), &diag, diagnostics);
  }
  Eigen::VectorXd u = combination_->command(limit_state, w, terms_, centre, &diag);
  if (commonModeHeld()) u = holdCommonMode(std::move(u), actuator_state);
  u = limits(limit_state, u, &diag);
  u = escape(estimated_state, limit_state, u, source, any_active, &diag);
  // A stalled attraction: the tip stays where the limits hold it (the combination's command
  // there only chatters between the limits or circles the closest point).
  if (countBlocked(u, w, any_active, reachable, &diag)) {
    u = holdCommand(limit_state, &diag);
  } else {
    u = limitBodySpeed(std::move(u), &diag);
  }
  return finish(std::move(u), &diag, diagnostics);
}

Eigen::VectorXd AvoidanceController::limitBodySpeed(Eigen::VectorXd u,
                                                    AvoidanceDiagnostics* diag) {
  if (parameters_.body_speed_max <= 0.0) return u;
  if (parameters_.body_speed_scope == AvoidanceParameters::BodySpeedScope::Escape &&
      !diag->escaping) {
    return u;
  }
  double fastest = 0.0;
  Eigen::Vector3d position;
  for (const BackbonePoint& p : psps_) {
    chain_.positionAndJacobian(p, &position, &psp_jacobian_);
    fastest = std::max(fastest, (psp_jacobian_ * u).norm());
  }
  if (fastest > parameters_.body_speed_max) {
    // Scaling toward u = 0 keeps every bound, which all contain 0.
    diag->limits.body_speed_scale = parameters_.body_speed_max / fastest;
    u *= diag->limits.body_speed_scale;
  }
  return u;
}

const std::vector<Obstacle>& AvoidanceController::nearObstacles(const ObstacleScene& scene,
                                                                double time, double margin,
                                                                AvoidanceDiagnostics* diag) {
  // With the look-ahead the distances are to the volume each obstacle sweeps over its horizon.
  scene.near(world_.segmentBoxes(), time, look_ahead_.horizon(), parameters_.body_radius,
             parameters_.rho0, margin, &diag->scene_indices);
  obstaclesAt(scene.obstacles(), diag->scene_indices, time, &near_obstacles_);
  diag->scene_left_out = scene.size() - diag->scene_indices.size();
  return near_obstacles_;
}

void AvoidanceController::requireDeviationsInRange(const std::string& what,
                                                   const Eigen::VectorXd& state) const {
  // A tendon length L + l outside (0, 2 L) is no pose of the arm (the estimator keeps within
  // 0.9 L): the kinematics has no segment for it, and FCL's GJK asserts on the giant body.
  const double length = kinematics_->parameters().segment_length;
  for (Eigen::Index j = 0; j < state.size(); ++j) {
    if (!(std::abs(state[j]) < length)) {
      throw std::invalid_argument(what + "[" + std::to_string(j) + "] = " +
                                  validation::formatValue(state[j]) +
                                  " m is out of range: expected (-L, L), L = " +
                                  validation::formatValue(length) + " m");
    }
  }
}

void AvoidanceController::validateInputs(const Eigen::VectorXd& estimated_state,
                                         const Eigen::MatrixXd& covariance,
                                         const Eigen::VectorXd& actuator_state, double epsilon,
                                         const Eigen::Vector3d& target,
                                         const Eigen::Vector3d& target_velocity) const {
  const int big_n = kinematics_->numSegments();
  if (estimated_state.size() == 0 || estimated_state.size() % 3 != 0 ||
      estimated_state.size() > 3 * big_n) {
    throw std::invalid_argument("estimated state has " + std::to_string(estimated_state.size()) +
                                " entries, expected 3 n with 1 <= n <= " + std::to_string(big_n));
  }
  validation::requireFinite("estimated state", estimated_state);
  requireDeviationsInRange("estimated state", estimated_state);
  if (limitsOnActuators() && actuator_state.size() == 0) {
    throw std::invalid_argument(
        "avoidance.tendon_limits is 'actuators' but the step was given no actuator state");
  }
  // The estimate of an arm that cannot extend does not see the common part: only the
  // actuators know the tendons' pretension.
  if (commonModeHeld() && actuator_state.size() == 0) {
    throw std::invalid_argument(
        "avoidance.common_mode is 'held' but the step was given no actuator state");
  }
  if (actuator_state.size() != 0) {
    validation::requireSize("actuator state", actuator_state.size(), 3 * big_n);
    validation::requireFinite("actuator state", actuator_state);
    requireDeviationsInRange("actuator state", actuator_state);
  }
  if (covariance.size() != 0) {
    const Eigen::Index m = estimated_state.size();
    if (covariance.rows() != m || covariance.cols() != m) {
      throw std::invalid_argument("estimate covariance is " + std::to_string(covariance.rows()) +
                                  " x " + std::to_string(covariance.cols()) + ", expected " +
                                  std::to_string(m) + " x " + std::to_string(m));
    }
    validation::requireFinite("estimate covariance", covariance);
  }
  if (!std::isfinite(epsilon) || epsilon < 0.0) {
    throw std::invalid_argument("estimation error epsilon = " + validation::formatValue(epsilon) +
                                " is out of range: expected [0, inf)");
  }
  validation::requireFinite("target", target);
  validation::requireFinite("target velocity", target_velocity);
}

void AvoidanceController::requireRangeOfInfluence(const Obstacle& o) const {
  // Eq. 13 pushes only where rho0 lies beyond its floor min_distance.
  if (o.range_of_influence != 0.0 && !(o.range_of_influence > parameters_.min_distance)) {
    throw std::invalid_argument("obstacle '" + o.id + "'.range_of_influence = " +
                                validation::formatValue(o.range_of_influence) +
                                " m is out of range: expected 0 or > avoidance.min_distance = " +
                                validation::formatValue(parameters_.min_distance) + " m");
  }
}

Eigen::VectorXd AvoidanceController::partialStateCommand(const Eigen::VectorXd& estimated_state,
                                                         const std::vector<Obstacle>& obstacles,
                                                         AvoidanceDiagnostics* diag) {
  // Only part of the body is estimated: neither its tip nor its distances are known (Eq. 15).
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(3 * kinematics_->numSegments());
  diag->gate = 0.0;
  escaping_ = false;
  inside_obstacles_.reset();  // no body to measure the obstacles' distances to
  chain_.update(estimated_state);
  diag->tip_position = chain_.position(tipOf(diag->active_segments - 1));
  for (const Obstacle& o : obstacles) {
    ObstacleInfluence inf;
    inf.id = o.id;
    inf.rho = std::numeric_limits<double>::infinity();
    inf.tendon_velocity = Eigen::VectorXd::Zero(u.size());
    diag->obstacles.push_back(inf);
  }
  diag->unlimited_command = u;
  return u;
}

void AvoidanceController::attraction(const Eigen::Vector3d& target,
                                     const Eigen::Vector3d& target_velocity, double w,
                                     std::size_t num_obstacles, AvoidanceDiagnostics* diag) {
  terms_.jacobians.resize(1 + num_obstacles);
  terms_.velocities.resize(1 + num_obstacles);
  Eigen::Vector3d tip;
  chain_.positionAndJacobian(tipOf(kinematics_->numSegments() - 1), &tip, &terms_.jacobians[0]);
  diag->tip_position = tip;
  diag->target_distance = (tip - target).norm();
  diag->attractive_velocity = potential_field::attractiveVelocity(tip, target, parameters_.c, w);
  // A moving target: its velocity as a feed-forward (skipped for a static one, whose task is
  // Eq. 12 exactly).
  if (!target_velocity.isZero(0.0)) diag->attractive_velocity += w * target_velocity;
  terms_.velocities[0] = diag->attractive_velocity;
}

void AvoidanceController::repulsions(const std::vector<Obstacle>& obstacles,
                                     const Eigen::MatrixXd& covariance,
                                     std::optional<double>* largest_margin, double w,
                                     AvoidanceDiagnostics* diag) {
  look_ahead_.setObstacles(obstacles, &world_);
  diag->obstacles.reserve(obstacles.size());
  measured_.resize(obstacles.size());
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    BodyDistance& d = measured_[i];
    // Broad phase: an obstacle whose bounding sphere lies beyond its reach cannot push (Eq. 13
    // is zero for rho >= rho0), nor be near for InsideObstacles, so its exact query is skipped.
    const double reach = std::max(rangeOfInfluence(obstacles[i]), parameters_.rho0);
    const double bound = look_ahead_.distanceLowerBound(world_, i);
    if (bound - parameters_.model_error_margin >= reach) {
      if (!*largest_margin) *largest_margin = largestMargin(covariance);
      if (bound - **largest_margin >= reach) {
        d = BodyDistance();
        d.distance = bound;
        terms_.velocities[1 + i].setZero();
        diag->obstacles.push_back(
            culledInfluence(obstacles[i], bound - **largest_margin, &terms_.jacobians[1 + i]));
        continue;
      }
    }
    d = look_ahead_.distance(world_, i);
    if (parameters_.lateral_escape > 0.0) {
      d.normal = lateral_escape::lateralNormal(obstacles[i], d, parameters_.lateral_escape);
    }
    ObstacleInfluence inf = influence(obstacles[i], d, covariance, w, &terms_.jacobians[1 + i]);
    terms_.velocities[1 + i] = inf.repulsive_velocity;
    diag->obstacles.push_back(std::move(inf));
  }
  const std::vector<bool>& inside =
      inside_obstacles_.find(chain_, obstacles, measured_, !(look_ahead_.horizon() > 0.0),
                             diag->scene_indices.empty() ? nullptr : &diag->scene_indices);
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    diag->obstacles[i].inside = inside[i];
    if (inside[i]) diag->obstacle_inside = true;
  }
}

ObstacleInfluence AvoidanceController::influence(const Obstacle& obstacle, const BodyDistance& d,
                                                 const Eigen::MatrixXd& covariance,
                                                 double w, Eigen::Matrix3Xd* psp_jacobian) const {
  const AvoidanceParameters& p = parameters_;
  ObstacleInfluence inf;
  inf.id = obstacle.id;
  inf.overlapping = d.overlapping;
  inf.body_point = d.body_point;
  inf.obstacle_point = d.obstacle_point;
  inf.gradient = d.normal;
  inf.backbone_point = d.backbone_point;
  inf.psp_index = closestPsp(d.backbone_point);
  Eigen::Vector3d psp;
  chain_.positionAndJacobian(psps_[inf.psp_index], &psp, psp_jacobian);
  inf.psp_position = psp;
  inf.range_of_influence = rangeOfInfluence(obstacle);
  inf.moves = obstacle.moves();
  inf.margin = distanceMargin(*psp_jacobian, d.normal, covariance);
  inf.rho = d.distance - inf.margin;
  inf.repulsive_velocity = potential_field::repulsiveVelocity(
      inf.rho, d.normal, p.eta, inf.range_of_influence, p.min_distance, w);
  inf.active = inf.repulsive_velocity.squaredNorm() > 0.0;
  if (inf.active && p.approach_gain > 0.0) {
    // Velocity feed-forward: the body point also moves away as fast as the obstacle approaches.
    const Eigen::Vector3d v_o = obstacle.velocityAt(d.obstacle_point);
    inf.repulsive_velocity += w * p.approach_gain * std::max(0.0, v_o.dot(d.normal)) * d.normal;
  }
  return inf;
}

ObstacleInfluence AvoidanceController::culledInfluence(const Obstacle& obstacle, double rho_bound,
                                                       Eigen::Matrix3Xd* psp_jacobian) const {
  ObstacleInfluence inf;
  inf.id = obstacle.id;
  inf.culled = true;
  inf.rho = rho_bound;
  inf.range_of_influence = rangeOfInfluence(obstacle);
  inf.moves = obstacle.moves();
  psp_jacobian->setZero(3, terms_.jacobians[0].cols());
  return inf;
}

double AvoidanceController::rangeOfInfluence(const Obstacle& obstacle) const {
  return obstacle.range_of_influence > 0.0 ? obstacle.range_of_influence : parameters_.rho0;
}

double AvoidanceController::largestMargin(const Eigen::MatrixXd& covariance) const {
  const AvoidanceParameters& p = parameters_;
  if (covariance.size() == 0 || !(p.uncertainty_margin > 0.0)) return p.model_error_margin;
  double largest_variance = 0.0;
  Eigen::Vector3d position;
  Eigen::Matrix3Xd jacobian;
  for (const BackbonePoint& psp : psps_) {
    chain_.positionAndJacobian(psp, &position, &jacobian);
    const double trace = ((jacobian * covariance).cwiseProduct(jacobian)).sum();
    largest_variance = std::max(largest_variance, trace);
  }
  return p.model_error_margin + p.uncertainty_margin * std::sqrt(largest_variance);
}

double AvoidanceController::distanceMargin(const Eigen::Matrix3Xd& psp_jacobian,
                                           const Eigen::Vector3d& n,
                                           const Eigen::MatrixXd& covariance) const {
  const AvoidanceParameters& p = parameters_;
  double margin = p.model_error_margin;
  if (covariance.size() != 0 && p.uncertainty_margin > 0.0) {
    // n^T J_a P J_a^T n: the variance of the PSP's position along n.
    const Eigen::RowVectorXd along = n.transpose() * psp_jacobian;
    const double variance = along * covariance * along.transpose();
    margin += p.uncertainty_margin * std::sqrt(std::max(0.0, variance));
  }
  return margin;
}

Eigen::VectorXd AvoidanceController::centering(const Eigen::VectorXd& estimated_state,
                                               double w) const {
  const AvoidanceParameters& p = parameters_;
  const Eigen::Index m = estimated_state.size();
  if (!(p.centering_gain > 0.0 && w > 0.0)) return Eigen::VectorXd::Zero(m);
  return w * p.centering_gain * (tendonMidRange(p, m) - estimated_state);
}

void AvoidanceController::removeCommonMode(Eigen::VectorXd* centre) {
  for (Eigen::Matrix3Xd& jacobian : terms_.jacobians) common_mode::remove(jacobian);
  common_mode::remove(centre);
}

Eigen::VectorXd AvoidanceController::holdCommonMode(Eigen::VectorXd u,
                                                    const Eigen::VectorXd& actuator_state) const {
  common_mode::remove(&u);
  return u + common_mode::holdVelocity(actuator_state, parameters_.pretension,
                                       parameters_.pretension_gain);
}

Eigen::VectorXd AvoidanceController::holdCommand(const Eigen::VectorXd& estimated_state,
                                                 AvoidanceDiagnostics* diag) {
  escaping_ = false;
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(estimated_state.size());
  for (ObstacleInfluence& inf : diag->obstacles) inf.tendon_velocity = u;
  diag->unlimited_command = u;
  const int saturated = diag->limits.saturated;
  potential_field::limitCommand(estimated_state, u, parameters_, &diag->limits);
  diag->limits.saturated = saturated;
  return u;
}

Eigen::VectorXd AvoidanceController::unwindCommand(const Eigen::VectorXd& estimated_state,
                                                   const Eigen::VectorXd& centre,
                                                   AvoidanceDiagnostics* diag) {
  escaping_ = false;
  diag->unwinding = true;
  diag->unlimited_command = centre;  // w > 0 and centering_gain > 0 while unwinding
  return potential_field::limitCommand(estimated_state, centre, parameters_, &diag->limits);
}

Eigen::VectorXd AvoidanceController::limits(const Eigen::VectorXd& estimated_state,
                                            const Eigen::VectorXd& u,
                                            AvoidanceDiagnostics* diag) const {
  diag->unlimited_command = u;
  const int saturated = diag->limits.saturated;
  Eigen::VectorXd limited =
      potential_field::limitCommand(estimated_state, u, parameters_, &diag->limits);
  diag->limits.saturated = saturated;
  return limited;
}

Eigen::VectorXd AvoidanceController::escape(const Eigen::VectorXd& estimated_state,
                                            const Eigen::VectorXd& limit_state,
                                            const Eigen::VectorXd& u,
                                            const StepObstacles& source, bool any_active,
                                            AvoidanceDiagnostics* diag) {
  Eigen::VectorXd command = u;
  // Held near a fixed surface, a one-tendon move at full speed leaves the body at its limits
  // against it, where the ordinary command can no longer bend it away from a moving obstacle
  // (docs/avoidance.md#the-static-workspace): the escape waits until the surface is out of range.
  const bool fixed_active =
      std::any_of(diag->obstacles.begin(), diag->obstacles.end(),
                  [](const ObstacleInfluence& inf) { return inf.active && !inf.moves; });
  if (parameters_.escape_horizon > 0.0 && any_active && !fixed_active) {
    // An escape under way is searched again every step while an active obstacle is near, so
    // that the ordinary command (no longer pinned once a tendon left its limit) does not undo it.
    const PinTest pin = pinTest(diag->obstacles, terms_.jacobians, 1, diag->limits.velocity_scale,
                                parameters_, u);
    if (pin.pinned || (escaping_ && pin.near)) {
      diag->escape_searched = true;
      command = escape_search_.command(
          estimated_state, u,
          source.scene ? reachableObstacles(*source.scene, source.time) : *source.list);
      // The search clamps its moves on the estimate; the actuators' limits have the last word.
      if (limitsOnActuators()) {
        command = potential_field::limitCommand(limit_state, command, parameters_, nullptr);
      }
      diag->escaping = command != u;
    }
  }
  escaping_ = diag->escaping;
  return command;
}

const std::vector<Obstacle>& AvoidanceController::reachableObstacles(const ObstacleScene& scene,
                                                                     double time) {
  // Every pose the search looks at lies within the arm's reach of the base (each segment's arc
  // is at most L + tendon_max long). What stays beyond its reach of that ball over the horizon
  // is farther than rho0 > min_distance from every candidate at every instant: the choice can
  // differ from the list's only between candidates that all keep farther than that.
  const Eigen::Vector3d corner = Eigen::Vector3d::Constant(reach_radius_);
  scene.near({Eigen::AlignedBox3d(-corner, corner)}, time, parameters_.escape_horizon,
             parameters_.body_radius, parameters_.rho0, parameters_.model_error_margin,
             &reachable_indices_);
  obstaclesAt(scene.obstacles(), reachable_indices_, time, &reachable_obstacles_);
  return reachable_obstacles_;
}

bool AvoidanceController::countBlocked(const Eigen::VectorXd& u, double w, bool any_active,
                                       bool reachable, AvoidanceDiagnostics* diag) {
  // A pose a dodge left, or one under a closed gate, is not where the attraction alone led.
  if (any_active || w <= 0.0) unwinding_.forgetBlockedPoses();
  const double realised = attractionRealised(terms_.jacobians[0], terms_.velocities[0], u);
  const bool blocked =
      attractionBlocked(w, any_active, diag->limits.saturated, realised, diag->target_distance);
  unwinding_.countStep(blocked, diag->target_distance, reachable);
  if (unwinding_.stalled()) diag->target_unreachable = true;
  return unwinding_.stalled();
}

}  // namespace continuum_navigation
