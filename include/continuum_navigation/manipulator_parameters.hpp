/**
 * @file manipulator_parameters.hpp
 * @brief Geometry of a tendon-driven multi-segment continuum manipulator (Table I defaults).
 */
#pragma once

#include "continuum_navigation/parameter_fields.hpp"

namespace continuum_navigation {

/**
 * @brief Geometry and sampling of the manipulator. Defaults are the paper's Table I.
 *
 * Convention (also in the README): segment i has three tendons at angles
 * sigma_j = 0, 2pi/3, 4pi/3 about the z axis of its base frame (z along the backbone tangent at
 * the segment base, x toward tendon 1), at radius d from the backbone. The state is l_ij, the
 * deviation of tendon j of segment i from the nominal length L (tendon length L + l_ij) [m].
 */
struct ManipulatorParameters {
  int num_segments = 3;           ///< N, number of segments [-], in [1, 32]
  double segment_length = 0.12;   ///< L, nominal segment (and tendon) length [m], > 0
  double tendon_radius = 0.0134;  ///< d, distance of the tendons from the backbone [m], > 0
  int samples_per_segment = 10;   ///< backbone samples per segment for tf/markers/collision [-]
  int psps_per_segment = 5;       ///< points subjected to potential per segment [-] (Sec. IV: 5)

  // The arm's physical limits and its control period: one home for every part (plant,
  // estimator, controller), whose own copies follow these (shared_quantities.hpp).
  double dt = 0.025;                  ///< control period Delta t [s] (Table I: 40 Hz), in [1e-6, 1]
  double tendon_min = -0.03;          ///< lower limit of every l_ij [m], in (-L, 0]
  double tendon_max = 0.03;           ///< upper limit of every l_ij [m], in (tendon_min, L]
  double tendon_velocity_max = 0.05;  ///< limit of every |dl_ij/dt| [m/s], in [1e-9, 10]
  double body_radius = 0.015;         ///< radius of the body capsules [m], in [1e-6, 1]

  /// Throws std::invalid_argument naming the first field out of range, its value and the range.
  void validate() const;
  /// Calls the visitor with every field by name (`manipulator.<field>` in YAML and `--set`,
  /// `~manipulator/<field>` on the ROS parameter server).
  void visitFields(FieldVisitor& visitor);
  static constexpr const char* kGroup = "manipulator";
};

}  // namespace continuum_navigation
