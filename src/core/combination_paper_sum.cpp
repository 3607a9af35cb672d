#include "continuum_navigation/combination_paper_sum.hpp"

#include "continuum_navigation/potential_field.hpp"

namespace continuum_navigation {

void PaperSumCombination::addFreeCommand(const FreeTendonTasks& tasks, Eigen::VectorXd* u,
                                         AvoidanceDiagnostics* diag) {
  const AvoidanceParameters& p = parameters_;
  const std::vector<Eigen::Matrix3Xd>& masked = tasks.masked;
  for (std::size_t k = 0; k < masked.size(); ++k) {
    const Eigen::VectorXd uk =
        potential_field::dampedInverseTimes(masked[k], tasks.velocities[k], p.damping);
    *u += uk;
    if (k > 0) diag->obstacles[k - 1].tendon_velocity = uk;
  }
  if (p.centering_gain > 0.0 && tasks.w > 0.0) {
    // Null space of the (masked) tip Jacobian: (I - J_e^+ J_e) k (q_mid - q).
    const Eigen::Vector3d task = masked[0] * tasks.centre;
    *u += tasks.centre - potential_field::dampedInverseTimes(masked[0], task, p.damping);
  }
}

}  // namespace continuum_navigation
