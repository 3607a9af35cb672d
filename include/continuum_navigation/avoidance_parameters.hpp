/**
 * @file avoidance_parameters.hpp
 * @brief Parameters of the avoidance controller (group `avoidance` in YAML, `--set` and on the
 *        ROS parameter server), validated in one place.
 */
#pragma once

#include "continuum_navigation/parameter_fields.hpp"

#include <string>

namespace continuum_navigation {

/**
 * @brief Parameters of the avoidance controller (group `avoidance`). Defaults: Table I for c,
 *        eta, rho0, Omega; the others are this package's choices (see docs/avoidance.md).
 *        PSPs per segment come from ManipulatorParameters::psps_per_segment.
 */
struct AvoidanceParameters {
  /// How the attraction and the repulsion tasks are combined into one tendon command.
  enum class Combination {
    /// Eq. 14 of the paper: one damped pseudo-inverse per task, summed (the tasks can cancel).
    PaperSum,
    /// Task priority: the repulsions of all active obstacles stacked as the primary task (one
    /// damped least-squares solve), the attraction and the centering in its null space.
    Priority,
    /// Two bounded quadratic programs per step (box_qp.hpp): the repulsions alone (damped least
    /// squares along each gradient), then the attraction and the centering with every active
    /// repulsion as the inequality n_a^T J_a u >= (what the first realised), the length and
    /// velocity limits of every tendon as bounds of both, so that the limits never cascade into
    /// held tendons.
    Qp,
  };
  /// `avoidance.combination`: `paper_sum`, `priority` or `qp`.
  Combination combination = Combination::Qp;
  /// Whose tendon deviations the length limits, the centering and the unwinding act on.
  enum class TendonLimits {
    /// The estimate's (the paper: everything from the estimated state).
    Estimate,
    /// The actuators' (the motors' encoders; in simulation the plant's state), which the caller
    /// passes to every step: on an arm that is not the estimator's model the estimate's
    /// constant-curvature deviations need not be the actuators', and limits applied to them let
    /// an actuator run into its stop while the controller believes it has room.
    Actuators,
  };
  /// `avoidance.tendon_limits`: `estimate` or `actuators`.
  TendonLimits tendon_limits = TendonLimits::Estimate;
  /// What the commands do with the common part of a segment's three tendon motions, which
  /// lengthens a constant-curvature segment (docs/avoidance.md#the-common-part-of-the-tendons).
  enum class CommonMode {
    /// The model's (the paper): the tasks may use it like any other motion.
    Free,
    /// For an arm whose backbone cannot extend, where it only stretches or slackens the tendons:
    /// the tip and PSP tasks and the centering are taken without it, and the command's common
    /// part only holds each segment's mean deviation at `pretension`, so the tendons stay taut.
    Held,
  };
  /// `avoidance.common_mode`: `free` or `held`.
  CommonMode common_mode = CommonMode::Free;
  /// The mean deviation of each segment's three tendons that `held` keeps [m], in
  /// [tendon_min, 0]: below 0 all three are pulled against the backbone by that much.
  double pretension = -0.002;
  /// How fast `held` brings a segment's mean deviation to `pretension` [1/s], in (0, 1e3].
  double pretension_gain = 2.0;
  double c = 2.0;       ///< attractor stiffness c of Eq. 12 [1/s], >= 0 (Table I: 2)
  double eta = 2e-7;    ///< repulsion constant eta of Eq. 13 [m^4/s], >= 0 (Table I: 2e-7;
                        ///< 0 disables avoidance, for comparisons)
  double rho0 = 0.07;   ///< range of influence rho_0 of Eq. 13 [m], > 0 (Table I: 0.07)
  double omega = 0.06;  ///< gate threshold Omega of Eq. 15 on epsilon [m], > 0 (Table I: 0.06)
  double body_radius = 0.015;  ///< radius of the body capsules [m], > 0 (rho is measured from
                               ///< the body surface)
  double min_distance = 1e-3;  ///< floor of rho in Eq. 13 [m], in (0, rho0): used on overlap,
                               ///< where it gives the strongest push out
  double damping = 0.02;       ///< lambda of J^T (J J^T + lambda^2 I)^-1 [-], > 0
  double tendon_min = -0.03;   ///< lower limit of every l_ij [m] (as PlantParameters)
  double tendon_max = 0.03;    ///< upper limit of every l_ij [m], > tendon_min
  double tendon_velocity_max = 0.05;  ///< limit of every |dl_ij/dt| [m/s], > 0
  double dt = 0.025;  ///< control period Delta t [s] (Table I), used by the length limit
  /// Gain of a secondary task, not in the paper, that pulls the tendons toward the middle of
  /// their range in the null space of the tip Jacobian [1/s], >= 0 (0: Eq. 14 exactly). It keeps
  /// the redundant arm away from its tendon limits, so that it can still dodge and, once an
  /// obstacle has passed, return to the target instead of stalling at the limits.
  double centering_gain = 1.0;
  /// Gain of a velocity feed-forward, not in the paper [-], >= 0 (0: Eq. 13 only): the
  /// repulsive velocity of Eq. 13 gets k max(0, v_O . n) n, n = d rho / d p, v_O the velocity of
  /// the obstacle's nearest point, so that an approaching obstacle is outrun, not only repelled.
  double approach_gain = 0.0;
  /// Look-ahead, not in the paper [s], >= 0 (0: Eq. 13 on the obstacle as it is now): rho and
  /// d rho / d p are measured to the volume each obstacle sweeps over the next horizon seconds at
  /// its current velocity (Obstacle::sweptVolume), so that the arm starts to give way earlier and
  /// more to the side of the obstacle's path. A static obstacle is unaffected.
  double prediction_horizon = 0.5;
  /// Escape from constrained local minima, not in the paper [s], >= 0 (0: never): once tendons
  /// held at their limits have kept the tip from moving toward the target (less than half of the
  /// attraction realised) for this long with no obstacle within rho0, the arm unwinds, u =
  /// centering_gain (l_mid - l), until every tendon is within a quarter of its range of the
  /// middle or an obstacle comes within rho0; then Eq. 14 resumes. Needs centering_gain > 0.
  /// Not for a target out of reach, nor again for a target that the last unwinding did not bring
  /// closer: the arm then holds where the limits hold the tip (unwinding.hpp).
  double unwind_delay = 1.0;
  /// Weight of a repulsion inequality relative to the tip task in the `qp` combination [-], in
  /// [1e-6, 1e9] (both are squared velocities): large enough that a repulsion the limits allow
  /// is met almost exactly, and one they do not allow is realised as far as they do.
  double repulsion_weight = 1e6;
  /// Sideways escape, not in the paper [-], in [0, 1] (0: d rho / d p as it is): when an obstacle
  /// moves toward the body point, this fraction of the gradient's component along the obstacle's
  /// velocity is removed, so that the body gives way sideways, out of the obstacle's path, instead
  /// of fleeing ahead of it along the path (which a body fixed at its base cannot do for long).
  double lateral_escape = 0.5;
  /// Escape from a pinned pose, not in the paper [s], >= 0 (0: off). When an active repulsion
  /// of a moving obstacle within half its rho0 is realised by less than a quarter of the push
  /// the velocity limit alone would leave (the smaller of Eq. 13's push after uniform scaling and
  /// v_max |n^T J_a|_1, the most any command within the limit gives), i.e. the tendon length
  /// limits block the directions that would increase rho, each tendon in turn is set to full
  /// speed in either direction on top of the command; the candidate whose pose, held for up to
  /// escape_horizon, keeps the largest clearance to the moving obstacles moved ahead as far (8
  /// instants) without coming within min_distance of a fixed one replaces the command if it beats
  /// the command's own prediction by 1 mm. Not run while a fixed obstacle is within its range.
  double escape_horizon = 2.0;
  /// What the estimate does not know, not in the paper: rho of Eq. 13 is lowered by
  /// uncertainty_margin sigma_n + model_error_margin, sigma_n = sqrt(n^T J_a P J_a^T n) [m] the
  /// standard deviation of the PSP's position along the gradient n under the estimate's
  /// covariance P (when step() is given P), so that an uncertain body keeps more distance.
  /// [-] (standard deviations), >= 0; 0: off.
  double uncertainty_margin = 0.0;
  /// Model error the covariance does not contain (a real arm is not constant curvature) [m],
  /// >= 0; 0: off. See uncertainty_margin.
  double model_error_margin = 0.0;
  /// `qp` only, not in the paper: mu of the term mu^2 |u - u_prev|^2 added to the second QP,
  /// u_prev the controller's last command [-], in [0, 100]; 0: off. The tip task leaves most
  /// tendon directions to the damping lambda^2 alone, so with the repulsions and the bounds
  /// active the minimiser can jump between far-apart vertices of the bounds from one step to
  /// the next (full-speed reversals); the term makes such a jump cost what it costs a motor.
  double command_smoothing = 0.0;
  /// Not in the paper: the largest speed |J_a u| of any PSP of the estimated body (the tips
  /// among them) the command may give [m/s], >= 0; 0: off. The escape's command (and with
  /// body_speed_scope `all` the combination's) is scaled down as a whole (direction kept, so
  /// the bounds still hold) to keep it:
  /// at the tendon velocity limit the tip of three segments moves up to about 2 m/s, and a
  /// plant that is not the model departs from the estimate the more the faster it moves.
  double body_speed_max = 0.0;
  /// Which commands body_speed_max limits.
  enum class BodySpeedScope {
    /// The escape's moves only, which whip the body across the obstacles' paths; the
    /// combination's command near an obstacle is a push that slowing would weaken.
    Escape,
    /// Every command, the combination's too.
    All,
  };
  /// `avoidance.body_speed_scope`: `escape` or `all`.
  BodySpeedScope body_speed_scope = BodySpeedScope::Escape;

