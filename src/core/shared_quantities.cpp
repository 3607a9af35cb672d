#include "continuum_navigation/shared_quantities.hpp"

#include "continuum_navigation/validation.hpp"

#include <algorithm>
#include <stdexcept>

namespace continuum_navigation {

std::vector<std::string> SharedQuantity::keys() const {
  std::vector<std::string> all{home};
  all.insert(all.end(), copies.begin(), copies.end());
  return all;
}

const std::vector<SharedQuantity>& sharedQuantities() {
  static const std::vector<SharedQuantity> quantities{
      {"the control period [s]", "manipulator.dt", {"plant.dt", "estimator.dt", "avoidance.dt"}},
      {"the lower tendon limit [m]",
       "manipulator.tendon_min",
       {"plant.tendon_min", "avoidance.tendon_min"}},
      {"the upper tendon limit [m]",
       "manipulator.tendon_max",
       {"plant.tendon_max", "avoidance.tendon_max"}},
      {"the tendon velocity limit [m/s]",
       "manipulator.tendon_velocity_max",
       {"avoidance.tendon_velocity_max"}},
      {"the body radius [m]", "manipulator.body_radius", {"avoidance.body_radius"}},
  };
  return quantities;
}

namespace {
std::string keyName(const KeyNamer& name, const std::string& key) {
  return name ? name(key) : "'" + key + "'";
}
}  // namespace

std::map<std::string, double> resolveSharedQuantities(
    const std::map<std::string, double>& set_values, const KeyNamer& name) {
  std::map<std::string, double> resolved;
  for (const SharedQuantity& quantity : sharedQuantities()) {
    const std::string* first = nullptr;
    double value = 0.0;
    for (const std::string& key : quantity.keys()) {
      const auto it = set_values.find(key);
      if (it == set_values.end()) continue;
      if (first == nullptr) {
        first = &key;
        value = it->second;
      } else if (it->second != value) {
        throw std::invalid_argument(
            "parameters " + keyName(name, *first) + " = " + validation::formatValue(value) +
            " and " + keyName(name, key) + " = " + validation::formatValue(it->second) +
            " set " + quantity.description + " to different values: set " +
            keyName(name, quantity.home) + " only");
      }
    }
    if (first == nullptr) continue;
    for (const std::string& key : quantity.keys()) resolved[key] = value;
  }
  return resolved;
}

void requireSharedQuantitiesAgree(const std::vector<std::map<std::string, double>>& fields) {
  std::map<std::string, double> all;
  for (const auto& f : fields) all.insert(f.begin(), f.end());
  resolveSharedQuantities(all);
}

namespace detail {
void SharedFieldVisitor::field(const char* name, double* value) {
  const std::string key = group_ + "." + name;
  for (const SharedQuantity& quantity : sharedQuantities()) {
    const std::vector<std::string> keys = quantity.keys();
    if (std::find(keys.begin(), keys.end(), key) != keys.end()) on_(key, value);
  }
}
}  // namespace detail

}  // namespace continuum_navigation
