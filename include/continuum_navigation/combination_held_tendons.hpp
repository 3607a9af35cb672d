/**
 * @file combination_held_tendons.hpp
 * @brief The length limits of the paper_sum and priority combinations: a tendon that would
 *        cross its length limit is held there and removed from every Jacobian, and the tasks are
 *        solved again with the remaining tendons, so that they still realise the task velocities
 *        instead of being cut afterwards.
 */
#pragma once

#include "continuum_navigation/task_combination.hpp"

#include <vector>

namespace continuum_navigation {

/// The tasks as the free tendons see them in one pass of the held-tendon loop.
struct FreeTendonTasks {
  const std::vector<Eigen::Matrix3Xd>& masked;    ///< task Jacobians, held tendons' columns zeroed
  const std::vector<Eigen::Vector3d>& velocities;  ///< task velocities [m/s]
  const Eigen::VectorXd& held;  ///< commands of the held tendons, 0 for the free ones [m/s]
  double w;                     ///< gate of Eq. 15
  const Eigen::VectorXd& centre;  ///< centering velocity, 0 for the held tendons [m/s]
};

class HeldTendonCombination : public TaskCombination {
 public:
  /// @param parameters validated.
  explicit HeldTendonCombination(const AvoidanceParameters& parameters)
      : parameters_(parameters) {}

  /// Eq. 14 (addFreeCommand) solved again until no free tendon crosses a length limit within
  /// dt; counts the held tendons in diag->limits.saturated.
  Eigen::VectorXd command(const Eigen::VectorXd& estimated_state, double w,
                          const TaskTerms& terms, const Eigen::VectorXd& centre,
                          AvoidanceDiagnostics* diag) final;

 protected:
  /// Adds to *u the command of the free tendons [m/s].
  virtual void addFreeCommand(const FreeTendonTasks& tasks, Eigen::VectorXd* u,
                              AvoidanceDiagnostics* diag) = 0;

  const AvoidanceParameters parameters_;

 private:
  std::vector<Eigen::Matrix3Xd> masked_;  // task Jacobians with the held tendons' columns zeroed
};

}  // namespace continuum_navigation
