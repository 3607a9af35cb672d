/**
 * @file parameter_fields.hpp
 * @brief The fields of a parameter struct by name, listed once in the struct's module
 *        (`visitFields`) and read by every front end: YAML files and `--set` overrides through
 *        ParameterTable::bindFields, the ROS parameter server through the ROS glue (ROS-free).
 */
#pragma once

#include <cstdint>
#include <functional>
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

}  // namespace continuum_navigation
