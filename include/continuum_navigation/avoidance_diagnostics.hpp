/**
 * @file avoidance_diagnostics.hpp
 * @brief What one step of the avoidance controller computed besides u (for markers and logs),
 *        filled stage by stage by the controller and its parts.
 */
#pragma once

#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/potential_field.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>

namespace continuum_navigation {

/// How one obstacle acts on the manipulator in one step (for markers and logs).
struct ObstacleInfluence {
  std::string id;            ///< obstacle id
  double rho = 0.0;          ///< body surface to obstacle surface [m] (<= 0: overlap), minus margin
  /// What rho was lowered by for what the estimate does not know [m]
  /// (AvoidanceParameters::uncertainty_margin); 0 when off.
  double margin = 0.0;
  bool overlapping = false;  ///< estimated body intersects the obstacle (its swept volume with
                             ///< the look-ahead)
  /// The obstacle as it is now reaches the backbone of the estimated body, first seen there or
  /// from beyond rho0 within one step (inside_obstacles.hpp): an input Eq. 13 cannot act on, so
  /// the step holds (u = 0).
  bool inside = false;
  bool active = false;       ///< rho < rho0 and gate open: repulsion applied
  /// Beyond its reach by the broad phase (its bounding sphere against boxes around the body):
  /// rho is then a lower bound and the points, gradient and PSP are not measured.
  bool culled = false;
  double range_of_influence = 0.0;  ///< rho0 of Eq. 13 for this obstacle [m]
  bool moves = false;               ///< the obstacle moves (Obstacle::moves)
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
  double target_distance = 0.0;  ///< |p_tip - p_d| of the estimated tip [m] (all N segments)
  /// w p_dot_pd of Eq. 12, plus w p_dot_d for a moving target [m/s]
  Eigen::Vector3d attractive_velocity = Eigen::Vector3d::Zero();
  std::vector<ObstacleInfluence> obstacles;  ///< one per obstacle, in input order
  /// With an ObstacleScene: the scene index of each entry of `obstacles` (the scene's obstacles
  /// that were measured); empty with a list.
  std::vector<std::size_t> scene_indices;
  /// With an ObstacleScene: its obstacles left out of the step, beyond their reach of the body.
  std::size_t scene_left_out = 0;
  Eigen::VectorXd unlimited_command;    ///< Eq. 14 with saturated tendons held, before the velocity
                                        ///< limit, 3 N [m/s]
  potential_field::LimitReport limits;  ///< what the limits did
  bool unwinding = false;        ///< this step unwound the tendons toward mid-range (unwind_delay)
  bool escape_searched = false;  ///< the push was pinned: this step ran the escape search
  bool escaping = false;         ///< this step's command is an escape move (escape_horizon)
  /// An obstacle is inside the body (ObstacleInfluence::inside): this step holds, u = 0.
  bool obstacle_inside = false;
  /// The target is out of reach (farther from the base than reachRadius()), or the limits block
  /// the attraction and unwinding does not bring the tip closer (Unwinding::stalled()): the tip
  /// stays at the closest point it reached, target_distance from the target.
  bool target_unreachable = false;
};

}  // namespace continuum_navigation
