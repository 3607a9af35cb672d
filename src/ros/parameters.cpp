#include "continuum_navigation/ros/parameters.hpp"

#include "continuum_navigation/shared_quantities.hpp"
#include "continuum_navigation/validation.hpp"

#include <ros/console.h>
#include <ros/param.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <utility>

namespace continuum_navigation {
namespace ros_glue {
namespace {

std::string typeName(const XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return "bool";
    case XmlRpc::XmlRpcValue::TypeInt:
      return "int";
    case XmlRpc::XmlRpcValue::TypeDouble:
      return "double";
    case XmlRpc::XmlRpcValue::TypeString:
      return "string";
    case XmlRpc::XmlRpcValue::TypeArray:
      return "list";
    case XmlRpc::XmlRpcValue::TypeStruct:
      return "dictionary";
    default:
      return "unknown type";
  }
}

}  // namespace

namespace {
/// A value as YAML flow text: for messages (strings in single quotes, doubles to 10 digits) or
/// exact, for the YAML parsers (strings double-quoted and escaped, doubles to 17 digits).
void writeValue(std::ostream& os, const XmlRpc::XmlRpcValue& value, bool exact) {
  XmlRpc::XmlRpcValue v = value;
  const auto text = [exact](const std::string& s) {
    if (!exact) return "'" + s + "'";
    std::string out = "\"";
    for (const char c : s) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    return out + "\"";
  };
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeString:
      os << text(static_cast<std::string>(v));
      break;
    case XmlRpc::XmlRpcValue::TypeBoolean:
      os << (static_cast<bool>(v) ? "true" : "false");
      break;
    case XmlRpc::XmlRpcValue::TypeInt:
      os << static_cast<int>(v);
      break;
    case XmlRpc::XmlRpcValue::TypeDouble:
      if (exact) {
        char buffer[32];
        std::snprintf(buffer, sizeof(buffer), "%.17g", static_cast<double>(v));
        os << buffer;
      } else {
        os << validation::formatValue(static_cast<double>(v));
      }
      break;
    case XmlRpc::XmlRpcValue::TypeArray:
      os << "[";
      for (int i = 0; i < v.size(); ++i) {
        os << (i ? ", " : "");
        writeValue(os, v[i], exact);
      }
      os << "]";
      break;
    case XmlRpc::XmlRpcValue::TypeStruct: {
      os << "{";
      bool first = true;
      for (auto it = v.begin(); it != v.end(); ++it) {
        os << (first ? "" : ", ") << (exact ? text(it->first) : it->first) << ": ";
        writeValue(os, it->second, exact);
        first = false;
      }
      os << "}";
      break;
    }
    default:
      os << (exact ? "null" : "(invalid)");
  }
}
}  // namespace

std::string valueText(const XmlRpc::XmlRpcValue& value) {
  std::ostringstream os;
  writeValue(os, value, false);
  return os.str();
}

std::string yamlText(const XmlRpc::XmlRpcValue& value) {
  std::ostringstream os;
  writeValue(os, value, true);
  return os.str();
}

std::string rosParameterPath(const std::string& key) {
  std::string name = key;
  std::replace(name.begin(), name.end(), '.', '/');
  return name;
}

namespace {

/// Whether a string is a number in full (as roslaunch leaves "3e-7": no '.', so not a float).
bool looksNumeric(const XmlRpc::XmlRpcValue& value) {
  if (value.getType() != XmlRpc::XmlRpcValue::TypeString) return false;
  const std::string text = static_cast<std::string>(XmlRpc::XmlRpcValue(value));
  char* end = nullptr;
  std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size();
}

[[noreturn]] void wrongType(const std::string& resolved, const XmlRpc::XmlRpcValue& v,
                            const std::string& expected) {
  const std::string hint =
      looksNumeric(v) ? " (rosparam and roslaunch read YAML 1.1, where 3e-7 and 2.0e4 are "
                        "strings: write 3.0e-7 and 2.0e+4, a '.' and a signed exponent, or "
                        "type=\"double\" in a <param> tag)"
                      : "";
  throw ParameterError("parameter " + resolved + " = " + valueText(v) + " has type " + typeName(v) +
                       ", expected " + expected + hint);
}

bool isNumber(const XmlRpc::XmlRpcValue& v) {
  return v.getType() == XmlRpc::XmlRpcValue::TypeInt ||
         v.getType() == XmlRpc::XmlRpcValue::TypeDouble;
}

double toDouble(XmlRpc::XmlRpcValue& v) {
  return v.getType() == XmlRpc::XmlRpcValue::TypeInt ? static_cast<double>(static_cast<int>(v))
                                                     : static_cast<double>(v);
}

template <typename T>
void echo(const std::string& resolved, const T& value, bool present) {
  ROS_INFO_STREAM("parameter " << resolved << " = " << value << (present ? "" : " (default)"));
}

std::string listText(const std::vector<double>& values) {
  std::ostringstream os;
  os << "[";
  for (size_t i = 0; i < values.size(); ++i) {
    os << (i ? ", " : "") << validation::formatValue(values[i]);
  }
  os << "]";
  return os.str();
}

}  // namespace

