/**
 * @file potential_field.hpp
 * @brief The reactive potential field of Sec. III-B: attraction of the tip (Eq. 12), repulsion
 *        of the PSP closest to an obstacle (Eq. 13), the gate w (Eq. 15), the damped
 *        pseudo-inverse used in Eq. 14, and the tendon-length / tendon-velocity limits.
 */
#pragma once

#include "continuum_navigation/avoidance_parameters.hpp"

#include <Eigen/Core>

#include <vector>

namespace continuum_navigation {

namespace potential_field {

/// Eq. 12: p_dot = -c (p - p_d) [m/s], scaled by the gate w.
Eigen::Vector3d attractiveVelocity(const Eigen::Vector3d& p, const Eigen::Vector3d& p_d, double c,
                                   double w = 1.0);

/**
 * @brief Magnitude of Eq. 13: eta (1/rho - 1/rho0) / rho^2 for rho < rho0, else 0 [m/s].
 *        rho is floored at min_distance (overlap gives the largest value, never inf/NaN).
 */
double repulsiveMagnitude(double rho, double eta, double rho0, double min_distance);

/// Eq. 13 as a vector: repulsiveMagnitude(...) * w * gradient, gradient = d rho / d p (unit).
Eigen::Vector3d repulsiveVelocity(double rho, const Eigen::Vector3d& gradient, double eta,
                                  double rho0, double min_distance, double w = 1.0);

/// Eq. 15: w = 1 if epsilon < Omega, else 0 (also 0 for a NaN epsilon).
double gate(double epsilon, double omega);

/**
 * @brief Damped pseudo-inverse J^T (J J^T + lambda^2 I)^-1 of a 3 x m Jacobian (Eq. 3, 14).
 *        Its gain is bounded by 1 / (2 lambda) whatever the configuration (a straight arm too).
 */
Eigen::MatrixXd dampedPseudoInverse(const Eigen::Matrix3Xd& jacobian, double damping);

/// J^+ v with the damped pseudo-inverse, without forming J^+ (one 3 x 3 solve) [m/s].
Eigen::VectorXd dampedInverseTimes(const Eigen::Matrix3Xd& jacobian, const Eigen::Vector3d& v,
                                   double damping);

/// A tendon within this fraction of the tendon range of a length limit after a step is at it
/// (the combinations stop tendons there up to rounding) [-].
constexpr double kAtLengthLimit = 1e-9;

/// What limitCommand() did.
struct LimitReport {
  double velocity_scale = 1.0;  ///< factor applied to the whole command (<= 1)
  /// Tendons at a length limit after the step (q_j + dt u_j within kAtLengthLimit of the range
  /// of tendon_min or tendon_max, or beyond, and not moving back in): cut there by
  /// limitCommand(), or stopped there by the combination, with every combination.
  int length_limited = 0;
  int saturated = 0;            ///< tendons held at a length limit (controller; with `qp`:
                                ///< tendons whose bound from a length limit is active)
  int velocity_limited = 0;     ///< `qp` only: tendons at their velocity bound
  /// Factor the controller applied to the whole command for
  /// AvoidanceParameters::body_speed_max (<= 1; 1 when off).
  double body_speed_scale = 1.0;
};

/**
 * @brief Limits a tendon command: first scales the whole vector (keeping its direction) so that
 *        every |u_j| <= tendon_velocity_max, then cuts each u_j so that q_j + dt u_j stays in
 *        [tendon_min, tendon_max] (a tendon already outside is only allowed to move back in),
 *        and counts the tendons at a length limit after the step (LimitReport::length_limited).
 * @param q current (estimated) state [m]; @param u command [m/s], same size.
 */
Eigen::VectorXd limitCommand(const Eigen::VectorXd& q, const Eigen::VectorXd& u,
                             const AvoidanceParameters& parameters, LimitReport* report = nullptr);

}  // namespace potential_field
}  // namespace continuum_navigation
