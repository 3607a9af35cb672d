#include "continuum_navigation/simulation/em_tracker.hpp"

#include "continuum_navigation/validation.hpp"

#include <limits>

namespace continuum_navigation {

void TrackerParameters::visitFields(FieldVisitor& visitor) {
  visitor.field("noise_stddev", &noise_stddev);
  visitor.field("dropout_probability", &dropout_probability);
  visitor.field("outlier_probability", &outlier_probability);
  visitor.field("outlier_magnitude", &outlier_magnitude);
  visitor.field("seed", &seed);
}

void TrackerParameters::validate() const {
  validation::requireInRange("tracker.noise_stddev", noise_stddev, 0.0, 1.0);
  validation::requireInRange("tracker.dropout_probability", dropout_probability, 0.0, 1.0);
  validation::requireInRange("tracker.outlier_probability", outlier_probability, 0.0, 1.0);
  validation::requireInRange("tracker.outlier_magnitude", outlier_magnitude, 0.0, 10.0);
}

EmTracker::EmTracker(const Kinematics& kinematics, const TrackerParameters& parameters)
    : kinematics_(&kinematics),
      parameters_(parameters),
      chain_(kinematics),
      rng_(parameters.seed),
      outlier_rng_(parameters.seed ^ 0x6F75746C69657273ULL),  // "outliers"
      noise_(0.0, 1.0),
      outlier_direction_(0.0, 1.0),
      uniform_(0.0, 1.0) {
  parameters_.validate();
}

TrackerFrame EmTracker::measure(const Eigen::VectorXd& true_state) {
  validation::requireSize("true tendon state", true_state.size(), kinematics_->stateSize());
  chain_.update(true_state);
  return measure(chain_);
}

TrackerFrame EmTracker::measure(const ChainState& true_chain) {
  validation::requireSize("true tendon state", true_chain.stateSize(), kinematics_->stateSize());
  return measureAt(true_chain.tipPositions());
}

TrackerFrame EmTracker::measureAt(const Eigen::VectorXd& sensor_positions) {
  const int n = kinematics_->numSegments();
  validation::requireSize("sensor positions", sensor_positions.size(), 3 * n);
  TrackerFrame frame;
  frame.positions = sensor_positions;
  frame.valid.assign(n, true);
  last_outliers_.assign(n, false);
  for (int i = 0; i < n; ++i) {
    // Draw noise for every sensor in every frame so that the noise sequence does not depend on
    // which sensors dropped out.
    for (int a = 0; a < 3; ++a)
      frame.positions[3 * i + a] += parameters_.noise_stddev * noise_(rng_);
    if (parameters_.outlier_probability > 0.0 &&
        uniform_(outlier_rng_) < parameters_.outlier_probability) {
      const Eigen::Vector3d direction(outlier_direction_(outlier_rng_),
                                      outlier_direction_(outlier_rng_),
                                      outlier_direction_(outlier_rng_));
      frame.positions.segment<3>(3 * i) += parameters_.outlier_magnitude * direction.normalized();
      ++outliers_;
      last_outliers_[i] = true;
    }
    const double draw = uniform_(rng_);
    if (parameters_.dropout_probability > 0.0 && draw < parameters_.dropout_probability) {
      frame.valid[i] = false;
      frame.positions.segment<3>(3 * i).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  return frame;
}

}  // namespace continuum_navigation
