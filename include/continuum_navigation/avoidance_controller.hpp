/**
 * @file avoidance_controller.hpp
 * @brief Whole-body obstacle avoidance on the estimated pose (Sec. III-B, Fig. 2, Eq. 12-15).
 *
 * One step: forward kinematics of the ESTIMATED state, FCL distance from the estimated body to
 * every obstacle, the PSP closest to each obstacle, then
 *   u = J_e^+ w p_dot_pd + sum_obstacles J_a^+ w p_dot_O                   (Eq. 14)
 * with damped pseudo-inverses (`avoidance.combination: paper_sum`), or by task priority
 * (`priority`, the default): the repulsions of all active obstacles stacked as the primary task,
 *   u_R = J_R^+ v_R,  u = u_R + (J_e N_R)^+ (w p_dot_pd - J_e u_R) + centering,
 * N_R = I - J_R^+ J_R, so that the attraction cannot cancel a repulsion. Either way the command is
 * limited so that no tendon is driven beyond its length limit nor faster than its velocity limit: a
 * tendon that would cross its length limit is held at the limit and its column removed from every
 * Jacobian, and Eq. 14 is solved again with the remaining tendons (so that they
 * still realise the task velocities); then the whole command is scaled to the velocity limit. The
 * controller never sees the true state.
 */
#pragma once

#include "continuum_navigation/box_qp.hpp"
#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/obstacle.hpp"
#include "continuum_navigation/potential_field.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace continuum_navigation {

/// How one obstacle acts on the manipulator in one step (for markers and logs).
struct ObstacleInfluence {
  std::string id;            ///< obstacle id
  double rho = 0.0;          ///< body surface to obstacle surface [m] (<= 0: overlap)
  bool overlapping = false;  ///< estimated body intersects the obstacle
  bool active = false;       ///< rho < rho0 and gate open: repulsion applied
  Eigen::Vector3d body_point = Eigen::Vector3d::Zero();      ///< nearest body point [m]
  Eigen::Vector3d obstacle_point = Eigen::Vector3d::Zero();  ///< nearest obstacle point [m]
  Eigen::Vector3d gradient = Eigen::Vector3d::UnitX();       ///< d rho / d p, unit
  BackbonePoint backbone_point;  ///< backbone point closest to the obstacle
  int psp_index = 0;             ///< index into Kinematics::psps() of the PSP a
  Eigen::Vector3d psp_position = Eigen::Vector3d::Zero();        ///< p(q_hat, lambda_a) [m]
  Eigen::Vector3d repulsive_velocity = Eigen::Vector3d::Zero();  ///< w p_dot_O of Eq. 13 [m/s]
  Eigen::VectorXd tendon_velocity;  ///< J_a^+ w p_dot_O, 3 N [m/s] (saturated columns removed,
                                    ///< before the velocity limit)
};

