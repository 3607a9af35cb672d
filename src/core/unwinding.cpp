#include "continuum_navigation/unwinding.hpp"

#include <algorithm>

namespace continuum_navigation {

double reachRadius(const Kinematics& kinematics, const AvoidanceParameters& parameters) {
  const ManipulatorParameters& m = kinematics.parameters();
  return m.num_segments * (m.segment_length + parameters.tendon_max);
}

Eigen::VectorXd tendonMidRange(const AvoidanceParameters& parameters, Eigen::Index m) {
  return Eigen::VectorXd::Constant(m, 0.5 * (parameters.tendon_min + parameters.tendon_max));
}

double attractionRealised(const Eigen::Matrix3Xd& tip_jacobian, const Eigen::Vector3d& wanted,
                          const Eigen::VectorXd& u) {
  return wanted.squaredNorm() > 0.0 ? (tip_jacobian * u).dot(wanted) / wanted.squaredNorm() : 1.0;
}

bool attractionBlocked(double w, bool any_active, int saturated, double realised,
                       double target_distance) {
  return w > 0.0 && !any_active && saturated > 0 && realised < kBlockedAttractionFraction &&
         target_distance > kTargetReachedDistance;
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

void Unwinding::countStep(bool blocked, double target_distance, bool reachable) {
  const AvoidanceParameters& p = parameters_;
  if (!blocked) {
    // The attraction moves the tip again (the target moved): the stall, if any, is over.
    blocked_steps_ = 0;
    stalled_ = false;
    return;
  }
  if (stalled_) return;
  ++blocked_steps_;
  if (!(p.unwind_delay > 0.0 && p.centering_gain > 0.0) ||
      blocked_steps_ * p.dt < p.unwind_delay) {
    return;
  }
  blocked_steps_ = 0;
  // The first blocked pose may be a minimum that a pose reached from mid-range avoids; the same
  // distance again after an unwinding, or a target out of reach, is not.
  const bool helps = reachable && target_distance < best_blocked_distance_ - kUnwindImprovement;
  best_blocked_distance_ = std::min(best_blocked_distance_, target_distance);
  if (helps) {
    active_ = true;
  } else {
    stalled_ = true;
  }
}

void Unwinding::forgetBlockedPoses() {
  stalled_ = false;
  best_blocked_distance_ = std::numeric_limits<double>::infinity();
}

void Unwinding::reset() {
  blocked_steps_ = 0;
  active_ = false;
  forgetBlockedPoses();
}

}  // namespace continuum_navigation