  /// @throws std::invalid_argument naming `avoidance.<field>`, its value and the allowed range.
  void validate() const;

  /// Calls the visitor with every field by name (`avoidance.<field>` in YAML and `--set`,
  /// `~avoidance/<field>` on the ROS parameter server); `combination`, `tendon_limits`,
  /// `common_mode` and `body_speed_scope` are choices.
  void visitFields(FieldVisitor& visitor);
  /// The fields a running controller can change (live tuning, docs/live_tuning.md): all but the
  /// physical quantities shared with the plant (body_radius, the tendon limits, dt) and the
  /// choices that decide whether the controller reads the actuators (tendon_limits, common_mode).
  void visitLiveFields(FieldVisitor& visitor);
  static constexpr const char* kGroup = "avoidance";

  /// Name of a combination as written in YAML / `--set avoidance.combination=...`.
  static std::string combinationName(Combination combination);
  /// @throws std::invalid_argument naming `avoidance.combination` on an unknown name.
  static Combination parseCombination(const std::string& name);
  /// Name of a TendonLimits value as written in YAML / `--set avoidance.tendon_limits=...`.
  static std::string tendonLimitsName(TendonLimits limits);
  /// @throws std::invalid_argument naming `avoidance.tendon_limits` on an unknown name.
  static TendonLimits parseTendonLimits(const std::string& name);
  /// Name of a CommonMode value as written in YAML / `--set avoidance.common_mode=...`.
  static std::string commonModeName(CommonMode mode);
  /// @throws std::invalid_argument naming `avoidance.common_mode` on an unknown name.
  static CommonMode parseCommonMode(const std::string& name);
  /// Name of a BodySpeedScope value as written in YAML / `--set avoidance.body_speed_scope=...`.
  static std::string bodySpeedScopeName(BodySpeedScope scope);
  /// @throws std::invalid_argument naming `avoidance.body_speed_scope` on an unknown name.
  static BodySpeedScope parseBodySpeedScope(const std::string& name);

};

}  // namespace continuum_navigation
