#include "continuum_navigation/simulation/plant.hpp"

#include "continuum_navigation/validation.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace continuum_navigation {

void PlantParameters::visitFields(FieldVisitor& visitor) {
  visitor.field("dt", &dt);
  visitor.field("tendon_min", &tendon_min);
  visitor.field("tendon_max", &tendon_max);
  visitor.field("process_noise", &process_noise);
  visitor.choice(
      "model", [this] { return modelName(model); },
      [this](const std::string& name) { model = parseModel(name); });
}

std::string PlantParameters::modelName(Model model) {
  return model == Model::kCosserat ? "cosserat" : "constant_curvature";
}

PlantParameters::Model PlantParameters::parseModel(const std::string& name) {
  if (name == "constant_curvature") return Model::kConstantCurvature;
  if (name == "cosserat") return Model::kCosserat;
  throw std::invalid_argument("parameter 'plant.model' = '" + name +
                              "' is not valid: expected one of constant_curvature, cosserat");
}

void PlantParameters::validate(double segment_length) const {
  using namespace validation;
  requireInRange("plant.dt", dt, 1e-6, 1.0);
  requireInRange("plant.tendon_min", tendon_min, -segment_length * (1.0 - 1e-9), 0.0);
  requireInRange("plant.tendon_max", tendon_max, std::nextafter(tendon_min, 1.0), segment_length);
  requireNonNegative("plant.process_noise", process_noise);
}

Plant::Plant(const PlantParameters& parameters, double segment_length,
             const Eigen::VectorXd& initial_state, std::uint64_t seed)
    : parameters_(parameters), rng_(seed) {
  parameters_.validate(segment_length);
  reset(initial_state);
}

void Plant::reset(const Eigen::VectorXd& state) {
  if (state.size() == 0 || state.size() % 3 != 0) {
    throw std::invalid_argument("plant state has " + std::to_string(state.size()) +
                                " entries, expected a positive multiple of 3");
  }
  validation::requireFinite("plant state", state);
  for (Eigen::Index i = 0; i < state.size(); ++i) {
    validation::requireInRange("plant state[" + std::to_string(i) + "]", state[i],
                               parameters_.tendon_min, parameters_.tendon_max);
  }
  state_ = state;
}

bool Plant::step(const Eigen::VectorXd& u) {
  validation::requireSize("tendon velocity command", u.size(), state_.size());
  validation::requireFinite("tendon velocity command", u);
  Eigen::VectorXd next = state_ + parameters_.dt * u;
  if (parameters_.process_noise > 0.0) {
    const double stddev = std::sqrt(parameters_.process_noise);
    for (Eigen::Index i = 0; i < next.size(); ++i) next[i] += stddev * normal_(rng_);
  }
  state_ = next.cwiseMax(parameters_.tendon_min).cwiseMin(parameters_.tendon_max);
  return (state_ - next).cwiseAbs().maxCoeff() > 0.0;
}

}  // namespace continuum_navigation
