/**
 * @file shared_quantities.hpp
 * @brief The physical quantities that several parameter groups carry (control period, tendon
 *        length and velocity limits, body radius). Their home is the `manipulator` group
 *        (ManipulatorParameters); the plant, estimator and avoidance groups keep copies so that
 *        each class can be used on its own, and every front end (YAML and `--set` in the
 *        evaluator, the ROS parameter server) makes the copies follow the home here.
 *
 * Rule: the explicitly set keys of one quantity (home or copies) must agree; their value then
 * goes to every copy. Two set keys with different values are refused, naming both.
 */
#pragma once

#include "continuum_navigation/parameter_fields.hpp"

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace continuum_navigation {

/// One quantity and the keys (`group.field`) that carry it.
struct SharedQuantity {
  std::string description;          ///< e.g. "the control period [s]", for messages
  std::string home;                 ///< key in the manipulator group, e.g. `manipulator.dt`
  std::vector<std::string> copies;  ///< keys of the copies, e.g. `plant.dt`, `avoidance.dt`
  /// Home first, then the copies.
  std::vector<std::string> keys() const;
};

/// Every shared quantity (dt, tendon_min, tendon_max, tendon_velocity_max, body_radius).
const std::vector<SharedQuantity>& sharedQuantities();

/// Names a key in messages: identity for `group.field`, `~group/field` resolved for ROS.
using KeyNamer = std::function<std::string(const std::string& key)>;

/**
 * @brief The value of every key of each shared quantity that has an explicitly set key.
 * @param set_values the keys set explicitly (YAML, `--set`, parameter server) with their values;
 *        keys that are no shared quantity are ignored.
 * @param name how keys are written in the error message.
 * @return key -> value for the home and every copy of each quantity with a set key.
 * @throws std::invalid_argument if two set keys of one quantity differ, naming both and the home.
 */
std::map<std::string, double> resolveSharedQuantities(
    const std::map<std::string, double>& set_values, const KeyNamer& name = {});

/**
 * @brief The shared-quantity fields of one parameter struct S (S::visitFields, S::kGroup), as
 *        `group.field` -> value (its home or copy of each quantity it carries).
 */
template <typename S>
std::map<std::string, double> sharedFields(S parameters);

/// Sets every field of S whose `group.field` key is in values (e.g. resolveSharedQuantities()).
template <typename S>
void applySharedQuantities(const std::map<std::string, double>& values, S* parameters);

/**
 * @brief Throws std::invalid_argument naming both keys if the structs disagree on a shared
 *        quantity (for configurations built in code rather than through a front end).
 */
void requireSharedQuantitiesAgree(const std::vector<std::map<std::string, double>>& fields);

namespace detail {
/// Calls `on(key, value)` for every double field of a struct that is a shared quantity.
class SharedFieldVisitor : public FieldVisitor {
 public:
  SharedFieldVisitor(std::string group, std::function<void(const std::string&, double*)> on)
      : group_(std::move(group)), on_(std::move(on)) {}
  void field(const char* name, double* value) override;
  void field(const char*, int*) override {}
  void field(const char*, std::uint64_t*) override {}
  void choice(const char*, std::function<std::string()>,
              std::function<void(const std::string&)>) override {}

 private:
  std::string group_;
  std::function<void(const std::string&, double*)> on_;
};
}  // namespace detail

template <typename S>
std::map<std::string, double> sharedFields(S parameters) {
  std::map<std::string, double> fields;
  detail::SharedFieldVisitor visitor(S::kGroup,
                                     [&](const std::string& key, double* v) { fields[key] = *v; });
  parameters.visitFields(visitor);
  return fields;
}

template <typename S>
void applySharedQuantities(const std::map<std::string, double>& values, S* parameters) {
  detail::SharedFieldVisitor visitor(S::kGroup, [&](const std::string& key, double* v) {
    const auto it = values.find(key);
    if (it != values.end()) *v = it->second;
  });
  parameters->visitFields(visitor);
}

}  // namespace continuum_navigation