/// Everything computed in one step besides u.
struct AvoidanceDiagnostics {
  double epsilon = 0.0;     ///< estimation error epsilon given to the step [m]
  double gate = 0.0;        ///< w of Eq. 15
  int active_segments = 0;  ///< segments in the estimated state (gate closed while < N)
  Eigen::Vector3d tip_position = Eigen::Vector3d::Zero();  ///< estimated tip p(q_hat, chi_N) [m]
  Eigen::Vector3d target = Eigen::Vector3d::Zero();        ///< p_d [m]
  Eigen::Vector3d attractive_velocity = Eigen::Vector3d::Zero();  ///< w p_dot_pd of Eq. 12 [m/s]
  std::vector<ObstacleInfluence> obstacles;  ///< one per obstacle, in input order
  Eigen::VectorXd unlimited_command;    ///< Eq. 14 with saturated tendons held, before the velocity
                                        ///< limit, 3 N [m/s]
  potential_field::LimitReport limits;  ///< what the limits did
  bool unwinding = false;        ///< this step unwound the tendons toward mid-range (unwind_delay)
  bool escape_searched = false;  ///< the push was pinned: this step ran the escape search
  bool escaping = false;         ///< this step's command is an escape move (escape_horizon)
};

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
   * @return u, 3 N tendon velocities [m/s], within the limits.
   * @throws std::invalid_argument on a wrong state size, a NaN/inf in the state, epsilon or
   *         target, or an invalid obstacle.
   */
  Eigen::VectorXd step(const Eigen::VectorXd& estimated_state, double epsilon,
                       const Eigen::Vector3d& target, const std::vector<Obstacle>& obstacles,
                       AvoidanceDiagnostics* diagnostics = nullptr);

  /// Forgets what step() carries from one step to the next (the count of steps with the
  /// attraction blocked, the unwinding, an escape under way), e.g. on a new target: the next step
  /// is that of a new controller.
  void resetModes();

  const AvoidanceParameters& parameters() const { return parameters_; }
  /// The PSPs lambda_i, tip first within each segment (Kinematics::psps()).
  const std::vector<BackbonePoint>& psps() const { return psps_; }
  /// The collision world of the estimated body as of the last step (with prediction_horizon > 0
  /// its obstacles are the swept pieces, Obstacle::sweptVolume).
  const CollisionWorld& world() const { return world_; }

  /// Index into psps() of the PSP nearest (along the backbone) to a backbone point.
  int closestPsp(const BackbonePoint& point) const;

  /**
   * @brief The push direction with AvoidanceParameters::lateral_escape: d rho / d p without
   *        `lateral` times its component along the obstacle's velocity, when the obstacle comes
   *        toward the body point; unchanged for a static or receding obstacle. Unit.
   */
  static Eigen::Vector3d lateralNormal(const Obstacle& obstacle, const BodyDistance& distance,
                                       double lateral);

 private:
  const Kinematics* kinematics_;
  AvoidanceParameters parameters_;
  std::vector<BackbonePoint> psps_;
  ChainState chain_;
  CollisionWorld world_;
  ChainState predicted_chain_;  // escape: the pose a candidate command leads to
  CollisionWorld predicted_world_;
  int blocked_steps_ = 0;   // consecutive steps with the attraction blocked by tendon limits
  bool unwinding_ = false;  // unwinding toward mid-range (see AvoidanceParameters::unwind_delay)
  bool escaping_ = false;   // the last step's command was an escape move
  std::vector<std::vector<Obstacle>> ahead_;  // escape: the obstacles at its 8 instants
  std::vector<Obstacle> swept_;           // pieces of the swept volumes (prediction_horizon > 0)
  std::vector<std::size_t> swept_owner_;  // obstacle index of each piece
  // Eq. 14 terms of the current step: J_e and v_e, then J_a and v_a of each obstacle.
  std::vector<Eigen::Matrix3Xd> term_jacobians_;
  std::vector<Eigen::Vector3d> term_velocities_;
  std::vector<Eigen::Matrix3Xd> masked_;  // term_jacobians_ with the held tendons' columns zeroed
  Eigen::MatrixXd stacked_;               // [J_R; J_e] of the priority combination
  BoxQpProblem qp_;                       // the qp combination's problem (allocations reused)

  /// Eq. 14 with the length limits of paper_sum and priority: a tendon that would cross one is
  /// held there and removed from every Jacobian, and the rest is solved again. `centre` is the
  /// centering velocity, w the gate of Eq. 15.
  Eigen::VectorXd heldCommand(const Eigen::VectorXd& estimated_state, double w,
                              const Eigen::VectorXd& centre, AvoidanceDiagnostics* diag);
  /// AvoidanceParameters::escape_horizon h: the smallest clearance to the obstacles of the
  /// poses that u held for h/8, 2h/8, ..., h leads to [m]; ahead_[k] holds the obstacles moved to
  /// instant k. Stops at the first instant at or below `give_up` (then returns that clearance).
  double predictedClearance(const Eigen::VectorXd& estimated_state, const Eigen::VectorXd& u,
                            double give_up);
  /// The escape move, or u if none is better by 1 mm.
  Eigen::VectorXd escapeCommand(const Eigen::VectorXd& estimated_state, const Eigen::VectorXd& u,
                                const std::vector<Obstacle>& obstacles);
  /// Combination::Qp: two bounded QPs (box_qp.hpp) with the limits as bounds.
  Eigen::VectorXd qpCommand(const Eigen::VectorXd& estimated_state, const Eigen::VectorXd& centre,
                            AvoidanceDiagnostics* diag);
  /// Combination::Priority on masked_ / term_velocities_: u without the held tendons' commands
  /// `held`; `centre` is the centering velocity (zero for held tendons).
  Eigen::VectorXd priorityCommand(const Eigen::VectorXd& held, const Eigen::VectorXd& centre,
                                  AvoidanceDiagnostics* diag);
};

}  // namespace continuum_navigation
