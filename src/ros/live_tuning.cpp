#include "continuum_navigation/ros/live_tuning.hpp"

#include "continuum_navigation/validation.hpp"

#include <dynamic_reconfigure/GroupState.h>

#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

namespace continuum_navigation {
namespace ros_glue {
namespace {

/// The default group (id 0) holds the struct's group (id 1), as a generated server lays it out.
constexpr int kStructGroupId = 1;

std::vector<dynamic_reconfigure::GroupState> groupStates(const std::string& group) {
  dynamic_reconfigure::GroupState root, fields;
  root.name = "Default";
  root.state = true;
  root.id = 0;
  root.parent = 0;
  fields.name = group;
  fields.state = true;
  fields.id = kStructGroupId;
  fields.parent = 0;
  return {root, fields};
}

/// Collects the values of the fields as a Config; with `limits`, also their descriptions and
/// the limits of their types.
class ConfigWriter : public FieldVisitor {
 public:
  dynamic_reconfigure::Config values, minimum, maximum;
  std::vector<dynamic_reconfigure::ParamDescription> descriptions;
  std::string group;

  void field(const char* name, double* value) override {
    add(name, "double", &values.doubles, *value);
    add(name, &minimum.doubles, -std::numeric_limits<double>::infinity());
    add(name, &maximum.doubles, std::numeric_limits<double>::infinity());
  }
  void field(const char* name, int* value) override {
    add(name, "int", &values.ints, *value);
    add(name, &minimum.ints, std::numeric_limits<int>::min());
    add(name, &maximum.ints, std::numeric_limits<int>::max());
  }
  void field(const char* name, std::uint64_t* value) override {
    // dynamic_reconfigure has 32-bit ints only: a 64-bit field goes as its decimal text.
    add(name, "str", &values.strs, std::to_string(*value));
    add(name, &minimum.strs, std::string());
    add(name, &maximum.strs, std::string());
  }
  void choice(const char* name, std::function<std::string()> get,
              std::function<void(const std::string&)>) override {
    add(name, "str", &values.strs, get());
    add(name, &minimum.strs, std::string());
    add(name, &maximum.strs, std::string());
  }

 private:
  template <typename Entries, typename T>
  void add(const char* name, const char* type, Entries* entries, const T& value) {
    add(name, entries, value);
    dynamic_reconfigure::ParamDescription d;
    d.name = name;
    d.type = type;
    d.level = 0;
    d.description = group + "." + name + ": validated as at start-up (docs/parameters.md)";
    descriptions.push_back(d);
  }
  template <typename Entries, typename T>
  static void add(const char* name, Entries* entries, const T& value) {
    typename Entries::value_type entry;
    entry.name = name;
    entry.value = value;
    entries->push_back(entry);
  }
};

/// Sets fields from a request's values, by name.
class ConfigReader : public FieldVisitor {
 public:
  ConfigReader(const dynamic_reconfigure::Config& request, std::string group)
      : request_(request), group_(std::move(group)) {}
  std::vector<std::string> set;
  std::set<std::string> visited;

  void field(const char* name, double* value) override {
    visited.insert(name);
    if (const auto* d = find(request_.doubles, name)) {
      *value = d->value;
    } else if (const auto* i = find(request_.ints, name)) {
      *value = i->value;
    } else {
      return refuseOtherTypes(name, "a double");
    }
    set.push_back(name);
  }
  void field(const char* name, int* value) override {
    visited.insert(name);
    if (const auto* i = find(request_.ints, name)) {
      *value = i->value;
    } else if (const auto* d = find(request_.doubles, name)) {
      if (!(std::isfinite(d->value) && std::floor(d->value) == d->value &&
            std::abs(d->value) <= std::numeric_limits<int>::max())) {
        throw std::invalid_argument("parameter '" + qualified(name) + "' = " +
                                    validation::formatValue(d->value) + " is not an integer");
      }
      *value = static_cast<int>(d->value);
    } else {
      return refuseOtherTypes(name, "an int");
    }
    set.push_back(name);
  }
  void field(const char* name, std::uint64_t* value) override {
    visited.insert(name);
    const auto* s = find(request_.strs, name);
    if (!s) return refuseOtherTypes(name, "an unsigned integer as text");
    std::size_t end = 0;
    unsigned long long parsed = 0;
    try {
      parsed = std::stoull(s->value, &end);
    } catch (const std::exception&) {
      end = 0;
    }
    if (s->value.empty() || end != s->value.size() || s->value[0] == '-') {
      throw std::invalid_argument("parameter '" + qualified(name) + "' = '" + s->value +
                                  "' is not an unsigned integer");
    }
    *value = parsed;
    set.push_back(name);
  }
  void choice(const char* name, std::function<std::string()>,
              std::function<void(const std::string&)> set_value) override {
    visited.insert(name);
    const auto* s = find(request_.strs, name);
    if (!s) return refuseOtherTypes(name, "a string");
    set_value(s->value);
    set.push_back(name);
  }

