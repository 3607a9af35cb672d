#include "continuum_navigation/estimator_parameters.hpp"

#include "continuum_navigation/validation.hpp"

#include <stdexcept>

namespace continuum_navigation {

std::string toString(ActivationCriterion criterion) {
  switch (criterion) {
    case ActivationCriterion::kSingleSample:
      return "single_sample";
    case ActivationCriterion::kFilteredResidual:
      return "filtered_residual";
    case ActivationCriterion::kNormalisedInnovation:
      return "normalised_innovation";
    case ActivationCriterion::kAllSegments:
      return "all_segments";
  }
  return "unknown";
}

ActivationCriterion activationCriterionFromString(const std::string& name) {
  if (name == "single_sample" || name == "paper") return ActivationCriterion::kSingleSample;
  if (name == "filtered_residual") return ActivationCriterion::kFilteredResidual;
  if (name == "normalised_innovation") return ActivationCriterion::kNormalisedInnovation;
  if (name == "all_segments" || name == "standard") return ActivationCriterion::kAllSegments;
  throw std::invalid_argument("parameter 'estimator.activation' = '" + name +
                              "' is not one of: single_sample (paper), filtered_residual, "
                              "normalised_innovation, all_segments (standard)");
}

void EstimatorParameters::visitLiveFields(FieldVisitor& visitor) {
  visitor.field("process_noise", &process_noise);
  visitor.field("actuation_noise", &actuation_noise);
  visitor.field("measurement_noise", &measurement_noise);
  visitor.field("initial_covariance", &initial_covariance);
  visitor.field("activation_threshold", &activation_threshold);
  visitor.field("activation_tip_stddev", &activation_tip_stddev);
  visitor.field("activation_confidence", &activation_confidence);
  visitor.field("activation_covariance_ratio", &activation_covariance_ratio);
  visitor.field("activation_covariance_settled", &activation_covariance_settled);
  visitor.field("outlier_gate_confidence", &outlier_gate_confidence);
  visitor.field("outlier_reacquire_readings", &outlier_reacquire_readings);
  visitor.field("update_iterations", &update_iterations);
  visitor.field("iteration_tolerance", &iteration_tolerance);
}

void EstimatorParameters::visitFields(FieldVisitor& visitor) {
  visitLiveFields(visitor);
  // What shapes the filter's state and its stages: fixed once it runs.
  visitor.field("init_state", &init_state);
  visitor.choice(
      "activation", [this] { return toString(activation); },
      [this](const std::string& name) { activation = activationCriterionFromString(name); });
  visitor.field("activation_window", &activation_window);
  visitor.field("state_bound_fraction", &state_bound_fraction);
  visitor.field("dt", &dt);
  visitor.field("process_noise_modes", &process_noise_modes);
  visitor.field("process_noise_mode_ratio", &process_noise_mode_ratio);
  visitor.field("process_noise_mode_switch", &process_noise_mode_switch);
  visitor.field("process_noise_mode_nominal_switch", &process_noise_mode_nominal_switch);
  visitor.field("sensor_offset_x", &sensor_offset_x);
  visitor.field("sensor_offset_y", &sensor_offset_y);
  visitor.field("sensor_offset_z", &sensor_offset_z);
}

void EstimatorParameters::validate() const {
  using namespace validation;
  requireInRange("estimator.process_noise", process_noise, 0.0, 1.0);
  requireInRange("estimator.actuation_noise", actuation_noise, 0.0, 10.0);
  requireInRange("estimator.measurement_noise", measurement_noise, 1e-18, 1.0);
  requireInRange("estimator.initial_covariance", initial_covariance, 1e-18, 1.0);
  requireInRange("estimator.init_state", init_state, -1.0, 1.0);
  requireInRange("estimator.activation_threshold", activation_threshold, 1e-9, 10.0);
  requireIntInRange("estimator.activation_window", activation_window, 1, 100000);
  requireInRange("estimator.activation_tip_stddev", activation_tip_stddev, 1e-9, 10.0);
  requireInRange("estimator.activation_confidence", activation_confidence, 0.5, 0.9999);
  requireInRange("estimator.activation_covariance_ratio", activation_covariance_ratio, 1e-9, 10.0);
  requireInRange("estimator.activation_covariance_settled", activation_covariance_settled, 0.0,
                 1.0);
  if (outlier_gate_confidence != 0.0 &&
      !(outlier_gate_confidence >= 0.9 && outlier_gate_confidence <= 0.999999)) {
    throw std::invalid_argument("parameter 'estimator.outlier_gate_confidence' = " +
                                formatValue(outlier_gate_confidence) +
                                " is out of range: expected 0 (no gate) or [0.9, 0.999999]");
  }
  requireIntInRange("estimator.outlier_reacquire_readings", outlier_reacquire_readings, 1, 100000);
  requireInRange("estimator.state_bound_fraction", state_bound_fraction, 1e-3, 1.0 - 1e-6);
  requireIntInRange("estimator.update_iterations", update_iterations, 1, 100);
  requireInRange("estimator.iteration_tolerance", iteration_tolerance, 0.0, 1.0);
  requireInRange("estimator.dt", dt, 1e-6, 1.0);
  requireIntInRange("estimator.process_noise_modes", process_noise_modes, 1, 8);
  requireInRange("estimator.process_noise_mode_ratio", process_noise_mode_ratio, 1e-6, 0.9);
  requireInRange("estimator.process_noise_mode_switch", process_noise_mode_switch, 1e-6, 0.5);
  if (process_noise_mode_nominal_switch != 0.0) {
    requireInRange("estimator.process_noise_mode_nominal_switch",
                   process_noise_mode_nominal_switch, 1e-6, 0.5);
  }
  requireInRange("estimator.sensor_offset_x", sensor_offset_x, -0.1, 0.1);
  requireInRange("estimator.sensor_offset_y", sensor_offset_y, -0.1, 0.1);
  requireInRange("estimator.sensor_offset_z", sensor_offset_z, -0.1, 0.1);
}

void EstimatorParameters::validate(double segment_length) const {
  validate();
  const double bound = state_bound_fraction * segment_length;
  validation::requireInRange("estimator.init_state", init_state, -bound, bound);
}

}  // namespace continuum_navigation
