/**
 * @file task_combination.hpp
 * @brief How the attraction (Eq. 12) and the repulsions (Eq. 13) are combined into one tendon
 *        command (Eq. 14 and its variants, AvoidanceParameters::Combination): one interface,
 *        one implementation per combination (combination_paper_sum.hpp, combination_priority.hpp,
 *        combination_qp.hpp).
 */
#pragma once

#include "continuum_navigation/avoidance_diagnostics.hpp"
#include "continuum_navigation/avoidance_parameters.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <memory>
#include <vector>

namespace continuum_navigation {

/// The tasks of Eq. 14 in one step: the tip first, then one per obstacle in input order.
struct TaskTerms {
  std::vector<Eigen::Matrix3Xd> jacobians;  ///< J_e, then J_a of each obstacle's PSP, 3 x 3 N
  std::vector<Eigen::Vector3d> velocities;  ///< w p_dot_pd (Eq. 12), then w p_dot_O (Eq. 13) [m/s]
  /// The controller's last command, 3 N [m/s]; empty before the first step and after
  /// AvoidanceController::resetModes().
  Eigen::VectorXd previous_command;
};

class TaskCombination {
 public:
  virtual ~TaskCombination() = default;

  /**
   * @brief The tendon command of the combined tasks, before the velocity limit (Eq. 14).
   * @param estimated_state q_hat, 3 N [m].
   * @param w gate of Eq. 15.
   * @param terms the tasks (terms.velocities already include w).
   * @param centre centering velocity k w (l_mid - l), 3 N [m/s] (zero when off).
   * @param diag in: obstacles[i].active and .gradient; out: obstacles[i].tendon_velocity and the
   *        tendons stopped by the limits in diag->limits.
   * @return u, 3 N [m/s].
   */
  virtual Eigen::VectorXd command(const Eigen::VectorXd& estimated_state, double w,
                                  const TaskTerms& terms, const Eigen::VectorXd& centre,
                                  AvoidanceDiagnostics* diag) = 0;
};

/// The implementation of parameters.combination (parameters validated).
std::unique_ptr<TaskCombination> makeTaskCombination(const AvoidanceParameters& parameters);

/// Indices of the active obstacles of diag; sets every obstacle's tendon_velocity to m zeros.
std::vector<std::size_t> activeObstacles(AvoidanceDiagnostics* diag, Eigen::Index m);

}  // namespace continuum_navigation
