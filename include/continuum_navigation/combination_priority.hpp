/**
 * @file combination_priority.hpp
 * @brief Combination::Priority: the repulsions of all active obstacles stacked as the primary
 *        task, u_R = J_R^+ v_R, then u = u_R + (J_e N_R)^+ (w p_dot_pd - J_e u_R) + centering,
 *        N_R = I - J_R^+ J_R, so that the attraction cannot cancel a repulsion; length limits by
 *        held tendons.
 */
#pragma once

#include "continuum_navigation/combination_held_tendons.hpp"

#include <Eigen/Core>

namespace continuum_navigation {

class PriorityCombination : public HeldTendonCombination {
 public:
  using HeldTendonCombination::HeldTendonCombination;

 protected:
  /// The prioritised command of the free tendons; obstacle a's share of u_R is its
  /// tendon_velocity.
  void addFreeCommand(const FreeTendonTasks& tasks, Eigen::VectorXd* u,
                      AvoidanceDiagnostics* diag) override;

 private:
  /// u without the held tendons' commands tasks.held [m/s].
  Eigen::VectorXd priorityCommand(const FreeTendonTasks& tasks, AvoidanceDiagnostics* diag);

  Eigen::MatrixXd stacked_;  // [J_R; J_e]
};

}  // namespace continuum_navigation
