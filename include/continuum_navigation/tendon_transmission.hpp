/**
 * @file tendon_transmission.hpp
 * @brief Tendon rates and lengths <-> motor velocities and positions: each tendon wound on a
 *        pulley of radius r behind a gear of ratio g, in the direction s = +-1. What the
 *        actuator bridge computes between the controller's `tendon_velocity` and a motor driver.
 *
 * motor velocity omega = s g v / r [rad/s] for a tendon rate v [m/s] (v > 0: the tendon gets
 * longer); tendon deviation l = s r (theta - theta_0) / g [m] for a motor position theta, with
 * theta_0 the motor position of the straight arm (l = 0).
 */
#pragma once

#include <Eigen/Core>

#include <limits>
#include <vector>

namespace continuum_navigation {

/// One tendon's drive.
struct TendonDrive {
  double pulley_radius = 0.01;  ///< r [m], > 0
  double gear_ratio = 1.0;      ///< g, motor turns per pulley turn [-], > 0
  double sign = 1.0;            ///< s, +1 or -1: the motor direction that lengthens the tendon
  /// |omega| limit [rad/s], > 0 (infinity: none).
  double velocity_limit = std::numeric_limits<double>::infinity();
  double zero_position = 0.0;   ///< theta_0, motor position at l = 0 [rad]
};

class TendonTransmission {
 public:
  /// @throws std::invalid_argument naming `tendons[i].<field>`, its value and range.
  explicit TendonTransmission(std::vector<TendonDrive> drives);

  int size() const { return static_cast<int>(drives_.size()); }
  const std::vector<TendonDrive>& drives() const { return drives_; }
  void setZeroPositions(const Eigen::VectorXd& motor_positions);

  /**
   * @brief Motor velocities [rad/s] for tendon rates [m/s]. If one motor would exceed its
   *        limit, all are scaled by the same factor, which keeps the commanded direction in
   *        tendon space (and so the controller's task combination).
   * @param scale the factor applied, 1 if every motor is within its limit; may be null.
   */
  Eigen::VectorXd motorVelocities(const Eigen::VectorXd& tendon_rates, double* scale) const;
  /// Tendon rates [m/s] a motor velocity gives (the inverse of motorVelocities, unscaled).
  Eigen::VectorXd tendonRates(const Eigen::VectorXd& motor_velocities) const;
  /// Tendon deviations [m] from motor positions [rad].
  Eigen::VectorXd tendonDeviations(const Eigen::VectorXd& motor_positions) const;
  /// Motor positions [rad] at tendon deviations [m].
  Eigen::VectorXd motorPositions(const Eigen::VectorXd& deviations) const;

 private:
  std::vector<TendonDrive> drives_;
};

}  // namespace continuum_navigation