double numberValue(XmlRpc::XmlRpcValue& value, const std::string& name) {
  if (!isNumber(value)) {
    throw ParameterError("parameter " + name + " = " + valueText(value) + " is not a number");
  }
  return toDouble(value);
}

ParameterReader::ParameterReader(const ros::NodeHandle& node_handle) : node_handle_(node_handle) {}

std::string ParameterReader::resolve(const std::string& name) const {
  return node_handle_.resolveName(name);
}

void ParameterReader::declare(const std::string& name) const { asked_.insert(resolve(name)); }

namespace {
/// Levenshtein distance, for the closest known name of a misspelt parameter.
std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1] ? 1 : 0)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// A parameter asked for, or inside one read as a whole (a dictionary read raw).
bool isKnown(const std::set<std::string>& asked, const std::string& name) {
  for (const std::string& known : asked) {
    if (name == known || name.rfind(known + "/", 0) == 0) return true;
  }
  return false;
}
}  // namespace

void ParameterReader::refuseUnknown() const {
  std::vector<std::string> names;
  if (!ros::param::getParamNames(names)) return;  // no master: nothing was read either
  const std::string prefix = node_handle_.getNamespace() + "/";
  std::string unknown;
  for (const std::string& name : names) {
    if (name.rfind(prefix, 0) != 0 || isKnown(asked_, name)) continue;
    std::string closest;
    std::size_t best = std::numeric_limits<std::size_t>::max();
    for (const std::string& known : asked_) {
      const std::size_t d = editDistance(name, known);
      if (d < best) {
        best = d;
        closest = known;
      }
    }
    unknown += (unknown.empty() ? "" : ", ") + name;
    // Only a near miss is worth suggesting.
    if (best <= 3) unknown += " (did you mean " + closest + "?)";
  }
  if (!unknown.empty()) {
    throw ParameterError("unknown parameter(s) " + unknown +
                         ": this node does not read them (docs/ros.md and docs/hardware.md list "
                         "the parameters of each node)");
  }
}

void ParameterReader::get(const std::string& name, double* value) const {
  XmlRpc::XmlRpcValue v;
  asked_.insert(resolve(name));
  const bool present = node_handle_.getParam(name, v);
  if (present) {
    if (!isNumber(v)) wrongType(resolve(name), v, "a number");
    *value = toDouble(v);
  }
  ROS_INFO_STREAM("parameter " << resolve(name) << " = " << validation::formatValue(*value)
                               << (present ? "" : " (default)"));
}

void ParameterReader::get(const std::string& name, int* value) const {
  XmlRpc::XmlRpcValue v;
  asked_.insert(resolve(name));
  const bool present = node_handle_.getParam(name, v);
  if (present) {
    if (v.getType() != XmlRpc::XmlRpcValue::TypeInt) wrongType(resolve(name), v, "an integer");
    *value = static_cast<int>(v);
  }
  echo(resolve(name), *value, present);
}

void ParameterReader::get(const std::string& name, bool* value) const {
  XmlRpc::XmlRpcValue v;
  asked_.insert(resolve(name));
  const bool present = node_handle_.getParam(name, v);
  if (present) {
    if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean) {
      wrongType(resolve(name), v, "true or false");
    }
    *value = static_cast<bool>(v);
  }
  echo(resolve(name), *value ? "true" : "false", present);
}

