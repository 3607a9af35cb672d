/**
 * @file unwinding.hpp
 * @brief Escape from a constrained local minimum (AvoidanceParameters::unwind_delay, not in the
 *        paper): after unwind_delay of steps in which tendons held at their limits keep the tip
 *        from moving toward the target with no obstacle active, the arm unwinds toward the middle
 *        of the tendon range, from where the attraction can converge. A target the unwinding
 *        cannot bring closer (out of reach, or blocked again no closer after an unwinding) stalls
 *        the attraction instead: the tip stays at the closest point it reached.
 */
#pragma once

#include "continuum_navigation/avoidance_parameters.hpp"
#include "continuum_navigation/kinematics.hpp"

#include <Eigen/Core>

#include <limits>

namespace continuum_navigation {

/// A step is blocked when less than this fraction of the attraction is realised: the tip still
/// creeps, but too slowly to reach the target before the limits have it stalled.
constexpr double kBlockedAttractionFraction = 0.5;
/// A tip this close to the target has reached it [m] (the evaluator's target tolerance): its
/// attraction is never blocked. So close, the centering outweighs the small attraction, and the
/// share realised says nothing about the limits.
constexpr double kTargetReachedDistance = 5e-3;
/// The unwinding ends once every tendon is within this fraction of the range of the middle (half
/// of the half-range): room enough either way, and reached in finite time although the
/// centering approaches the middle only exponentially.
constexpr double kUnwoundRangeFraction = 0.25;

/// An unwinding has helped when the attraction, blocked again after it, holds the tip at least
/// this much closer to the target than the best blocked pose before it [m]: less is the same
/// minimum again, within the estimated tip's error (about a millimetre), and unwinding once more
/// would only repeat the swing between the limits and mid-range.
constexpr double kUnwindImprovement = 5e-3;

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
 *        active, tendons held (`saturated` > 0), less than kBlockedAttractionFraction of the
 *        attraction realised, and the tip farther than kTargetReachedDistance from the target.
 * @param target_distance |p_tip - p_d| [m].
 */
bool attractionBlocked(double w, bool any_active, int saturated, double realised,
                       double target_distance);

/**
 * @brief Radius of the ball about the base that holds every backbone point of every state within
 *        the tendon limits, N (L + tendon_max) [m] (segment i's arc length is L + mean(l_i)): a
 *        target farther from the base is out of reach whatever the tendons do.
 */
double reachRadius(const Kinematics& kinematics, const AvoidanceParameters& parameters);

/**
 * @brief The unwinding mode, the count of consecutive blocked steps that leads into it, and what
 *        tells a constrained local minimum (another pose, reached from mid-range, gets closer)
 *        from a target out of reach: the tip's distance to the target in the best blocked pose
 *        since an obstacle last acted.
 */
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

  /**
   * @brief After an ordinary (combined) step: counts it if blocked, else restarts the count and
   *        ends a stall. After unwind_delay / dt blocked steps in a row (with unwind_delay > 0 and
   *        centering_gain > 0) the unwinding starts, unless the target is not `reachable` or an
   *        earlier blocked pose (bestBlockedDistance()) was less than kUnwindImprovement farther
   *        from the target than this one: then unwinding cannot bring the tip closer, and the
   *        attraction is stalled instead (stalled()) for as long as it stays blocked (or until
   *        forgetBlockedPoses() / reset()): no count and no unwinding, the controller holds the
   *        tip where the limits hold it.
   * @param blocked attractionBlocked() of this step.
   * @param target_distance |p_tip - p_d| of this step [m].
   * @param reachable whether the target is within reachRadius() of the base.
   */
  void countStep(bool blocked, double target_distance, bool reachable);

  /// Forgets the best blocked pose and a stall: an obstacle acted or the gate closed, so the next
  /// blocked pose is not where the attraction alone led, and unwinding may help there.
  void forgetBlockedPoses();

  /// Forgets the count, the unwinding, the best blocked pose and a stall (a new target).
  void reset();

  bool active() const { return active_; }
  int blockedSteps() const { return blocked_steps_; }
  /// The attraction is blocked where unwinding cannot help (see countStep()): hold the arm.
  bool stalled() const { return stalled_; }
  /// |p_tip - p_d| of the best blocked pose that ended a count [m]; +inf when there is none.
  double bestBlockedDistance() const { return best_blocked_distance_; }

 private:
  AvoidanceParameters parameters_;
  int blocked_steps_ = 0;  // consecutive steps with the attraction blocked by tendon limits
  bool active_ = false;    // unwinding toward mid-range
  bool stalled_ = false;   // blocked where unwinding cannot help
  double best_blocked_distance_ = std::numeric_limits<double>::infinity();  // [m]
};

}  // namespace continuum_navigation
