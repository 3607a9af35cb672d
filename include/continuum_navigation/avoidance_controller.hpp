/**
 * @file avoidance_controller.hpp
 * @brief Whole-body obstacle avoidance on the estimated pose (Sec. III-B, Fig. 2, Eq. 12-15).
 *
 * One step: forward kinematics of the ESTIMATED state, FCL distance from the estimated body to
 * every obstacle (look_ahead.hpp: or to the volume it sweeps), the PSP closest to each obstacle,
 * the attraction of the tip (Eq. 12) and the repulsion of each PSP (Eq. 13, lateral_escape.hpp),
 * combined into one tendon command (task_combination.hpp, `avoidance.combination`):
 *   - `paper_sum`: u = J_e^+ w p_dot_pd + sum_obstacles J_a^+ w p_dot_O (Eq. 14) with damped
 *     pseudo-inverses;
 *   - `priority`: the repulsions of all active obstacles stacked as the primary task,
 *     u_R = J_R^+ v_R,  u = u_R + (J_e N_R)^+ (w p_dot_pd - J_e u_R) + centering,
 *     N_R = I - J_R^+ J_R, so that the attraction cannot cancel a repulsion;
 *   - `qp` (the default): two bounded QPs with the limits as bounds.
 * With paper_sum and priority a tendon that would cross its length limit is held at the limit and
 * its column removed from every Jacobian, and the tasks are solved again with the remaining
 * tendons; then the whole command is scaled to the velocity limit. Around this, the unwinding out
 * of a constrained local minimum (unwinding.hpp) and the escape from a pinned pose
 * (escape_search.hpp). Inputs it cannot act on: an obstacle inside the estimated body
 * (inside_obstacles.hpp) holds the arm (u = 0) while it is there; a target that unwinding
 * cannot bring closer stalls the attraction, and the arm holds where the limits hold the tip
 * (Unwinding::stalled). Both are flagged in the diagnostics. The controller never sees the true
 * state.
 */
#pragma once

#include "continuum_navigation/avoidance_diagnostics.hpp"
#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/escape_search.hpp"
#include "continuum_navigation/inside_obstacles.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/look_ahead.hpp"
#include "continuum_navigation/obstacle.hpp"
#include "continuum_navigation/obstacle_scene.hpp"
#include "continuum_navigation/potential_field.hpp"
#include "continuum_navigation/task_combination.hpp"
#include "continuum_navigation/unwinding.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace continuum_navigation {

class AvoidanceController {
 public:
  /**
   * @param kinematics geometry; must outlive the controller.
   * @throws std::invalid_argument if the parameters are invalid.
   */
  AvoidanceController(const Kinematics& kinematics, const AvoidanceParameters& parameters);

  /**
   * @brief One control step (Eq. 14).
   * @param estimated_state q_hat, 3 n deviations [m], 1 <= n <= N. While n < N the pose of the
   *        whole body is not estimated yet, so the gate stays closed and u = 0.
   * @param epsilon estimation error of Eq. 15 [m], >= 0 (sum over tips of |y_hat_i - y_i|).
   * @param target p_d, world [m].
   * @param obstacles the obstacles at the current time (see Obstacle::at / obstaclesAt).
   * @param diagnostics optional; filled on success.
   * @return u, 3 N tendon velocities [m/s], within the limits; 0 while an obstacle is inside the
   *         estimated body (AvoidanceDiagnostics::obstacle_inside).
   * @throws std::invalid_argument on a wrong state size, a NaN/inf in the state, epsilon or
   *         target, a tendon deviation outside (-L, L), or an invalid obstacle.
   */
  Eigen::VectorXd step(const Eigen::VectorXd& estimated_state, double epsilon,
                       const Eigen::Vector3d& target, const std::vector<Obstacle>& obstacles,
                       AvoidanceDiagnostics* diagnostics = nullptr);

  /**
   * @brief One control step toward a moving target: the tip task of Eq. 12 becomes
   *        w (p_dot_d + c (p_d - p)), the attraction plus the target's velocity as a
   *        feed-forward, so that the tip keeps up with the target instead of trailing it by
   *        |p_dot_d| / c (the circle of Fig. 5). With p_dot_d = 0 it is step() above.
   * @param target_velocity p_dot_d, world [m/s], finite.
   */
  Eigen::VectorXd step(const Eigen::VectorXd& estimated_state, double epsilon,
                       const Eigen::Vector3d& target, const Eigen::Vector3d& target_velocity,
                       const std::vector<Obstacle>& obstacles,
                       AvoidanceDiagnostics* diagnostics = nullptr);

