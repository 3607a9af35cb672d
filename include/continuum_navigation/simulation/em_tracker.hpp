/**
 * @file em_tracker.hpp
 * @brief Simulated 3-DOF electromagnetic tracker: one sensor at the tip of every segment
 *        (Eq. 7) with zero-mean Gaussian noise (Sec. IV), optional dropout and optional outliers
 *        (a reading displaced far from the tip but flagged valid, as an EM tracker gives near
 *        metal).
 */
#pragma once

#include "continuum_navigation/parameter_fields.hpp"

#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/tracker_frame.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <vector>

namespace continuum_navigation {

struct TrackerParameters {
  double noise_stddev = 5e-3;        ///< sigma per axis [m] (Sec. IV: 5e-3), >= 0
  double dropout_probability = 0.0;  ///< chance that one sensor gives no reading in a frame [-]
  /// Chance that one sensor's reading in a frame is an outlier [-], in [0, 1]: displaced by
  /// outlier_magnitude in a uniformly random direction, still flagged valid.
  double outlier_probability = 0.0;
  double outlier_magnitude = 0.075;  ///< displacement of an outlier [m], in [0, 10]
  std::uint64_t seed = 0;            ///< random generator seed

  /// @throws std::invalid_argument naming the parameter, its value and the allowed range.
  void validate() const;
  /// Calls the visitor with every field by name (`tracker.<field>` in YAML and `--set`,
  /// `~tracker/<field>` on the ROS parameter server).
  void visitFields(FieldVisitor& visitor);
  static constexpr const char* kGroup = "tracker";
};

class EmTracker {
 public:
  EmTracker(const Kinematics& kinematics, const TrackerParameters& parameters);

  /// Outlier readings given since construction [-].
  std::uint64_t outliers() const { return outliers_; }
  /// Per sensor, whether its reading in the last frame was an outlier (for metrics only: a real
  /// tracker does not say).
  const std::vector<bool>& lastOutliers() const { return last_outliers_; }

  /// Measures the tips of the manipulator at the true state (3 N deviations) [m].
  TrackerFrame measure(const Eigen::VectorXd& true_state);

  /// Measures the tips of a chain already evaluated at the true state (all N segments), so that
  /// a caller that needs the chain anyway does not evaluate the kinematics twice.
  /// @throws std::invalid_argument if the chain does not hold all N segments.
  TrackerFrame measure(const ChainState& true_chain);
  /// As measure(), of sensors at given positions (3N [m], e.g. a Cosserat rod's): the same
  /// noise, dropout and outlier draws.
  TrackerFrame measureAt(const Eigen::VectorXd& sensor_positions);

  const TrackerParameters& parameters() const { return parameters_; }

 private:
  const Kinematics* kinematics_;
  TrackerParameters parameters_;
  ChainState chain_;
  std::mt19937_64 rng_;
  std::mt19937_64 outlier_rng_;  // its own stream: the noise does not depend on the outliers
  std::normal_distribution<double> noise_;
  std::normal_distribution<double> outlier_direction_;  // an isotropic direction, normalised
  std::uniform_real_distribution<double> uniform_;
  std::uint64_t outliers_ = 0;
  std::vector<bool> last_outliers_;
};

}  // namespace continuum_navigation
