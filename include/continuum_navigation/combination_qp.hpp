/**
 * @file combination_qp.hpp
 * @brief Combination::Qp: two bounded QPs (box_qp.hpp) per step with the length and velocity
 *        limits of every tendon as bounds, so that no tendon is held and no task is re-solved
 *        around it: the repulsions alone, then the attraction and the centering with every
 *        active repulsion kept at least as large as the first QP realised.
 */
#pragma once

#include "continuum_navigation/box_qp.hpp"
#include "continuum_navigation/task_combination.hpp"

namespace continuum_navigation {

class QpCombination : public TaskCombination {
 public:
  /// @param parameters validated.
  explicit QpCombination(const AvoidanceParameters& parameters) : parameters_(parameters) {}

  /// Obstacle a's tendon_velocity is the part of u along n_a^T J_a; diag->limits counts the
  /// tendons at a length bound (saturated) or at a velocity bound (velocity_limited).
  Eigen::VectorXd command(const Eigen::VectorXd& estimated_state, double w,
                          const TaskTerms& terms, const Eigen::VectorXd& centre,
                          AvoidanceDiagnostics* diag) override;

 private:
  /// Bounds of u [m/s]: |u_j| <= v_max and l_j + dt u_j within the length limits.
  void setBounds(const Eigen::VectorXd& estimated_state);
  /// Counts in diag->limits the tendons that u leaves at a bound.
  void countBoundTendons(const Eigen::VectorXd& u, AvoidanceDiagnostics* diag) const;

  const AvoidanceParameters parameters_;
  BoxQpProblem qp_;     // allocations reused from step to step
  BoxQpSolver solver_;  // the same
  Eigen::VectorXd repulsion_only_;  // u_1 of the first QP
};

}  // namespace continuum_navigation
