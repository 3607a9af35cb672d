#include "continuum_navigation/avoidance_controller.hpp"

#include "continuum_navigation/box_qp.hpp"
#include "continuum_navigation/validation.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace continuum_navigation {

namespace {
/// Indices of the active obstacles; clears every obstacle's tendon_velocity (m entries).
std::vector<std::size_t> activeObstacles(AvoidanceDiagnostics* diag, Eigen::Index m) {
  std::vector<std::size_t> active;
  for (std::size_t i = 0; i < diag->obstacles.size(); ++i) {
    diag->obstacles[i].tendon_velocity = Eigen::VectorXd::Zero(m);
    if (diag->obstacles[i].active) active.push_back(i);
  }
  return active;
}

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
      predicted_chain_(kinematics),
      predicted_world_(kinematics, parameters.body_radius) {}

Eigen::Vector3d AvoidanceController::lateralNormal(const Obstacle& obstacle, const BodyDistance& d,
                                                   double lateral) {
  // Velocity of the obstacle's nearest point; the push is only turned when the obstacle comes
  // toward the body point (n . v > 0: the point is ahead of it on its path).
  const Eigen::Vector3d v = obstacle.velocityAt(d.obstacle_point);
  const double speed = v.norm();
  if (!(speed > 0.0)) return d.normal;
  const Eigen::Vector3d along = v / speed;
  const double ahead = d.normal.dot(along);
  if (ahead <= 0.0) return d.normal;
  const Eigen::Vector3d turned = d.normal - lateral * ahead * along;
  const double norm = turned.norm();
  // Exactly on the path with lateral = 1: no side is preferred by the geometry; take the one
  // perpendicular to the path and to world z (then x), a fixed choice, so that it does not flip.
  if (norm < 1e-9) {
    Eigen::Vector3d side = along.cross(Eigen::Vector3d::UnitZ());
    if (side.norm() < 1e-6) side = along.cross(Eigen::Vector3d::UnitX());
    return side.normalized();
  }
  return turned / norm;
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
    escaping_ = false;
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

  // Eq. 12 at the tip (first term of Eq. 14).
  term_jacobians_.resize(1 + obstacles.size());
  masked_.resize(1 + obstacles.size());
  term_velocities_.resize(1 + obstacles.size());
  Eigen::Vector3d tip;
  chain_.positionAndJacobian(tipOf(big_n - 1), &tip, &term_jacobians_[0]);
  diag.tip_position = tip;
  diag.attractive_velocity = potential_field::attractiveVelocity(tip, target, p.c, w);
  term_velocities_[0] = diag.attractive_velocity;

  // Eq. 13 at the PSP closest to each obstacle (second term of Eq. 14).
  world_.updateBody(chain_);
  const bool predict = p.prediction_horizon > 0.0;
  if (predict) {
    // rho to where each obstacle goes over the horizon: the closest of its swept pieces.
    swept_.clear();
    swept_owner_.clear();
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      for (Obstacle& piece : obstacles[i].sweptVolume(p.prediction_horizon)) {
        swept_.push_back(std::move(piece));
        swept_owner_.push_back(i);
      }
    }
    world_.setObstacles(swept_);
  } else {
    world_.setObstacles(obstacles);
  }
  diag.obstacles.reserve(obstacles.size());
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    BodyDistance d;
    if (predict) {
      d.distance = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < swept_.size(); ++k) {
        if (swept_owner_[k] != i) continue;
        BodyDistance piece = world_.distance(k);
        if (piece.distance < d.distance) d = piece;
      }
    } else {
      d = world_.distance(i);
    }
    if (p.lateral_escape > 0.0) d.normal = lateralNormal(obstacles[i], d, p.lateral_escape);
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
    chain_.positionAndJacobian(psps_[inf.psp_index], &psp, &term_jacobians_[1 + i]);
    inf.psp_position = psp;
    inf.repulsive_velocity =
        potential_field::repulsiveVelocity(d.distance, d.normal, p.eta, p.rho0, p.min_distance, w);
    inf.active = inf.repulsive_velocity.squaredNorm() > 0.0;
    if (inf.active && p.approach_gain > 0.0) {
      // Velocity feed-forward: the body point also moves away as fast as the obstacle approaches.
      const Eigen::Vector3d v_o = obstacles[i].velocityAt(d.obstacle_point);
      inf.repulsive_velocity += w * p.approach_gain * std::max(0.0, v_o.dot(d.normal)) * d.normal;
    }
    term_velocities_[1 + i] = inf.repulsive_velocity;
    diag.obstacles.push_back(std::move(inf));
  }

  const Eigen::Index m = estimated_state.size();
  const Eigen::VectorXd middle = Eigen::VectorXd::Constant(m, 0.5 * (p.tendon_min + p.tendon_max));
  // The centering velocity k (l_mid - l), off with the gate closed (Eq. 15) or k = 0.
  const Eigen::VectorXd centre =
      p.centering_gain > 0.0 && w > 0.0
          ? Eigen::VectorXd(w * p.centering_gain * (middle - estimated_state))
          : Eigen::VectorXd::Zero(m);
  const bool any_active = std::any_of(diag.obstacles.begin(), diag.obstacles.end(),
                                      [](const ObstacleInfluence& inf) { return inf.active; });
  if (unwinding_) {
    // Leave the unwinding as soon as an obstacle needs the arm, or once every tendon is back
    // within half of its half-range around the middle.
    const double near = 0.25 * (p.tendon_max - p.tendon_min);
    if (any_active || w <= 0.0 || (estimated_state - middle).cwiseAbs().maxCoeff() <= near) {
      unwinding_ = false;
    }
  }
  if (unwinding_) {
    escaping_ = false;
    diag.unwinding = true;
    u = centre;  // w > 0 and centering_gain > 0 while unwinding
    diag.unlimited_command = u;
    u = potential_field::limitCommand(estimated_state, u, p, &diag.limits);
    if (diagnostics) *diagnostics = std::move(diag);
    return u;
  }

  u = p.combination == AvoidanceParameters::Combination::Qp
          ? qpCommand(estimated_state, centre, &diag)
          : heldCommand(estimated_state, w, centre, &diag);
  diag.unlimited_command = u;
  const int saturated = diag.limits.saturated;
  // Velocity limit (uniform scaling keeps the direction) and the final length guarantee.
  u = potential_field::limitCommand(estimated_state, u, p, &diag.limits);
  diag.limits.saturated = saturated;
  if (p.escape_horizon > 0.0 && any_active) {
    // An escape under way is searched again every step while an active obstacle is within
    // rho0 / 2, so that the ordinary command (no longer pinned once a tendon left its limit) does
    // not undo it.
    bool pinned = false, near = false;
    for (std::size_t i = 0; i < diag.obstacles.size(); ++i) {
      const ObstacleInfluence& inf = diag.obstacles[i];
      if (!inf.active || !(inf.rho < 0.5 * p.rho0)) continue;  // only obstacles within rho0 / 2
      near = true;
      // Only a pin by the length limits counts: the velocity limit lowers the push without
      // blocking it, so the reference is the smaller of Eq. 13's push after the uniform scaling
      // and the largest push any command within the velocity limit gives, v_max |n^T J_a|_1.
      const Eigen::RowVectorXd push_row = inf.gradient.transpose() * term_jacobians_[1 + i];
      const double wanted_push =
          std::min(diag.limits.velocity_scale * inf.gradient.dot(inf.repulsive_velocity),
                   p.tendon_velocity_max * push_row.lpNorm<1>());
      const double realised_push = push_row.dot(u);
      if (wanted_push > 0.0 && realised_push < 0.25 * wanted_push) pinned = true;
    }
    if (pinned || (escaping_ && near)) {
      diag.escape_searched = true;
      const Eigen::VectorXd escape = escapeCommand(estimated_state, u, obstacles);
      diag.escaping = escape != u;
      u = escape;
    }
  }
  escaping_ = diag.escaping;

  // A constrained local minimum: no obstacle near, but tendons held at their limits keep the tip
  // from moving toward the target (less than half of the attraction realised). After
  // unwind_delay of it, unwind toward mid-range, from where the attraction can converge.
  const Eigen::Vector3d& wanted = term_velocities_[0];
  const double realised = wanted.squaredNorm() > 0.0
                              ? (term_jacobians_[0] * u).dot(wanted) / wanted.squaredNorm()
                              : 1.0;
  const bool blocked = w > 0.0 && !any_active && saturated > 0 && realised < 0.5;
  blocked_steps_ = blocked ? blocked_steps_ + 1 : 0;
  if (p.unwind_delay > 0.0 && p.centering_gain > 0.0 && blocked_steps_ * p.dt >= p.unwind_delay) {
    unwinding_ = true;
    blocked_steps_ = 0;
  }
  if (diagnostics) *diagnostics = std::move(diag);
  return u;
}

}  // namespace continuum_navigation

