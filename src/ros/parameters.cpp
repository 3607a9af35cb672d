#include "continuum_navigation/ros/parameters.hpp"

#include "continuum_navigation/validation.hpp"

#include <ros/console.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <limits>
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

std::string valueText(const XmlRpc::XmlRpcValue& value) {
  XmlRpc::XmlRpcValue v = value;
  std::ostringstream os;
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeString:
      os << "'" << static_cast<std::string>(v) << "'";
      break;
    case XmlRpc::XmlRpcValue::TypeBoolean:
      os << (static_cast<bool>(v) ? "true" : "false");
      break;
    case XmlRpc::XmlRpcValue::TypeInt:
      os << static_cast<int>(v);
      break;
    case XmlRpc::XmlRpcValue::TypeDouble:
      os << validation::formatValue(static_cast<double>(v));
      break;
    case XmlRpc::XmlRpcValue::TypeArray:
      os << "[";
      for (int i = 0; i < v.size(); ++i) os << (i ? ", " : "") << valueText(v[i]);
      os << "]";
      break;
    case XmlRpc::XmlRpcValue::TypeStruct: {
      os << "{";
      bool first = true;
      for (auto it = v.begin(); it != v.end(); ++it) {
        os << (first ? "" : ", ") << it->first << ": " << valueText(it->second);
        first = false;
      }
      os << "}";
      break;
    }
    default:
      os << "(invalid)";
  }
  return os.str();
}

namespace {

[[noreturn]] void wrongType(const std::string& resolved, const XmlRpc::XmlRpcValue& v,
                            const std::string& expected) {
  throw ParameterError("parameter " + resolved + " = " + valueText(v) + " has type " + typeName(v) +
                       ", expected " + expected);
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

ParameterReader::ParameterReader(const ros::NodeHandle& node_handle) : node_handle_(node_handle) {}

std::string ParameterReader::resolve(const std::string& name) const {
  return node_handle_.resolveName(name);
}

void ParameterReader::get(const std::string& name, double* value) const {
  XmlRpc::XmlRpcValue v;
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
  const bool present = node_handle_.getParam(name, v);
  if (present) {
    if (v.getType() != XmlRpc::XmlRpcValue::TypeInt) wrongType(resolve(name), v, "an integer");
    *value = static_cast<int>(v);
  }
  echo(resolve(name), *value, present);
}

void ParameterReader::get(const std::string& name, bool* value) const {
  XmlRpc::XmlRpcValue v;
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
  const bool present = node_handle_.getParam(name, v);
  if (present) {
    if (v.getType() != XmlRpc::XmlRpcValue::TypeString) wrongType(resolve(name), v, "a string");
    *value = static_cast<std::string>(v);
  }
  echo(resolve(name), "'" + *value + "'", present);
}

void ParameterReader::get(const std::string& name, std::uint64_t* value) const {
  XmlRpc::XmlRpcValue v;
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
  std::string field = match[2].str();
  for (char& c : field) {
    if (c == '.') c = '/';
  }
  const std::string prefix = match.prefix().str();
  return (prefix.find("parameter") == std::string::npos ? "parameter " : "") + prefix +
         reader.resolve(match[1].str() + "/" + field) + match.suffix().str();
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

/// Every field of a parameter struct from the parameter server, then validate (with its
/// arguments). @throws ParameterError.
template <typename S, typename... Args>
S loadFields(const ParameterReader& reader, Args... validate_args) {
  S p;
  RosFieldReader fields(reader, S::kGroup);
  p.visitFields(fields);
  validateParameters(reader, [&p, validate_args...] { p.validate(validate_args...); });
  return p;
}
}  // namespace

ManipulatorParameters loadManipulatorParameters(const ParameterReader& reader) {
  return loadFields<ManipulatorParameters>(reader);
}

PlantParameters loadPlantParameters(const ParameterReader& reader, double segment_length) {
  return loadFields<PlantParameters>(reader, segment_length);
}

TrackerParameters loadTrackerParameters(const ParameterReader& reader) {
  return loadFields<TrackerParameters>(reader);
}

EstimatorParameters loadEstimatorParameters(const ParameterReader& reader, double segment_length) {
  return loadFields<EstimatorParameters>(reader, segment_length);
}

AvoidanceParameters loadAvoidanceParameters(const ParameterReader& reader) {
  return loadFields<AvoidanceParameters>(reader);
}

}  // namespace ros_glue
}  // namespace continuum_navigation