  /// Names in the request that no visited field has.
  std::vector<std::string> unknown() const {
    std::vector<std::string> names;
    const auto collect = [&](const auto& entries) {
      for (const auto& e : entries) {
        if (!visited.count(e.name)) names.push_back(e.name);
      }
    };
    collect(request_.bools);
    collect(request_.ints);
    collect(request_.strs);
    collect(request_.doubles);
    return names;
  }

 private:
  template <typename Entries>
  static const typename Entries::value_type* find(const Entries& entries, const char* name) {
    for (const auto& e : entries) {
      if (e.name == name) return &e;
    }
    return nullptr;
  }
  /// A field the request names with a value of another type (not named at all: kept).
  void refuseOtherTypes(const char* name, const char* expected) const {
    const bool named = find(request_.bools, name) || find(request_.ints, name) ||
                       find(request_.strs, name) || find(request_.doubles, name);
    if (named) {
      throw std::invalid_argument("parameter '" + qualified(name) + "' has a value of the wrong "
                                  "type: expected " + expected);
    }
  }
  std::string qualified(const char* name) const { return group_ + "." + name; }

  const dynamic_reconfigure::Config& request_;
  std::string group_;
};

/// Writes each field to the parameter server.
class ServerWriter : public FieldVisitor {
 public:
  ServerWriter(const ros::NodeHandle& node_handle, std::string group)
      : node_handle_(node_handle), prefix_(std::move(group) + "/") {}
  void field(const char* name, double* value) override {
    node_handle_.setParam(prefix_ + name, *value);
  }
  void field(const char* name, int* value) override {
    node_handle_.setParam(prefix_ + name, *value);
  }
  void field(const char* name, std::uint64_t* value) override {
    node_handle_.setParam(prefix_ + name, std::to_string(*value));
  }
  void choice(const char* name, std::function<std::string()> get,
              std::function<void(const std::string&)>) override {
    node_handle_.setParam(prefix_ + name, get());
  }

 private:
  ros::NodeHandle node_handle_;
  std::string prefix_;
};

}  // namespace

dynamic_reconfigure::ConfigDescription describeFields(const std::string& group,
                                                      const FieldVisit& running,
                                                      const FieldVisit& defaults) {
  ConfigWriter described;
  described.group = group;
  running(described);
  ConfigWriter default_values;
  defaults(default_values);

  dynamic_reconfigure::ConfigDescription message;
  dynamic_reconfigure::Group root, fields;
  root.name = "Default";
  root.type = "";
  root.id = 0;
  root.parent = 0;
  fields.name = group;
  fields.type = "";
  fields.id = kStructGroupId;
  fields.parent = 0;
  fields.parameters = described.descriptions;
  message.groups = {root, fields};
  message.min = described.minimum;
  message.max = described.maximum;
  message.dflt = default_values.values;
  for (auto* config : {&message.min, &message.max, &message.dflt}) {
    config->groups = groupStates(group);
  }
  return message;
}

dynamic_reconfigure::Config fieldConfig(const std::string& group, const FieldVisit& visit) {
  ConfigWriter writer;
  visit(writer);
  writer.values.groups = groupStates(group);
  return writer.values;
}

std::vector<std::string> setFields(const dynamic_reconfigure::Config& request,
                                   const std::string& group, const FieldVisit& visit) {
  ConfigReader reader(request, group);
  visit(reader);
  const std::vector<std::string> unknown = reader.unknown();
  if (!unknown.empty()) {
    std::string live;
    for (const std::string& name : reader.visited) live += (live.empty() ? "" : ", ") + name;
    throw std::invalid_argument("parameter '" + group + "." + unknown.front() +
                                "' cannot be changed while the node runs: the live parameters "
                                "of " + group + " are " + live);
  }
  return reader.set;
}

void writeFields(const ros::NodeHandle& node_handle, const std::string& group,
                 const FieldVisit& visit) {
  ServerWriter writer(node_handle, group);
  visit(writer);
}

}  // namespace ros_glue
}  // namespace continuum_navigation
