#include "continuum_navigation/avoidance_parameters.hpp"

#include "continuum_navigation/validation.hpp"

#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace continuum_navigation {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

const std::pair<AvoidanceParameters::Combination, const char*> kCombinations[] = {
    {AvoidanceParameters::Combination::PaperSum, "paper_sum"},
    {AvoidanceParameters::Combination::Priority, "priority"},
    {AvoidanceParameters::Combination::Qp, "qp"},
};

const std::pair<AvoidanceParameters::TendonLimits, const char*> kTendonLimits[] = {
    {AvoidanceParameters::TendonLimits::Estimate, "estimate"},
    {AvoidanceParameters::TendonLimits::Actuators, "actuators"},
};

const std::pair<AvoidanceParameters::CommonMode, const char*> kCommonModes[] = {
    {AvoidanceParameters::CommonMode::Free, "free"},
    {AvoidanceParameters::CommonMode::Held, "held"},
};

const std::pair<AvoidanceParameters::BodySpeedScope, const char*> kBodySpeedScopes[] = {
    {AvoidanceParameters::BodySpeedScope::Escape, "escape"},
    {AvoidanceParameters::BodySpeedScope::All, "all"},
};

/// The name of `value` in a choice's table; `field` names the parameter in the error.
template <typename Choice, std::size_t N>
std::string choiceName(const std::pair<Choice, const char*> (&table)[N], Choice value,
                       const char* field) {
  for (const auto& c : table) {
    if (c.first == value) return c.second;
  }
  throw std::invalid_argument(std::string("parameter 'avoidance.") + field + "' = " +
                              std::to_string(static_cast<int>(value)) + " is not a known choice");
}

/// The value named `name` in a choice's table; the error lists the names.
template <typename Choice, std::size_t N>
Choice parseChoice(const std::pair<Choice, const char*> (&table)[N], const std::string& name,
                   const char* field) {
  std::string known;
  for (const auto& c : table) {
    if (name == c.second) return c.first;
    known += std::string(known.empty() ? "" : ", ") + c.second;
  }
  throw std::invalid_argument(std::string("parameter 'avoidance.") + field + "' = '" + name +
                              "' is not valid: expected one of " + known);
}

}  // namespace

void AvoidanceParameters::validate() const {
  using namespace validation;
  requireInRange("avoidance.c", c, 0.0, 1e3);
  requireInRange("avoidance.eta", eta, 0.0, 1.0);
  requireInRange("avoidance.rho0", rho0, 1e-6, 10.0);
  requireInRange("avoidance.omega", omega, 1e-9, kInf);
  requireInRange("avoidance.body_radius", body_radius, 1e-6, 1.0);
  requireInRange("avoidance.min_distance", min_distance, 1e-9, rho0 * (1.0 - 1e-9));
  requireInRange("avoidance.damping", damping, 1e-9, 10.0);
  requireInRange("avoidance.tendon_min", tendon_min, -10.0, 0.0);
  requireInRange("avoidance.tendon_max", tendon_max, std::nextafter(tendon_min, kInf), 10.0);
  requireInRange("avoidance.tendon_velocity_max", tendon_velocity_max, 1e-9, 10.0);
  requireInRange("avoidance.dt", dt, 1e-6, 1.0);
  requireInRange("avoidance.centering_gain", centering_gain, 0.0, 1e3);
  requireInRange("avoidance.approach_gain", approach_gain, 0.0, 1e3);
  requireInRange("avoidance.prediction_horizon", prediction_horizon, 0.0, 60.0);
  requireInRange("avoidance.unwind_delay", unwind_delay, 0.0, 3600.0);
  requireInRange("avoidance.repulsion_weight", repulsion_weight, 1e-6, 1e9);
  requireInRange("avoidance.lateral_escape", lateral_escape, 0.0, 1.0);
  requireInRange("avoidance.escape_horizon", escape_horizon, 0.0, 60.0);
  requireInRange("avoidance.uncertainty_margin", uncertainty_margin, 0.0, 10.0);
  requireInRange("avoidance.model_error_margin", model_error_margin, 0.0, 1.0);
  requireInRange("avoidance.command_smoothing", command_smoothing, 0.0, 100.0);
  requireInRange("avoidance.body_speed_max", body_speed_max, 0.0, 100.0);
  requireInRange("avoidance.pretension", pretension, tendon_min, 0.0);
  requireInRange("avoidance.pretension_gain", pretension_gain, 1e-9, 1e3);
  combinationName(combination);  // throws on a value outside the enum
  tendonLimitsName(tendon_limits);
  commonModeName(common_mode);
  bodySpeedScopeName(body_speed_scope);
}

