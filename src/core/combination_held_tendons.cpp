#include "continuum_navigation/combination_held_tendons.hpp"

namespace continuum_navigation {

Eigen::VectorXd HeldTendonCombination::command(const Eigen::VectorXd& estimated_state, double w,
                                               const TaskTerms& terms,
                                               const Eigen::VectorXd& centre,
                                               AvoidanceDiagnostics* diag) {
  const AvoidanceParameters& p = parameters_;
  const Eigen::Index m = estimated_state.size();
  Eigen::VectorXd u;
  Eigen::VectorXd held = Eigen::VectorXd::Zero(m);  // commands of the held tendons
  std::vector<bool> free(m, true);
  masked_.resize(terms.jacobians.size());
  // Each pass holds at least one more tendon, or is the last.
  for (Eigen::Index iteration = 0; iteration <= m; ++iteration) {
    u = held;
    for (std::size_t k = 0; k < terms.jacobians.size(); ++k) {
      masked_[k] = terms.jacobians[k];
      for (Eigen::Index j = 0; j < m; ++j) {
        if (!free[j]) masked_[k].col(j).setZero();
      }
    }
    Eigen::VectorXd free_centre = centre;  // the held tendons do not take part
    for (Eigen::Index j = 0; j < m; ++j) {
      if (!free[j]) free_centre[j] = 0.0;
    }
    addFreeCommand({masked_, terms.velocities, held, w, free_centre}, &u, diag);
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

}  // namespace continuum_navigation
