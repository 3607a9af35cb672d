/**
 * @file parameter_table.hpp
 * @brief Binds parameter struct fields to their names "group.field", so that YAML files and
 *        command-line "key=value" overrides set them by name (ROS-free).
 */
#pragma once

#include "continuum_navigation/parameter_fields.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace continuum_navigation {

class ParameterTable {
 public:
  /// Binds a field; the pointer must outlive the table. @throws std::logic_error if already bound.
  void bind(const std::string& key, double* value);
  void bind(const std::string& key, int* value);
  void bind(const std::string& key, std::uint64_t* value);
  void bind(const std::string& key, bool* value);
  void bind(const std::string& key, std::string* value);
  /// Any other type: set parses the text (throwing std::invalid_argument), get prints it.
  void bind(const std::string& key, std::function<void(const std::string&)> set,
            std::function<std::string()> get);

  /**
   * @brief Binds every field a parameter struct visits (S::visitFields) as "<S::kGroup>.<field>";
   *        choices parse their names. The struct must outlive the table.
   * @param skip fields (without the group) that are not bound.
   */
  template <typename S>
  void bindFields(S* parameters, const std::set<std::string>& skip = {}) {
    bindFields(
        S::kGroup, [parameters](FieldVisitor& v) { parameters->visitFields(v); }, skip);
  }
  void bindFields(const std::string& group, const std::function<void(FieldVisitor&)>& visit,
                  const std::set<std::string>& skip = {});

  bool has(const std::string& key) const { return entries_.count(key) != 0; }
  /// True once set() (or loadYaml()) has assigned the key.
  bool isSet(const std::string& key) const { return assigned_.count(key) != 0; }
  std::vector<std::string> keys() const;

  /**
   * @brief Parses text into the bound field.
   * @throws std::invalid_argument "unknown parameter 'key'" or "parameter 'key' = 'text' is not a
   *         <type>".
   */
  void set(const std::string& key, const std::string& text);
  /// Current value as text. @throws std::invalid_argument for an unknown key.
  std::string get(const std::string& key) const;

  /**
   * @brief Sets every "group: {field: value}" of a YAML file.
   * @param ignored keys that are skipped silently (e.g. parameters of other scenarios).
   * @throws std::invalid_argument if the file cannot be read or parsed, or on an unknown key.
   */
  void loadYaml(const std::string& path, const std::set<std::string>& ignored = {});
  /// As loadYaml(), reading only the fields of one group ("group: {field: value}"); the file's
  /// other groups are not looked at.
  void loadYamlGroup(const std::string& path, const std::string& group);

  /**
   * @brief Gives every bound key of a shared quantity (control period, tendon and velocity
   *        limits, body radius; shared_quantities.hpp) the value of its set keys, so that a
   *        change of `manipulator.dt` or of `plant.dt` reaches the plant, estimator and
   *        controller alike. Call after loading and before using the values.
   * @throws std::invalid_argument if two set keys of one quantity differ, naming both.
   */
  void resolveSharedQuantities();

 private:
  struct Entry {
    std::function<void(const std::string&)> set;
    std::function<std::string()> get;
    double* number = nullptr;  // the bound field, for a double
  };
  void add(const std::string& key, Entry entry);
  void loadGroups(const std::string& path, const std::set<std::string>& ignored,
                  const std::string* only_group);

  std::map<std::string, Entry> entries_;
  std::set<std::string> assigned_;
};

/**
 * @brief A parameter struct S (with visitFields, validate and kGroup) read from the `<kGroup>:`
 *        group of a YAML file, e.g.
 *        readParameterFile<AvoidanceParameters>("config/avoidance.yaml").
 *        Missing fields keep their defaults; the file's other groups are not looked at.
 * @throws std::invalid_argument on an unreadable file, an unknown field or a bad value.
 */
template <typename S>
S readParameterFile(const std::string& path) {
  S parameters;
  ParameterTable table;
  table.bindFields(&parameters);
  table.loadYamlGroup(path, S::kGroup);
  parameters.validate();
  return parameters;
}

}  // namespace continuum_navigation
