#include "continuum_navigation/tendon_transmission.hpp"

#include "continuum_navigation/validation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace continuum_navigation {

TendonTransmission::TendonTransmission(std::vector<TendonDrive> drives)
    : drives_(std::move(drives)) {
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    const std::string name = "tendons[" + std::to_string(i) + "].";
    const TendonDrive& d = drives_[i];
    validation::requirePositive(name + "pulley_radius", d.pulley_radius);
    validation::requirePositive(name + "gear_ratio", d.gear_ratio);
    if (d.sign != 1.0 && d.sign != -1.0) {
      throw std::invalid_argument("parameter '" + name + "sign' = " +
                                  validation::formatValue(d.sign) + " is not 1 or -1");
    }
    if (!(d.velocity_limit > 0.0)) {
      throw std::invalid_argument("parameter '" + name + "velocity_limit' = " +
                                  validation::formatValue(d.velocity_limit) +
                                  " is out of range: expected (0, inf]");
    }
    validation::requireInRange(name + "zero_position", d.zero_position, -1e9, 1e9);
  }
}

void TendonTransmission::setZeroPositions(const Eigen::VectorXd& motor_positions) {
  validation::requireSize("motor positions", motor_positions.size(), size());
  for (int i = 0; i < size(); ++i) drives_[i].zero_position = motor_positions[i];
}

Eigen::VectorXd TendonTransmission::motorVelocities(const Eigen::VectorXd& tendon_rates,
                                                    double* scale) const {
  validation::requireSize("tendon rates", tendon_rates.size(), size());
  Eigen::VectorXd omega(size());
  double factor = 1.0;
  for (int i = 0; i < size(); ++i) {
    const TendonDrive& d = drives_[i];
    omega[i] = d.sign * d.gear_ratio * tendon_rates[i] / d.pulley_radius;
    if (std::abs(omega[i]) > d.velocity_limit) {
      factor = std::min(factor, d.velocity_limit / std::abs(omega[i]));
    }
  }
  if (scale) *scale = factor;
  return factor * omega;
}

Eigen::VectorXd TendonTransmission::tendonRates(const Eigen::VectorXd& motor_velocities) const {
  validation::requireSize("motor velocities", motor_velocities.size(), size());
  Eigen::VectorXd v(size());
  for (int i = 0; i < size(); ++i) {
    const TendonDrive& d = drives_[i];
    v[i] = d.sign * d.pulley_radius * motor_velocities[i] / d.gear_ratio;
  }
  return v;
}

Eigen::VectorXd TendonTransmission::tendonDeviations(const Eigen::VectorXd& motor_positions) const {
  validation::requireSize("motor positions", motor_positions.size(), size());
  Eigen::VectorXd l(size());
  for (int i = 0; i < size(); ++i) {
    const TendonDrive& d = drives_[i];
    l[i] = d.sign * d.pulley_radius * (motor_positions[i] - d.zero_position) / d.gear_ratio;
  }
  return l;
}

Eigen::VectorXd TendonTransmission::motorPositions(const Eigen::VectorXd& deviations) const {
  validation::requireSize("tendon deviations", deviations.size(), size());
  Eigen::VectorXd theta(size());
  for (int i = 0; i < size(); ++i) {
    const TendonDrive& d = drives_[i];
    theta[i] = d.zero_position + d.sign * d.gear_ratio * deviations[i] / d.pulley_radius;
  }
  return theta;
}

}  // namespace continuum_navigation