void ParameterReader::get(const std::string& name, std::string* value) const {
  XmlRpc::XmlRpcValue v;
  asked_.insert(resolve(name));
  const bool present = node_handle_.getParam(name, v);
  if (present) {
    if (v.getType() != XmlRpc::XmlRpcValue::TypeString) wrongType(resolve(name), v, "a string");
    *value = static_cast<std::string>(v);
  }
  echo(resolve(name), "'" + *value + "'", present);
}

void ParameterReader::get(const std::string& name, std::uint64_t* value) const {
  XmlRpc::XmlRpcValue v;
  asked_.insert(resolve(name));
  const bool present = node_handle_.getParam(name, v);
  if (present) {
    if (v.getType() != XmlRpc::XmlRpcValue::TypeInt) {
      wrongType(resolve(name), v, "a non-negative integer");
    }
    const int i = static_cast<int>(v);
    if (i < 0) {
      throw ParameterError("parameter " + resolve(name) + " = " + std::to_string(i) +
                           " is out of range: expected [0, " +
                           std::to_string(std::numeric_limits<int>::max()) + "]");
    }
    *value = static_cast<std::uint64_t>(i);
  }
  echo(resolve(name), *value, present);
}

void ParameterReader::get(const std::string& name, std::vector<double>* value) const {
  XmlRpc::XmlRpcValue v;
  asked_.insert(resolve(name));
  const bool present = node_handle_.getParam(name, v);
  if (present) {
    if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) wrongType(resolve(name), v, "a list");
    std::vector<double> values;
    for (int i = 0; i < v.size(); ++i) {
      if (!isNumber(v[i]))
        wrongType(resolve(name) + "[" + std::to_string(i) + "]", v[i], "a number");
      values.push_back(toDouble(v[i]));
    }
    *value = values;
  }
  echo(resolve(name), listText(*value), present);
}

void ParameterReader::get(const std::string& name, Eigen::Vector3d* value) const {
  std::vector<double> values(value->data(), value->data() + 3);
  get(name, &values);
  if (values.size() != 3) {
    throw ParameterError("parameter " + resolve(name) + " = " + listText(values) + " has " +
                         std::to_string(values.size()) + " entries, expected 3 (x, y, z)");
  }
  *value = Eigen::Vector3d(values[0], values[1], values[2]);
}

bool ParameterReader::getRaw(const std::string& name, XmlRpc::XmlRpcValue* value) const {
  asked_.insert(resolve(name));
  return node_handle_.getParam(name, *value);
}

std::string rosParameterMessage(const ParameterReader& reader, const std::string& core_message) {
  // Core messages name parameters as 'group.field' (validation.hpp), or start with group.field
  // (requireFinite); the user sets ~group/field.
  static const std::regex quoted("'([A-Za-z_][A-Za-z0-9_]*)\\.([A-Za-z0-9_.]+)'");
  static const std::regex leading("^([A-Za-z_][A-Za-z0-9_]*)\\.([A-Za-z0-9_.]+)");
  std::smatch match;
  if (!std::regex_search(core_message, match, quoted) &&
      !std::regex_search(core_message, match, leading)) {
    return core_message;
  }
  const std::string field = rosParameterPath(match[2].str());
  const std::string prefix = match.prefix().str();
  return (prefix.find("parameter") == std::string::npos ? "parameter " : "") + prefix +
         reader.resolve(match[1].str() + "/" + field) + match.suffix().str();
}

std::string listEntryMessage(const ParameterReader& reader, const std::string& list,
                             const std::string& core_message) {
  const std::regex key("'?" + list + "\\[([0-9]+)\\]\\.([a-z_]+)'?");
  std::smatch match;
  if (!std::regex_search(core_message, match, key)) return core_message;
  const std::string prefix = match.prefix().str();
  return (prefix.find("parameter") == std::string::npos ? "parameter " : "") + prefix +
         reader.resolve(list) + "[" + match[1].str() + "]/" + match[2].str() +
         match.suffix().str();
}

void validateParameters(const ParameterReader& reader, const std::function<void()>& validate) {
  try {
    validate();
  } catch (const std::invalid_argument& e) {
    throw ParameterError(rosParameterMessage(reader, e.what()));
  }
}

