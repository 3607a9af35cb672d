#include "continuum_navigation/potential_field.hpp"

#include "continuum_navigation/parameter_table.hpp"
#include "continuum_navigation/validation.hpp"

#include <yaml-cpp/yaml.h>
#include <Eigen/Cholesky>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace continuum_navigation {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

const std::pair<AvoidanceParameters::Combination, const char*> kCombinations[] = {
    {AvoidanceParameters::Combination::PaperSum, "paper_sum"},
    {AvoidanceParameters::Combination::Priority, "priority"},
    {AvoidanceParameters::Combination::Qp, "qp"},
};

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
  combinationName(combination);  // throws on a value outside the enum
}

std::string AvoidanceParameters::combinationName(Combination combination) {
  for (const auto& c : kCombinations) {
    if (c.first == combination) return c.second;
  }
  throw std::invalid_argument(
      "parameter 'avoidance.combination' = " + std::to_string(static_cast<int>(combination)) +
      " is not a known combination");
}

AvoidanceParameters::Combination AvoidanceParameters::parseCombination(const std::string& name) {
  std::string known;
  for (const auto& c : kCombinations) {
    if (name == c.second) return c.first;
    known += std::string(known.empty() ? "" : ", ") + c.second;
  }
  throw std::invalid_argument("parameter 'avoidance.combination' = '" + name +
                              "' is not valid: expected one of " + known);
}

void AvoidanceParameters::visitFields(FieldVisitor& visitor) {
  visitor.field("c", &c);
  visitor.field("eta", &eta);
  visitor.field("rho0", &rho0);
  visitor.field("omega", &omega);
  visitor.field("body_radius", &body_radius);
  visitor.field("min_distance", &min_distance);
  visitor.field("damping", &damping);
  visitor.field("tendon_min", &tendon_min);
  visitor.field("tendon_max", &tendon_max);
  visitor.field("tendon_velocity_max", &tendon_velocity_max);
  visitor.field("dt", &dt);
  visitor.field("centering_gain", &centering_gain);
  visitor.field("approach_gain", &approach_gain);
  visitor.field("prediction_horizon", &prediction_horizon);
  visitor.field("unwind_delay", &unwind_delay);
  visitor.field("repulsion_weight", &repulsion_weight);
  visitor.field("lateral_escape", &lateral_escape);
  visitor.field("escape_horizon", &escape_horizon);
  visitor.choice(
      "combination", [this] { return combinationName(combination); },
      [this](const std::string& name) { combination = parseCombination(name); });
}

AvoidanceParameters AvoidanceParameters::fromYamlFile(const std::string& path) {
  AvoidanceParameters p;
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("cannot read avoidance parameters from '" + path +
                                "': " + e.what());
  }
  const YAML::Node group = root["avoidance"];
  if (!group) return p;
  if (!group.IsMap()) throw std::invalid_argument("'avoidance' in '" + path + "' is not a map");
  ParameterTable table;
  table.bindFields(&p);
  for (const auto& item : group) {
    const std::string key = item.first.as<std::string>();
    if (!item.second.IsScalar()) {
      throw std::invalid_argument("parameter 'avoidance." + key + "' in '" + path +
                                  "' must be a scalar");
    }
    table.set(std::string(kGroup) + "." + key, item.second.as<std::string>());
  }
  p.validate();
  return p;
}

namespace potential_field {

Eigen::Vector3d attractiveVelocity(const Eigen::Vector3d& p, const Eigen::Vector3d& p_d, double c,
                                   double w) {
  return -w * c * (p - p_d);
}

double repulsiveMagnitude(double rho, double eta, double rho0, double min_distance) {
  if (rho >= rho0) return 0.0;
  const double r = std::max(rho, min_distance);  // overlap (rho <= 0) -> strongest push
  return eta * (1.0 / r - 1.0 / rho0) / (r * r);
}

Eigen::Vector3d repulsiveVelocity(double rho, const Eigen::Vector3d& gradient, double eta,
                                  double rho0, double min_distance, double w) {
  return w * repulsiveMagnitude(rho, eta, rho0, min_distance) * gradient;
}

double gate(double epsilon, double omega) { return epsilon < omega ? 1.0 : 0.0; }

Eigen::MatrixXd dampedPseudoInverse(const Eigen::Matrix3Xd& jacobian, double damping) {
  const Eigen::Matrix3d a =
      jacobian * jacobian.transpose() + damping * damping * Eigen::Matrix3d::Identity();
  return jacobian.transpose() * a.ldlt().solve(Eigen::Matrix3d::Identity());
}

Eigen::VectorXd dampedInverseTimes(const Eigen::Matrix3Xd& jacobian, const Eigen::Vector3d& v,
                                   double damping) {
  const Eigen::Matrix3d a =
      jacobian * jacobian.transpose() + damping * damping * Eigen::Matrix3d::Identity();
  return jacobian.transpose() * a.ldlt().solve(v);
}

Eigen::VectorXd limitCommand(const Eigen::VectorXd& q, const Eigen::VectorXd& u,
                             const AvoidanceParameters& parameters, LimitReport* report) {
  validation::requireSize("tendon velocity command", u.size(), q.size());
  LimitReport r;
  const double peak = u.cwiseAbs().maxCoeff();
  if (peak > parameters.tendon_velocity_max)
    r.velocity_scale = parameters.tendon_velocity_max / peak;
  // The clamp only removes the rounding of the scaling (one ulp), it never changes the direction.
  Eigen::VectorXd limited = (r.velocity_scale * u)
                                .cwiseMin(parameters.tendon_velocity_max)
                                .cwiseMax(-parameters.tendon_velocity_max);
  const double dt = parameters.dt;
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    double& v = limited[j];
    const double lo = parameters.tendon_min;
    const double hi = parameters.tendon_max;
    if (v > 0.0 && q[j] + dt * v > hi) {
      v = std::max(0.0, (hi - q[j]) / dt);
      // Rounding may leave q + dt v one ulp above the limit.
      while (v > 0.0 && q[j] + dt * v > hi) v = std::nextafter(v, 0.0);
      ++r.length_limited;
    } else if (v < 0.0 && q[j] + dt * v < lo) {
      v = std::min(0.0, (lo - q[j]) / dt);
      while (v < 0.0 && q[j] + dt * v < lo) v = std::nextafter(v, 0.0);
      ++r.length_limited;
    }
  }
  if (report) *report = r;
  return limited;
}

}  // namespace potential_field
}  // namespace continuum_navigation
