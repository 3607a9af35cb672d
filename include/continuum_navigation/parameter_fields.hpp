/**
 * @file parameter_fields.hpp
 * @brief The fields of a parameter struct by name, listed once in the struct's module
 *        (`visitFields`) and read by every front end: YAML files and `--set` overrides through
 *        ParameterTable::bindFields, the ROS parameter server through the ROS glue (ROS-free).
 */
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>

namespace continuum_navigation {

/// Receives the fields of a parameter struct one by one (see e.g. ManipulatorParameters).
class FieldVisitor {
 public:
  virtual ~FieldVisitor() = default;
  virtual void field(const char* name, double* value) = 0;
  virtual void field(const char* name, int* value) = 0;
  virtual void field(const char* name, std::uint64_t* value) = 0;
  /**
   * @brief A field written as one of a set of names (an enum).
   * @param get the current value's name.
   * @param set sets the field from a name; throws std::invalid_argument on an unknown one,
   *        naming the parameter and the accepted names.
   */
  virtual void choice(const char* name, std::function<std::string()> get,
                      std::function<void(const std::string&)> set) = 0;
};

/// Every field a visit sees, by name, as exact text (doubles to 17 digits, choices by name).
std::map<std::string, std::string> fieldTexts(const std::function<void(FieldVisitor&)>& visit);

/**
 * @brief Refuses a change, in a running component, of a field that only start-up sets: a field
 *        in `all` but not in `live` whose text differs between `current` and `requested`.
 * @param group the struct's kGroup, for the message.
 * @throws std::invalid_argument naming `<group>.<field>`, its value and the requested one.
 */
void requireStartupFieldsUnchanged(const std::string& group,
                                   const std::map<std::string, std::string>& current,
                                   const std::map<std::string, std::string>& requested,
                                   const std::map<std::string, std::string>& live);

/// requireStartupFieldsUnchanged for a parameter struct S (visitFields, visitLiveFields, kGroup).
template <typename S>
void requireStartupFieldsUnchanged(S current, S requested) {
  requireStartupFieldsUnchanged(
      S::kGroup, fieldTexts([&current](FieldVisitor& v) { current.visitFields(v); }),
      fieldTexts([&requested](FieldVisitor& v) { requested.visitFields(v); }),
      fieldTexts([&current](FieldVisitor& v) { current.visitLiveFields(v); }));
}

}  // namespace continuum_navigation