namespace continuum_navigation {

Eigen::VectorXd AvoidanceController::qpCommand(const Eigen::VectorXd& estimated_state,
                                               const Eigen::VectorXd& centre,
                                               AvoidanceDiagnostics* diag) {
  // Two bounded QPs (box_qp.hpp), the limits as bounds on u in both, so that no tendon is held
  // and no task is re-solved around it:
  // 1. the repulsions alone, damped as in the priority combination: minimise
  //    sum_a max(0, n_a^T v_a - n_a^T J_a u)^2 + lambda^2 |u|^2 -> u_1;
  // 2. the attraction, the damping and the centering u_c (which acts in the null space of J_e):
  //    minimise |J_e u - v_e|^2 + lambda^2 |u - u_c|^2 subject to n_a^T J_a u >= n_a^T J_a u_1
  //    (weight repulsion_weight): every PSP leaves its obstacle at least as fast as in 1.
  const AvoidanceParameters& p = parameters_;
  const Eigen::Index m = estimated_state.size();
  const double lambda2 = p.damping * p.damping;
  const std::vector<std::size_t> active = activeObstacles(diag, m);
  const Eigen::Index rows = static_cast<Eigen::Index>(active.size());
  qp_.G.resize(rows, m);
  qp_.r.resize(rows);
  for (Eigen::Index a = 0; a < rows; ++a) {
    const Eigen::Vector3d& n = diag->obstacles[active[a]].gradient;
    qp_.G.row(a) = n.transpose() * term_jacobians_[1 + active[a]];
    qp_.r[a] = n.dot(term_velocities_[1 + active[a]]);
  }
  // Bounds: |u_j| <= v_max and l_j + dt u_j within the length limits; a tendon already beyond a
  // limit may stay or move back, never further out.
  const double v_max = p.tendon_velocity_max;
  qp_.lo.resize(m);
  qp_.hi.resize(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    qp_.lo[j] = std::max(-v_max, std::min(0.0, (p.tendon_min - estimated_state[j]) / p.dt));
    qp_.hi[j] = std::min(v_max, std::max(0.0, (p.tendon_max - estimated_state[j]) / p.dt));
  }
  if (rows > 0) {
    qp_.H = lambda2 * Eigen::MatrixXd::Identity(m, m);
    qp_.b = Eigen::VectorXd::Zero(m);
    qp_.weights = Eigen::VectorXd::Ones(rows);
    const Eigen::VectorXd u_1 = solveBoxQp(qp_).u;
    qp_.r = qp_.G * u_1;
  }
  const Eigen::Matrix3Xd& j_e = term_jacobians_[0];
  qp_.H = j_e.transpose() * j_e + lambda2 * Eigen::MatrixXd::Identity(m, m);
  qp_.b = j_e.transpose() * term_velocities_[0] + lambda2 * centre;
  qp_.weights = Eigen::VectorXd::Constant(rows, p.repulsion_weight);
  // Cold start: the minimiser is unique, and the step does not depend on the previous one.
  const Eigen::VectorXd u = solveBoxQp(qp_).u;
  for (Eigen::Index a = 0; a < rows; ++a) {
    // The part of u that moves PSP a along its gradient.
    const Eigen::VectorXd g = qp_.G.row(a).transpose();
    const double g2 = g.squaredNorm();
    if (g2 > 0.0) diag->obstacles[active[a]].tendon_velocity = g * (g.dot(u) / g2);
  }
  for (Eigen::Index j = 0; j < m; ++j) {
    // A tendon stopped by a length limit, or by the velocity limit.
    const double slack = 1e-9 * v_max;
    const bool at_hi = u[j] >= qp_.hi[j] - slack, at_lo = u[j] <= qp_.lo[j] + slack;
    if ((at_hi && qp_.hi[j] < v_max) || (at_lo && qp_.lo[j] > -v_max)) {
      ++diag->limits.saturated;
    } else if (at_hi || at_lo) {
      ++diag->limits.velocity_limited;
    }
  }
  return u;
}

Eigen::VectorXd AvoidanceController::heldCommand(const Eigen::VectorXd& estimated_state, double w,
                                                 const Eigen::VectorXd& centre,
                                                 AvoidanceDiagnostics* diag) {
  const AvoidanceParameters& p = parameters_;
  const Eigen::Index m = estimated_state.size();
  Eigen::VectorXd u;
  // Eq. 14 with damped pseudo-inverses. A tendon that would cross a length limit is held there
  // (moved at most up to the limit) and removed from every Jacobian; the others are re-solved so
  // that they still realise the task velocities instead of being cut afterwards.
  Eigen::VectorXd held = Eigen::VectorXd::Zero(m);  // commands of the held tendons
  std::vector<bool> free(m, true);
  for (Eigen::Index iteration = 0; iteration <= m; ++iteration) {
    u = held;
    for (std::size_t k = 0; k < term_jacobians_.size(); ++k) {
      masked_[k] = term_jacobians_[k];
      for (Eigen::Index j = 0; j < m; ++j) {
        if (!free[j]) masked_[k].col(j).setZero();
      }
    }
    Eigen::VectorXd free_centre = centre;  // the held tendons do not take part
    for (Eigen::Index j = 0; j < m; ++j) {
      if (!free[j]) free_centre[j] = 0.0;
    }
    if (p.combination == AvoidanceParameters::Combination::PaperSum) {
      for (std::size_t k = 0; k < masked_.size(); ++k) {
        const Eigen::VectorXd uk =
            potential_field::dampedInverseTimes(masked_[k], term_velocities_[k], p.damping);
        u += uk;
        if (k > 0) diag->obstacles[k - 1].tendon_velocity = uk;
      }
      if (p.centering_gain > 0.0 && w > 0.0) {
        // Null space of the (masked) tip Jacobian: (I - J_e^+ J_e) k (q_mid - q).
        const Eigen::Vector3d task = masked_[0] * free_centre;
        u += free_centre - potential_field::dampedInverseTimes(masked_[0], task, p.damping);
      }
    } else {
      u += priorityCommand(held, free_centre, diag);
    }
    bool changed = false;
    for (Eigen::Index j = 0; j < m; ++j) {
      if (!free[j]) continue;
      const double next = estimated_state[j] + p.dt * u[j];
      const bool above = next > p.tendon_max && u[j] > 0.0;
      const bool below = next < p.tendon_min && u[j] < 0.0;
      if (above || below) {
        const double limit = above ? p.tendon_max : p.tendon_min;
        const double allowed = (limit - estimated_state[j]) / p.dt;
        // Toward the limit: travel up to it; already beyond it: stay.
        held[j] = allowed * u[j] > 0.0 ? allowed : 0.0;
        free[j] = false;
        ++diag->limits.saturated;
        changed = true;
      }
    }
    if (!changed) break;
  }
  return u;
}

Eigen::VectorXd AvoidanceController::priorityCommand(const Eigen::VectorXd& held,
                                                     const Eigen::VectorXd& centre,
                                                     AvoidanceDiagnostics* diag) {
  // Primary task: the repulsions of every active obstacle, stacked, J_R u = v_R (damped least
  // squares), so that no repulsion is cancelled by another term. Secondary: the attraction in the
  // null space of J_R, (J_e N_R)^+ (v_e - J_e u_R). Last: the centering in the null space of both.
  const Eigen::Index m = centre.size();
  const double lambda2 = parameters_.damping * parameters_.damping;
  const std::vector<std::size_t> active = activeObstacles(diag, m);
  // One row per obstacle: only the component of the PSP velocity along the gradient n_a is
  // prescribed, n_a^T J_a u = n_a^T v_a, so that a weak repulsion does not pin its PSP sideways.
  const Eigen::Index rows = static_cast<Eigen::Index>(active.size());
  stacked_.resize(rows + 3, m);
  Eigen::VectorXd v_r(rows);
  for (std::size_t a = 0; a < active.size(); ++a) {
    const Eigen::Vector3d& n = diag->obstacles[active[a]].gradient;
    stacked_.row(a) = n.transpose() * masked_[1 + active[a]];
    v_r[a] = n.dot(term_velocities_[1 + active[a]]);
  }
  Eigen::VectorXd u = Eigen::VectorXd::Zero(m);
  Eigen::MatrixXd null_r = Eigen::MatrixXd::Identity(m, m);  // I - J_R^+ J_R (damped)
  if (rows > 0) {
    const auto j_r = stacked_.topRows(rows);
    const Eigen::LDLT<Eigen::MatrixXd> solve(j_r * j_r.transpose() +
                                             lambda2 * Eigen::MatrixXd::Identity(rows, rows));
    const Eigen::VectorXd y = solve.solve(v_r);
    for (std::size_t a = 0; a < active.size(); ++a) {
      // Share of obstacle a in u_R = J_R^T y (the shares add up to u_R).
      diag->obstacles[active[a]].tendon_velocity = j_r.row(a).transpose() * y[a];
      u += diag->obstacles[active[a]].tendon_velocity;
    }
    null_r -= j_r.transpose() * solve.solve(Eigen::MatrixXd(j_r));
  }
  Eigen::VectorXd secondary = null_r * potential_field::dampedInverseTimes(
                                           masked_[0], term_velocities_[0], parameters_.damping);
  if (centre.squaredNorm() > 0.0) {
    // Null space of the stacked [J_R; J_e].
    stacked_.bottomRows(3) = masked_[0];
    const Eigen::LDLT<Eigen::MatrixXd> solve(
        stacked_ * stacked_.transpose() + lambda2 * Eigen::MatrixXd::Identity(rows + 3, rows + 3));
    secondary += centre - stacked_.transpose() * solve.solve(stacked_ * centre);
  }
  // The velocity limit scales the whole command afterwards; so that it cannot shrink the
  // repulsion for the sake of the attraction, the secondary tasks only get the velocity left
  // over by u_R (largest s in [0, 1] with |held + u_R + s secondary| <= tendon_velocity_max).
  const double v_max = parameters_.tendon_velocity_max;
  double scale = 1.0;
  for (Eigen::Index j = 0; j < m; ++j) {
    const double b = held[j] + u[j], d = secondary[j];
    if (std::abs(b) >= v_max) {
      if (b * d > 0.0) scale = 0.0;
    } else if (d != 0.0) {
      scale = std::min(scale, ((d > 0.0 ? v_max : -v_max) - b) / d);
    }
  }
  return u + std::max(0.0, scale) * secondary;
}

namespace {
constexpr std::size_t kEscapeInstants = 8;

/// Instant k of the escape's look-ahead, (k + 1) h / 8 [s].
double escapeInstant(std::size_t k, double horizon) {
  return double(k + 1) / kEscapeInstants * horizon;
}
}  // namespace

void AvoidanceController::resetModes() {
  blocked_steps_ = 0;
  unwinding_ = false;
  escaping_ = false;
}

double AvoidanceController::predictedClearance(const Eigen::VectorXd& estimated_state,
                                               const Eigen::VectorXd& u, double give_up) {
  const AvoidanceParameters& p = parameters_;
  double worst = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < kEscapeInstants; ++k) {
    const double tau = escapeInstant(k, p.escape_horizon);
    const Eigen::VectorXd q =
        (estimated_state + tau * u).cwiseMax(p.tendon_min).cwiseMin(p.tendon_max);
    try {
      predicted_chain_.update(q);
    } catch (const std::domain_error&) {
      // Limits so wide that a segment would shrink to nothing: not a pose to escape to.
      return -std::numeric_limits<double>::infinity();
    }
    predicted_world_.updateBody(predicted_chain_);
    predicted_world_.setObstacles(ahead_[k]);
    worst = std::min(worst, predicted_world_.minClearance());
    // The candidate can no longer beat the best one.
    if (worst <= give_up) break;
  }
  return worst;
}