namespace {
/// Reads each visited field from the parameter server as ~group/field (keeping the default
/// when it is absent); a choice's unknown name becomes a ParameterError naming the parameter.
class RosFieldReader : public FieldVisitor {
 public:
  RosFieldReader(const ParameterReader& reader, std::string group)
      : reader_(reader), group_(std::move(group)) {}
  void field(const char* name, double* value) override { reader_.get(key(name), value); }
  void field(const char* name, int* value) override { reader_.get(key(name), value); }
  void field(const char* name, std::uint64_t* value) override { reader_.get(key(name), value); }
  void choice(const char* name, std::function<std::string()> get,
              std::function<void(const std::string&)> set) override {
    std::string text = get();
    reader_.get(key(name), &text);
    try {
      set(text);
    } catch (const std::invalid_argument& e) {
      throw ParameterError("parameter " + reader_.resolve(key(name)) + " = '" + text +
                           "': " + e.what());
    }
  }

 private:
  std::string key(const char* name) const { return group_ + "/" + name; }
  const ParameterReader& reader_;
  std::string group_;
};


/// The shared quantities (shared_quantities.hpp) from their home `~manipulator/<field>`, for
/// every key that carries one. A copy such as `~plant/dt` on the parameter server is refused:
/// each node reads only its own groups, so a copy would reach one node and not the others.
/// @throws ParameterError on a copy, or a home of the wrong type.
std::map<std::string, double> sharedQuantitiesFromServer(const ParameterReader& reader) {
  std::map<std::string, double> set_values;
  for (const SharedQuantity& quantity : sharedQuantities()) {
    for (const std::string& copy : quantity.copies) {
      XmlRpc::XmlRpcValue v;
      if (!reader.getRaw(rosParameterPath(copy), &v)) continue;
      throw ParameterError("parameter " + reader.resolve(rosParameterPath(copy)) + " = " +
                           valueText(v) + " is " + quantity.description +
                           ", which every node reads from " +
                           reader.resolve(rosParameterPath(quantity.home)) + ": set that instead");
    }
    XmlRpc::XmlRpcValue v;
    if (!reader.getRaw(rosParameterPath(quantity.home), &v)) continue;
    const std::string home = reader.resolve(rosParameterPath(quantity.home));
    if (!isNumber(v)) wrongType(home, v, "a number");
    set_values[quantity.home] = toDouble(v);
  }
  return resolveSharedQuantities(set_values);
}

/// Every field of a parameter struct from the parameter server, the shared quantities from
/// wherever they are set, then validate (with its arguments). @throws ParameterError.
template <typename S, typename... Args>
S loadFields(const ParameterReader& reader, Args... validate_args) {
  S p;
  RosFieldReader fields(reader, S::kGroup);
  p.visitFields(fields);
  applySharedQuantities(sharedQuantitiesFromServer(reader), &p);
  validateParameters(reader, [&p, validate_args...] { p.validate(validate_args...); });
  return p;
}
}  // namespace

std::uint32_t loadQueueSize(const ParameterReader& reader) {
  int queue_size = 1;
  reader.get("queue_size", &queue_size);
  validateParameters(reader, [&] {
    validation::requireIntInRange(reader.resolve("queue_size"), queue_size, 1, 100000);
  });
  return static_cast<std::uint32_t>(queue_size);
}

ManipulatorParameters loadManipulatorParameters(const ParameterReader& reader) {
  return loadFields<ManipulatorParameters>(reader);
}

PlantParameters loadPlantParameters(const ParameterReader& reader, double segment_length) {
  return loadFields<PlantParameters>(reader, segment_length);
}

CosseratRodParameters loadCosseratRodParameters(const ParameterReader& reader) {
  return loadFields<CosseratRodParameters>(reader);
}

TrackerParameters loadTrackerParameters(const ParameterReader& reader) {
  return loadFields<TrackerParameters>(reader);
}

EstimatorParameters loadEstimatorParameters(const ParameterReader& reader, double segment_length) {
  return loadFields<EstimatorParameters>(reader, segment_length);
}

FollowingCheckParameters loadFollowingCheckParameters(const ParameterReader& reader) {
  return loadFields<FollowingCheckParameters>(reader);
}

AvoidanceParameters loadAvoidanceParameters(const ParameterReader& reader) {
  return loadFields<AvoidanceParameters>(reader);
}

}  // namespace ros_glue
}  // namespace continuum_navigation
