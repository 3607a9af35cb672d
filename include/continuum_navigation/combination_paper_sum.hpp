/**
 * @file combination_paper_sum.hpp
 * @brief Combination::PaperSum, Eq. 14 of the paper: one damped pseudo-inverse per task, summed,
 *        u = J_e^+ w p_dot_pd + sum_obstacles J_a^+ w p_dot_O (the tasks can cancel), plus the
 *        centering in the null space of J_e; length limits by held tendons.
 */
#pragma once

#include "continuum_navigation/combination_held_tendons.hpp"

namespace continuum_navigation {

class PaperSumCombination : public HeldTendonCombination {
 public:
  using HeldTendonCombination::HeldTendonCombination;

 protected:
  /// Eq. 14 on the masked Jacobians; obstacle i's term is its tendon_velocity.
  void addFreeCommand(const FreeTendonTasks& tasks, Eigen::VectorXd* u,
                      AvoidanceDiagnostics* diag) override;
};

}  // namespace continuum_navigation