Eigen::VectorXd AvoidanceController::escapeCommand(const Eigen::VectorXd& estimated_state,
                                                   const Eigen::VectorXd& u,
                                                   const std::vector<Obstacle>& obstacles) {
  // A pinned pose: every direction that increases rho at the PSP is blocked by the limits. Look
  // a little further: one tendon moved at full speed may lead, through a closer pass now, to a
  // pose the obstacle misses (e.g. a segment bent sideways across the obstacle's path).
  const AvoidanceParameters& p = parameters_;
  const double v_max = p.tendon_velocity_max;
  ahead_.resize(kEscapeInstants);
  for (std::size_t k = 0; k < kEscapeInstants; ++k) {
    const double tau = escapeInstant(k, p.escape_horizon);
    ahead_[k].clear();
    for (const Obstacle& o : obstacles) ahead_[k].push_back(o.at(o.reference_time + tau));
  }
  Eigen::VectorXd best = u;
  double best_clearance =
      predictedClearance(estimated_state, u, -std::numeric_limits<double>::infinity()) + 1e-3;
  Eigen::VectorXd candidate(u.size());
  for (Eigen::Index j = 0; j < u.size(); ++j) {
    for (const double sign : {1.0, -1.0}) {
      candidate = u;
      candidate[j] = sign * v_max;
      const double clearance = predictedClearance(estimated_state, candidate, best_clearance);
      if (clearance > best_clearance) {
        best_clearance = clearance;
        best = candidate;
      }
    }
  }
  return potential_field::limitCommand(estimated_state, best, p, nullptr);
}

}  // namespace continuum_navigation
