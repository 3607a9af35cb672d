/**
 * @file plant.hpp
 * @brief The simulated manipulator: Eq. 6, x_{k+1} = x_k + dt u_k (+ an optional random walk),
 * inside tendon-length limits.
 */
#pragma once

#include "continuum_navigation/parameter_fields.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <string>

namespace continuum_navigation {

/// Plant parameters. The limits bound every tendon deviation l_ij of the true state.
struct PlantParameters {
  double dt = 0.025;          ///< sampling time Delta t [s] (Table I), in (0, 1]
  double tendon_min = -0.03;  ///< lower limit of every l_ij [m], > -L
  double tendon_max = 0.03;   ///< upper limit of every l_ij [m], > tendon_min
  /// Variance of an independent random walk of every tendon per sample [m^2], >= 0: the truth
  /// the estimator's Q (estimator.process_noise) describes. 0 = the plant is Eq. 6 exactly.
  double process_noise = 0.0;
  /// The true body for the state (simulation/true_body.hpp): the constant-curvature model
  /// itself, or the Cosserat rod of docs/cosserat.md (group `cosserat`; in the evaluator's
  /// estimation scenarios only, so far).
  enum class Model { kConstantCurvature, kCosserat };
  /// `plant.model`: `constant_curvature` (default) | `cosserat`.
  Model model = Model::kConstantCurvature;
  static std::string modelName(Model model);
  /// @throws std::invalid_argument naming `plant.model` and the accepted names.
  static Model parseModel(const std::string& name);

  /// @param segment_length L [m], used to check tendon_min > -L (a tendon of positive length).
  /// @throws std::invalid_argument naming the parameter, its value and the allowed range.
  void validate(double segment_length) const;
  /// Calls the visitor with every field by name (`plant.<field>` in YAML and `--set`,
  /// `~plant/<field>` on the ROS parameter server).
  void visitFields(FieldVisitor& visitor);
  static constexpr const char* kGroup = "plant";
};

/// The random walk's seed of a simulation whose tracker has tracker_seed: a stream of its own, so
/// that the tracker's noise is the same with and without a random walk.
inline std::uint64_t plantNoiseSeed(std::uint64_t tracker_seed) {
  return tracker_seed ^ 0x70726F636573736EULL;  // "processn"
}

/**
 * @brief True tendon state driven by a tendon-velocity command (Eq. 6).
 *
 * The commanded state never leaves [tendon_min, tendon_max]: each tendon is clamped at its limit.
 */
class Plant {
 public:
  /// @param initial_state 3 N deviations [m], each inside the limits.
  /// @param seed seed of the random walk's own generator (used only if process_noise > 0).
  Plant(const PlantParameters& parameters, double segment_length,
        const Eigen::VectorXd& initial_state, std::uint64_t seed = 0);

  /**
   * @brief Advances one sample: x <- clamp(x + dt u + w), w ~ N(0, process_noise I).
   * @param u tendon velocities [m/s], same size as the state, finite.
   * @return true if any tendon was stopped at a limit in this step.
   * @throws std::invalid_argument on a wrong size or a non-finite entry (state unchanged).
   */
  bool step(const Eigen::VectorXd& u);

  /// Replaces the state (3 N deviations inside the limits) [m].
  void reset(const Eigen::VectorXd& state);

  const Eigen::VectorXd& state() const { return state_; }
  const PlantParameters& parameters() const { return parameters_; }

 private:
  PlantParameters parameters_;
  Eigen::VectorXd state_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_;
};

}  // namespace continuum_navigation