  /**
   * @brief step() with the estimate's covariance: each obstacle's rho in Eq. 13 is lowered by
   *        the margin uncertainty_margin sigma_n + model_error_margin (AvoidanceParameters),
   *        sigma_n [m] the standard deviation of the PSP's position along the push direction.
   * @param covariance P of the estimate, 3 n x 3 n [m^2] (MultiStageEkf::covariance()), or empty
   *        (sigma_n = 0).
   * @throws std::invalid_argument as step(), and on a covariance of another size or not finite.
   */
  Eigen::VectorXd step(const Eigen::VectorXd& estimated_state, const Eigen::MatrixXd& covariance,
                       double epsilon, const Eigen::Vector3d& target,
                       const Eigen::Vector3d& target_velocity,
                       const std::vector<Obstacle>& obstacles,
                       AvoidanceDiagnostics* diagnostics = nullptr);

  /**
   * @brief step() with the actuators' own tendon deviations (the motors' encoders). With
   *        avoidance.tendon_limits = actuators the tendon length limits, the centering and the
   *        unwinding act on these, the kinematics and the distances on the estimate: where the
   *        arm is not the estimator's model (a Cosserat rod, a real arm) the estimate is the
   *        constant-curvature pose that matches the sensors, whose tendon deviations need not be
   *        the actuators', and limits applied to it let an actuator run into its stop while the
   *        controller believes it has room. With `estimate` they are checked but not used.
   * @param actuator_state 3 N deviations [m], finite, each within (-L, L); may be empty only
   *        with tendon_limits = estimate.
   * @throws std::invalid_argument as step(), and on an actuator state that is missing (with
   *         `actuators`), of another size, not finite or out of range.
   */
  Eigen::VectorXd step(const Eigen::VectorXd& estimated_state, const Eigen::MatrixXd& covariance,
                       const Eigen::VectorXd& actuator_state, double epsilon,
                       const Eigen::Vector3d& target, const Eigen::Vector3d& target_velocity,
                       const std::vector<Obstacle>& obstacles,
                       AvoidanceDiagnostics* diagnostics = nullptr);

  /**
   * @brief step() with obstacles kept between steps (obstacle_scene.hpp): each is moved to
   *        `time` and measured only if it may come within its reach of the body (its bounding
   *        sphere against boxes around the estimated backbone's segments, over the look-ahead's
   *        horizon);
   *        the others cannot push (Eq. 13 is zero beyond rho0) and cost one such test. The
   *        command is that of the list step on every obstacle moved to `time`, but for the
   *        escape search, which looks at the obstacles within reach of the arm's reach ball.
   *        The diagnostics list only the obstacles measured, in scene order
   *        (AvoidanceDiagnostics::scene_indices), and count the others (scene_left_out).
   * @param scene kept obstacles, followed from step to step by its version (InsideObstacles
   *        follows an obstacle without an id by its scene index).
   * @param time the step's time [s], on the obstacles' clock (Obstacle::reference_time), finite.
   * @throws std::invalid_argument as step(), and on a range of influence at or below
   *         min_distance of any of the scene's obstacles (checked once per scene version).
   */
  Eigen::VectorXd step(const Eigen::VectorXd& estimated_state, const Eigen::MatrixXd& covariance,
                       const Eigen::VectorXd& actuator_state, double epsilon,
                       const Eigen::Vector3d& target, const Eigen::Vector3d& target_velocity,
                       const ObstacleScene& scene, double time,
                       AvoidanceDiagnostics* diagnostics = nullptr);

  /// Forgets what step() carries from one step to the next (the count of steps with the
  /// attraction blocked, the unwinding, the best blocked pose and a stall, an escape under way,
  /// the obstacles that were near the body), e.g. on a new target: the next step is that of a
  /// new controller.
  void resetModes();

  const AvoidanceParameters& parameters() const { return parameters_; }
  /// The PSPs lambda_i, tip first within each segment (Kinematics::psps()).
  const std::vector<BackbonePoint>& psps() const { return psps_; }
  /// The collision world of the estimated body as of the last step (with prediction_horizon > 0
  /// its obstacles are the swept pieces, Obstacle::sweptVolume).
  const CollisionWorld& world() const { return world_; }

