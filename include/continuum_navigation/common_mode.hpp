/**
 * @file common_mode.hpp
 * @brief The common part of a segment's three tendon deviations: their mean, which lengthens a
 *        constant-curvature segment and, on an arm whose backbone cannot extend, only stretches
 *        or slackens its tendons (AvoidanceParameters::CommonMode).
 */
#pragma once

#include <Eigen/Core>

namespace continuum_navigation {
namespace common_mode {

/**
 * @brief Removes each segment's common part from the columns of a task's Jacobian or from a
 *        command: every row's three entries of a segment lose their mean.
 * @param columns r x 3n (a Jacobian [m/m]) or 1 x 3n / 3n x 1 as a row (a command [m/s]).
 */
void remove(Eigen::Ref<Eigen::MatrixXd> columns);
/// remove() on a 3n command [m/s].
void remove(Eigen::VectorXd* command);

/**
 * @brief The command whose common part brings each segment's mean deviation to `pretension`
 *        at `gain`, with no differential part: gain (pretension - mean(l_i)) on each of the
 *        three tendons of segment i [m/s].
 * @param deviations l, 3n [m]; @param pretension [m]; @param gain [1/s].
 */
Eigen::VectorXd holdVelocity(const Eigen::VectorXd& deviations, double pretension, double gain);

}  // namespace common_mode
}  // namespace continuum_navigation
