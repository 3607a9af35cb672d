#include "continuum_navigation/validation.hpp"

#include <iomanip>
#include <limits>

namespace continuum_navigation {
namespace validation {

std::string formatValue(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::ostringstream os;
  os << std::setprecision(10) << value;
  return os.str();
}

namespace {
std::string formatBound(double bound) {
  if (std::isinf(bound)) return bound > 0 ? "inf" : "-inf";
  return formatValue(bound);
}

[[noreturn]] void fail(const std::string& name, const std::string& value,
                       const std::string& range) {
  throw std::invalid_argument("parameter '" + name + "' = " + value +
                              " is out of range: expected " + range);
}
}  // namespace

void requireInRange(const std::string& name, double value, double min, double max) {
  if (!(value >= min && value <= max) || std::isnan(value)) {
    fail(name, formatValue(value), "[" + formatBound(min) + ", " + formatBound(max) + "]");
  }
}

void requirePositive(const std::string& name, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) fail(name, formatValue(value), "(0, inf)");
}

void requireNonNegative(const std::string& name, double value) {
  if (!(value >= 0.0) || !std::isfinite(value)) fail(name, formatValue(value), "[0, inf)");
}

void requireIntInRange(const std::string& name, long value, long min, long max) {
  if (value < min || value > max) {
    fail(name, std::to_string(value), "[" + std::to_string(min) + ", " + std::to_string(max) + "]");
  }
}

void requireSize(const std::string& name, Eigen::Index size, Eigen::Index expected) {
  if (size != expected) {
    throw std::invalid_argument("'" + name + "' has " + std::to_string(size) +
                                " entries, expected " + std::to_string(expected));
  }
}

}  // namespace validation
}  // namespace continuum_navigation
