#include "continuum_navigation/potential_field.hpp"

#include "continuum_navigation/validation.hpp"

#include <Eigen/Cholesky>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace continuum_navigation {

namespace potential_field {

Eigen::Vector3d attractiveVelocity(const Eigen::Vector3d& p, const Eigen::Vector3d& p_d, double c,
                                   double w) {
  return -w * c * (p - p_d);
}

double repulsiveMagnitude(double rho, double eta, double rho0, double min_distance) {
  if (rho >= rho0) return 0.0;
  const double r = std::max(rho, min_distance);  // overlap (rho <= 0) -> strongest push
  return eta * (1.0 / r - 1.0 / rho0) / (r * r);
}

Eigen::Vector3d repulsiveVelocity(double rho, const Eigen::Vector3d& gradient, double eta,
                                  double rho0, double min_distance, double w) {
  return w * repulsiveMagnitude(rho, eta, rho0, min_distance) * gradient;
}

double gate(double epsilon, double omega) { return epsilon < omega ? 1.0 : 0.0; }

Eigen::MatrixXd dampedPseudoInverse(const Eigen::Matrix3Xd& jacobian, double damping) {
  const Eigen::Matrix3d a =
      jacobian * jacobian.transpose() + damping * damping * Eigen::Matrix3d::Identity();
  return jacobian.transpose() * a.ldlt().solve(Eigen::Matrix3d::Identity());
}

Eigen::VectorXd dampedInverseTimes(const Eigen::Matrix3Xd& jacobian, const Eigen::Vector3d& v,
                                   double damping) {
  const Eigen::Matrix3d a =
      jacobian * jacobian.transpose() + damping * damping * Eigen::Matrix3d::Identity();
  return jacobian.transpose() * a.ldlt().solve(v);
}

Eigen::VectorXd limitCommand(const Eigen::VectorXd& q, const Eigen::VectorXd& u,
                             const AvoidanceParameters& parameters, LimitReport* report) {
  validation::requireSize("tendon velocity command", u.size(), q.size());
  LimitReport r;
  const double peak = u.cwiseAbs().maxCoeff();
  if (peak > parameters.tendon_velocity_max)
    r.velocity_scale = parameters.tendon_velocity_max / peak;
  // The clamp only removes the rounding of the scaling (one ulp), it never changes the direction.
  Eigen::VectorXd limited = (r.velocity_scale * u)
                                .cwiseMin(parameters.tendon_velocity_max)
                                .cwiseMax(-parameters.tendon_velocity_max);
  const double dt = parameters.dt;
  const double lo = parameters.tendon_min;
  const double hi = parameters.tendon_max;
  // A tendon this close to a limit after the step is at it: the combinations stop tendons at
  // their limits up to rounding (qp: its bounds, paper_sum / priority: the held tendons).
  const double at_limit = kAtLengthLimit * (hi - lo);
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    double& v = limited[j];
    if (v > 0.0 && q[j] + dt * v > hi) {
      v = std::max(0.0, (hi - q[j]) / dt);
      // Rounding may leave q + dt v one ulp above the limit.
      while (v > 0.0 && q[j] + dt * v > hi) v = std::nextafter(v, 0.0);
    } else if (v < 0.0 && q[j] + dt * v < lo) {
      v = std::min(0.0, (lo - q[j]) / dt);
      while (v < 0.0 && q[j] + dt * v < lo) v = std::nextafter(v, 0.0);
    }
    const double next = q[j] + dt * v;
    if ((v >= 0.0 && next >= hi - at_limit) || (v <= 0.0 && next <= lo + at_limit)) {
      ++r.length_limited;
    }
  }
  if (report) *report = r;
  return limited;
}

}  // namespace potential_field
}  // namespace continuum_navigation
