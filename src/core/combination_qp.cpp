#include "continuum_navigation/combination_qp.hpp"

#include <algorithm>
#include <vector>

namespace continuum_navigation {

namespace {
/// A tendon within this fraction of v_max of a bound counts as stopped there: the QP solver
/// meets an active bound up to rounding, never exactly.
constexpr double kBoundSlack = 1e-9;
}  // namespace

Eigen::VectorXd QpCombination::command(const Eigen::VectorXd& estimated_state, double /*w*/,
                                       const TaskTerms& terms, const Eigen::VectorXd& centre,
                                       AvoidanceDiagnostics* diag) {
  // 1. the repulsions alone, damped as in the priority combination: minimise
  //    sum_a max(0, n_a^T v_a - n_a^T J_a u)^2 + lambda^2 |u|^2 -> u_1;
  // 2. the attraction, the damping and the centering u_c (which acts in the null space of J_e):
  //    minimise |J_e u - v_e|^2 + lambda^2 |u - u_c|^2 (+ mu^2 |u - u_prev|^2, command_smoothing)
  //    subject to n_a^T J_a u >= n_a^T J_a u_1 (weight repulsion_weight): every PSP leaves its
  //    obstacle at least as fast as in 1.
  const AvoidanceParameters& p = parameters_;
  const Eigen::Index m = estimated_state.size();
  const double lambda2 = p.damping * p.damping;
  const std::vector<std::size_t> active = activeObstacles(diag, m);
  const Eigen::Index rows = static_cast<Eigen::Index>(active.size());
  qp_.G.resize(rows, m);
  qp_.r.resize(rows);
  for (Eigen::Index a = 0; a < rows; ++a) {
    const Eigen::Vector3d& n = diag->obstacles[active[a]].gradient;
    qp_.G.row(a) = n.transpose() * terms.jacobians[1 + active[a]];
    qp_.r[a] = n.dot(terms.velocities[1 + active[a]]);
  }
  setBounds(estimated_state);
  if (rows > 0) {
    qp_.H = lambda2 * Eigen::MatrixXd::Identity(m, m);
    qp_.b = Eigen::VectorXd::Zero(m);
    qp_.weights = Eigen::VectorXd::Ones(rows);
    repulsion_only_ = solver_.solve(qp_).u;
    qp_.r.noalias() = qp_.G * repulsion_only_;
  }
  const Eigen::Matrix3Xd& j_e = terms.jacobians[0];
  qp_.H = j_e.transpose() * j_e + lambda2 * Eigen::MatrixXd::Identity(m, m);
  qp_.b = j_e.transpose() * terms.velocities[0] + lambda2 * centre;
  if (p.command_smoothing > 0.0 && terms.previous_command.size() == m) {
    const double mu2 = p.command_smoothing * p.command_smoothing;  // + mu^2 |u - u_prev|^2
    qp_.H.diagonal().array() += mu2;
    qp_.b += mu2 * terms.previous_command;
  }
  qp_.weights = Eigen::VectorXd::Constant(rows, p.repulsion_weight);
  // Cold start: the minimiser is unique, and the step does not depend on the previous one.
  const Eigen::VectorXd u = solver_.solve(qp_).u;
  for (Eigen::Index a = 0; a < rows; ++a) {
    // The part of u that moves PSP a along its gradient.
    const Eigen::VectorXd g = qp_.G.row(a).transpose();
    const double g2 = g.squaredNorm();
    if (g2 > 0.0) diag->obstacles[active[a]].tendon_velocity = g * (g.dot(u) / g2);
  }
  countBoundTendons(u, diag);
  return u;
}

void QpCombination::setBounds(const Eigen::VectorXd& estimated_state) {
  // A tendon already beyond a length limit may stay or move back, never further out.
  const AvoidanceParameters& p = parameters_;
  const Eigen::Index m = estimated_state.size();
  const double v_max = p.tendon_velocity_max;
  qp_.lo.resize(m);
  qp_.hi.resize(m);
  for (Eigen::Index j = 0; j < m; ++j) {
    qp_.lo[j] = std::max(-v_max, std::min(0.0, (p.tendon_min - estimated_state[j]) / p.dt));
    qp_.hi[j] = std::min(v_max, std::max(0.0, (p.tendon_max - estimated_state[j]) / p.dt));
  }
}

void QpCombination::countBoundTendons(const Eigen::VectorXd& u, AvoidanceDiagnostics* diag) const {
  const double v_max = parameters_.tendon_velocity_max;
  const double slack = kBoundSlack * v_max;
  for (Eigen::Index j = 0; j < u.size(); ++j) {
    // A tendon stopped by a length limit, or by the velocity limit.
    const bool at_hi = u[j] >= qp_.hi[j] - slack, at_lo = u[j] <= qp_.lo[j] + slack;
    if ((at_hi && qp_.hi[j] < v_max) || (at_lo && qp_.lo[j] > -v_max)) {
      ++diag->limits.saturated;
    } else if (at_hi || at_lo) {
      ++diag->limits.velocity_limited;
    }
  }
}

}  // namespace continuum_navigation
