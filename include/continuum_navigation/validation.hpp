/**
 * @file validation.hpp
 * @brief Reusable checks that turn a bad parameter or input into one clear exception.
 *
 * Every message names the parameter, the offending value and the allowed range, so that a node
 * can print it verbatim as its one fatal error.
 */
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace continuum_navigation {
namespace validation {

/// Formats a double without trailing noise, for error messages.
std::string formatValue(double value);

/**
 * @brief Throws std::invalid_argument unless min <= value <= max (bounds may be +-infinity).
 * @param name parameter name as the user writes it, e.g. "manipulator.segment_length".
 */
void requireInRange(const std::string& name, double value, double min, double max);

/// Throws std::invalid_argument unless value > 0 and finite.
void requirePositive(const std::string& name, double value);

/// Throws std::invalid_argument unless value >= 0 and finite.
void requireNonNegative(const std::string& name, double value);

/// Throws std::invalid_argument unless min <= value <= max.
void requireIntInRange(const std::string& name, long value, long min, long max);

/// Throws std::invalid_argument unless the vector has the expected number of entries.
void requireSize(const std::string& name, Eigen::Index size, Eigen::Index expected);

/// Throws std::invalid_argument if any entry is NaN or infinite, naming the first such index.
template <typename Derived>
void requireFinite(const std::string& name, const Eigen::MatrixBase<Derived>& values) {
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    const double v = values.derived().coeff(i);
    if (!std::isfinite(v)) {
      std::ostringstream os;
      os << name << "[" << i << "] = " << formatValue(v) << " is not finite";
      throw std::invalid_argument(os.str());
    }
  }
}

}  // namespace validation
}  // namespace continuum_navigation
