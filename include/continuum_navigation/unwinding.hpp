/**
 * @file unwinding.hpp
 * @brief Escape from a constrained local minimum (AvoidanceParameters::unwind_delay, not in the
 *        paper): after unwind_delay of steps in which tendons held at their limits keep the tip
 *        from moving toward the target with no obstacle active, the arm unwinds toward the middle
 *        of the tendon range, from where the attraction can converge.
 */
#pragma once

#include "continuum_navigation/avoidance_parameters.hpp"

#include <Eigen/Core>

namespace continuum_navigation {

/// A step is blocked when less than this fraction of the attraction is realised: the tip still
/// creeps, but too slowly to reach the target before the limits have it stalled.
constexpr double kBlockedAttractionFraction = 0.5;
/// The unwinding ends once every tendon is within this fraction of the range of the middle (half
/// of the half-range): room enough either way, and reached in finite time although the
/// centering approaches the middle only exponentially.
constexpr double kUnwoundRangeFraction = 0.25;

/// The middle of the tendon range, (tendon_min + tendon_max) / 2 for each of m tendons [m].
Eigen::VectorXd tendonMidRange(const AvoidanceParameters& parameters, Eigen::Index m);

/**
 * @brief Share of the wanted tip velocity v_e that u realises, (J_e u) . v_e / |v_e|^2 [-];
 *        1 when nothing is wanted.
 * @param tip_jacobian J_e, 3 x m [m/m]; @param wanted v_e [m/s]; @param u m [m/s].
 */
double attractionRealised(const Eigen::Matrix3Xd& tip_jacobian, const Eigen::Vector3d& wanted,
                          const Eigen::VectorXd& u);

/**
 * @brief Whether a step's attraction is blocked by the length limits: gate open, no obstacle
 *        active, tendons held (`saturated` > 0) and less than kBlockedAttractionFraction of the
 *        attraction realised.
 */
bool attractionBlocked(double w, bool any_active, int saturated, double realised);

/// The unwinding mode and the count of consecutive blocked steps that leads into it.
class Unwinding {
 public:
  /// @param parameters validated (unwind_delay [s], dt [s], centering_gain, tendon limits [m]).
  explicit Unwinding(const AvoidanceParameters& parameters) : parameters_(parameters) {}

  /**
   * @brief Whether this step unwinds. Leaves the unwinding first as soon as an obstacle is
   *        active, the gate w is closed, or every tendon of q_hat [m] is within
   *        kUnwoundRangeFraction of the range of the middle.
   */
  bool continues(const Eigen::VectorXd& estimated_state, bool any_active, double w);

  /// After an ordinary (combined) step: counts it if blocked, else restarts the count; after
  /// unwind_delay / dt blocked steps in a row (with centering_gain > 0) the unwinding starts.
  void countStep(bool blocked);

  /// Forgets the count and the unwinding.
  void reset();

  bool active() const { return active_; }
  int blockedSteps() const { return blocked_steps_; }

 private:
  AvoidanceParameters parameters_;
  int blocked_steps_ = 0;  // consecutive steps with the attraction blocked by tendon limits
  bool active_ = false;    // unwinding toward mid-range
};

}  // namespace continuum_navigation
