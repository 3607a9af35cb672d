#include "continuum_navigation/unwinding.hpp"

namespace continuum_navigation {

Eigen::VectorXd tendonMidRange(const AvoidanceParameters& parameters, Eigen::Index m) {
  return Eigen::VectorXd::Constant(m, 0.5 * (parameters.tendon_min + parameters.tendon_max));
}

double attractionRealised(const Eigen::Matrix3Xd& tip_jacobian, const Eigen::Vector3d& wanted,
                          const Eigen::VectorXd& u) {
  return wanted.squaredNorm() > 0.0 ? (tip_jacobian * u).dot(wanted) / wanted.squaredNorm() : 1.0;
}

bool attractionBlocked(double w, bool any_active, int saturated, double realised) {
  return w > 0.0 && !any_active && saturated > 0 && realised < kBlockedAttractionFraction;
}

bool Unwinding::continues(const Eigen::VectorXd& estimated_state, bool any_active, double w) {
  if (!active_) return false;
  const AvoidanceParameters& p = parameters_;
  const double near = kUnwoundRangeFraction * (p.tendon_max - p.tendon_min);
  const Eigen::VectorXd middle = tendonMidRange(p, estimated_state.size());
  if (any_active || w <= 0.0 || (estimated_state - middle).cwiseAbs().maxCoeff() <= near) {
    active_ = false;
  }
  return active_;
}

void Unwinding::countStep(bool blocked) {
  const AvoidanceParameters& p = parameters_;
  blocked_steps_ = blocked ? blocked_steps_ + 1 : 0;
  if (p.unwind_delay > 0.0 && p.centering_gain > 0.0 && blocked_steps_ * p.dt >= p.unwind_delay) {
    active_ = true;
    blocked_steps_ = 0;
  }
}

void Unwinding::reset() {
  blocked_steps_ = 0;
  active_ = false;
}

}  // namespace continuum_navigation
