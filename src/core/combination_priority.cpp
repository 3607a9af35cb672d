#include "continuum_navigation/combination_priority.hpp"

#include "continuum_navigation/potential_field.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>

namespace continuum_navigation {

void PriorityCombination::addFreeCommand(const FreeTendonTasks& tasks, Eigen::VectorXd* u,
                                         AvoidanceDiagnostics* diag) {
  *u += priorityCommand(tasks, diag);
}

Eigen::VectorXd PriorityCombination::priorityCommand(const FreeTendonTasks& tasks,
                                                     AvoidanceDiagnostics* diag) {
  // Primary task: the repulsions of every active obstacle, stacked, J_R u = v_R (damped least
  // squares), so that no repulsion is cancelled by another term. Secondary: the attraction in the
  // null space of J_R, (J_e N_R)^+ (v_e - J_e u_R). Last: the centering in the null space of both.
  const std::vector<Eigen::Matrix3Xd>& masked = tasks.masked;
  const std::vector<Eigen::Vector3d>& velocities = tasks.velocities;
  const Eigen::VectorXd& held = tasks.held;
  const Eigen::VectorXd& centre = tasks.centre;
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
    stacked_.row(a) = n.transpose() * masked[1 + active[a]];
    v_r[a] = n.dot(velocities[1 + active[a]]);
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
                                           masked[0], velocities[0], parameters_.damping);
  if (centre.squaredNorm() > 0.0) {
    // Null space of the stacked [J_R; J_e].
    stacked_.bottomRows(3) = masked[0];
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

}  // namespace continuum_navigation