  /// Index into psps() of the PSP nearest (along the backbone) to a backbone point.
  int closestPsp(const BackbonePoint& point) const;

  /// The push direction with AvoidanceParameters::lateral_escape (lateral_escape::lateralNormal).
  static Eigen::Vector3d lateralNormal(const Obstacle& obstacle, const BodyDistance& distance,
                                       double lateral);

 private:
  /// A step's obstacles: a list at the step's time, or a kept scene at `time`.
  struct StepObstacles {
    const std::vector<Obstacle>* list = nullptr;
    const ObstacleScene* scene = nullptr;
    double time = 0.0;  // [s]
  };

  /// The step after its inputs are checked.
  Eigen::VectorXd run(const Eigen::VectorXd& estimated_state, const Eigen::MatrixXd& covariance,
                      const Eigen::VectorXd& actuator_state, double epsilon,
                      const Eigen::Vector3d& target, const Eigen::Vector3d& target_velocity,
                      const StepObstacles& source, AvoidanceDiagnostics* diagnostics);
  /// The scene's obstacles that may come within their reach of the body (world_ as of this
  /// step), margin the largest distance margin [m], moved to `time`; records which in diag.
  const std::vector<Obstacle>& nearObstacles(const ObstacleScene& scene, double time,
                                             double margin, AvoidanceDiagnostics* diag);
  /// The scene's obstacles the escape search looks at, moved to `time` (reachableObstacles in
  /// the .cpp says which).
  const std::vector<Obstacle>& reachableObstacles(const ObstacleScene& scene, double time);
  /// Hands the diagnostics to the caller, if it asked for them, keeps u as the last command and
  /// returns it.
  Eigen::VectorXd finish(Eigen::VectorXd u, AvoidanceDiagnostics* diag,
                         AvoidanceDiagnostics* diagnostics);
  /// Every input but the obstacles.
  void validateInputs(const Eigen::VectorXd& estimated_state, const Eigen::MatrixXd& covariance,
                      const Eigen::VectorXd& actuator_state, double epsilon,
                      const Eigen::Vector3d& target, const Eigen::Vector3d& target_velocity) const;
  /// Throws unless the obstacle's own range of influence is 0 or beyond min_distance.
  void requireRangeOfInfluence(const Obstacle& obstacle) const;
  /// AvoidanceParameters::tendon_limits is `actuators`.
  bool limitsOnActuators() const {
    return parameters_.tendon_limits == AvoidanceParameters::TendonLimits::Actuators;
  }
  /// AvoidanceParameters::common_mode is `held`.
  bool commonModeHeld() const {
    return parameters_.common_mode == AvoidanceParameters::CommonMode::Held;
  }
  /// `held`: the tasks' Jacobians (terms_) and the centering without the common part.
  void removeCommonMode(Eigen::VectorXd* centre);
  /// `held`: u without its common part plus the pretension hold on the actuators' deviations.
  Eigen::VectorXd holdCommonMode(Eigen::VectorXd u, const Eigen::VectorXd& actuator_state) const;
  /// Throws unless every deviation of `state` lies within (-L, L) (`what` names it).
  void requireDeviationsInRange(const std::string& what, const Eigen::VectorXd& state) const;
  /// While n < N: u = 0, the gate closed, no distances (the body pose is not known yet).
  Eigen::VectorXd partialStateCommand(const Eigen::VectorXd& estimated_state,
                                      const std::vector<Obstacle>& obstacles,
                                      AvoidanceDiagnostics* diag);
  /// Eq. 12 at the tip: J_e and w p_dot_pd, the first task of terms_.
  void attraction(const Eigen::Vector3d& target, const Eigen::Vector3d& target_velocity, double w,
                  std::size_t num_obstacles, AvoidanceDiagnostics* diag);
  /// Eq. 13 at the PSP closest to each obstacle: J_a and w p_dot_O, the other tasks of terms_;
  /// marks the obstacles inside the body. largest_margin: largestMargin(covariance) if already
  /// known this step; computed into it when first needed.
  void repulsions(const std::vector<Obstacle>& obstacles, const Eigen::MatrixXd& covariance,
                  std::optional<double>* largest_margin, double w, AvoidanceDiagnostics* diag);
  /// One obstacle's influence from its distance d (PSP, Eq. 13 push, approach feed-forward).
  /// covariance: P of the estimate, or empty (distanceMargin).
  ObstacleInfluence influence(const Obstacle& obstacle, const BodyDistance& d,
                              const Eigen::MatrixXd& covariance, double w,
                              Eigen::Matrix3Xd* psp_jacobian) const;
  /// The influence of an obstacle culled by the broad phase: rho_bound a lower bound on its rho
  /// [m]; J_a zero, no push.
  ObstacleInfluence culledInfluence(const Obstacle& obstacle, double rho_bound,
                                    Eigen::Matrix3Xd* psp_jacobian) const;
  /// rho0 of Eq. 13 for an obstacle: its own range of influence, or AvoidanceParameters::rho0.
  double rangeOfInfluence(const Obstacle& obstacle) const;
  /// An upper bound on distanceMargin() over every PSP and push direction [m]:
  /// n^T J_a P J_a^T n <= trace(J_a P J_a^T).
  double largestMargin(const Eigen::MatrixXd& covariance) const;
  /// What rho is lowered by at a PSP with Jacobian J_a, pushed along n [m] (uncertainty_margin);
  /// P empty: the model-error margin alone.
  double distanceMargin(const Eigen::Matrix3Xd& psp_jacobian, const Eigen::Vector3d& n,
                        const Eigen::MatrixXd& covariance) const;
  /// The centering velocity k w (l_mid - l) [m/s], zero with the gate closed or k = 0.
  Eigen::VectorXd centering(const Eigen::VectorXd& estimated_state, double w) const;
  /// u = 0: while an obstacle is inside the body, or the attraction is stalled.
  Eigen::VectorXd holdCommand(const Eigen::VectorXd& estimated_state, AvoidanceDiagnostics* diag);
  /// The unwinding command: the centering alone, within the limits.
  Eigen::VectorXd unwindCommand(const Eigen::VectorXd& estimated_state,
                                const Eigen::VectorXd& centre, AvoidanceDiagnostics* diag);
  /// Velocity limit (uniform scaling keeps the direction) and the final length guarantee; keeps
  /// the combination's count of saturated tendons.
  Eigen::VectorXd limits(const Eigen::VectorXd& estimated_state, const Eigen::VectorXd& u,
                         AvoidanceDiagnostics* diag) const;
  /// The escape search when a push is pinned, or again while an escape under way is near.
  Eigen::VectorXd escape(const Eigen::VectorXd& estimated_state, const Eigen::VectorXd& limit_state,
                         const Eigen::VectorXd& u, const StepObstacles& source,
                         bool any_active, AvoidanceDiagnostics* diag);
  /// Counts the step toward the unwinding if the length limits blocked its attraction; flags a
  /// stalled attraction as an unreachable target and returns whether it is stalled.
  bool countBlocked(const Eigen::VectorXd& u, double w, bool any_active, bool reachable,
                    AvoidanceDiagnostics* diag);
  /// AvoidanceParameters::body_speed_max: u scaled down as a whole so that no PSP of the
  /// estimated body (chain_) moves faster; only an escape's u with body_speed_scope `escape`.
  Eigen::VectorXd limitBodySpeed(Eigen::VectorXd u, AvoidanceDiagnostics* diag);

  const Kinematics* kinematics_;
  AvoidanceParameters parameters_;
  std::vector<BackbonePoint> psps_;
  ChainState chain_;
  Eigen::Matrix3Xd psp_jacobian_;  // limitBodySpeed's, kept between steps
  CollisionWorld world_;
  std::unique_ptr<TaskCombination> combination_;  // parameters_.combination
  LookAhead look_ahead_;
  Unwinding unwinding_;
  double reach_radius_;  // reachRadius() [m]
  EscapeSearch escape_search_;
  InsideObstacles inside_obstacles_;
  std::vector<BodyDistance> measured_;  // this step's distance to each obstacle (or its volume)
  bool escaping_ = false;  // the last step's command was an escape move
  TaskTerms terms_;        // the tasks of Eq. 14 in the current step
  // With a scene: the obstacles of this step (near, and for the escape search reachable), the
  // latter's scene indices, and the scene version whose ranges of influence were checked.
  std::vector<std::size_t> reachable_indices_;
  std::vector<Obstacle> near_obstacles_, reachable_obstacles_;
  std::uint64_t checked_scene_version_ = 0;
};

}  // namespace continuum_navigation