std::string AvoidanceParameters::bodySpeedScopeName(BodySpeedScope scope) {
  return choiceName(kBodySpeedScopes, scope, "body_speed_scope");
}

AvoidanceParameters::BodySpeedScope AvoidanceParameters::parseBodySpeedScope(
    const std::string& name) {
  return parseChoice(kBodySpeedScopes, name, "body_speed_scope");
}

std::string AvoidanceParameters::commonModeName(CommonMode mode) {
  return choiceName(kCommonModes, mode, "common_mode");
}

AvoidanceParameters::CommonMode AvoidanceParameters::parseCommonMode(const std::string& name) {
  return parseChoice(kCommonModes, name, "common_mode");
}

std::string AvoidanceParameters::tendonLimitsName(TendonLimits limits) {
  return choiceName(kTendonLimits, limits, "tendon_limits");
}

AvoidanceParameters::TendonLimits AvoidanceParameters::parseTendonLimits(const std::string& name) {
  return parseChoice(kTendonLimits, name, "tendon_limits");
}

std::string AvoidanceParameters::combinationName(Combination combination) {
  return choiceName(kCombinations, combination, "combination");
}

AvoidanceParameters::Combination AvoidanceParameters::parseCombination(const std::string& name) {
  return parseChoice(kCombinations, name, "combination");
}

void AvoidanceParameters::visitLiveFields(FieldVisitor& visitor) {
  visitor.field("c", &c);
  visitor.field("eta", &eta);
  visitor.field("rho0", &rho0);
  visitor.field("omega", &omega);
  visitor.field("min_distance", &min_distance);
  visitor.field("damping", &damping);
  visitor.field("centering_gain", &centering_gain);
  visitor.field("approach_gain", &approach_gain);
  visitor.field("prediction_horizon", &prediction_horizon);
  visitor.field("unwind_delay", &unwind_delay);
  visitor.field("repulsion_weight", &repulsion_weight);
  visitor.field("lateral_escape", &lateral_escape);
  visitor.field("escape_horizon", &escape_horizon);
  visitor.field("uncertainty_margin", &uncertainty_margin);
  visitor.field("model_error_margin", &model_error_margin);
  visitor.field("command_smoothing", &command_smoothing);
  visitor.field("body_speed_max", &body_speed_max);
  visitor.field("pretension", &pretension);
  visitor.field("pretension_gain", &pretension_gain);
  visitor.choice(
      "combination", [this] { return combinationName(combination); },
      [this](const std::string& name) { combination = parseCombination(name); });
  visitor.choice(
      "body_speed_scope", [this] { return bodySpeedScopeName(body_speed_scope); },
      [this](const std::string& name) { body_speed_scope = parseBodySpeedScope(name); });
}

void AvoidanceParameters::visitFields(FieldVisitor& visitor) {
  visitLiveFields(visitor);
  // The physical quantities the plant and the estimator share (shared_quantities.hpp).
  visitor.field("body_radius", &body_radius);
  visitor.field("tendon_min", &tendon_min);
  visitor.field("tendon_max", &tendon_max);
  visitor.field("tendon_velocity_max", &tendon_velocity_max);
  visitor.field("dt", &dt);
  visitor.choice(
      "tendon_limits", [this] { return tendonLimitsName(tendon_limits); },
      [this](const std::string& name) { tendon_limits = parseTendonLimits(name); });
  // Not live: like the tendon limits it decides whether the controller reads the actuators.
  visitor.choice(
      "common_mode", [this] { return commonModeName(common_mode); },
      [this](const std::string& name) { common_mode = parseCommonMode(name); });
}

}  // namespace continuum_navigation
