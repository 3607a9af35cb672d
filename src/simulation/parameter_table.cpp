#include "continuum_navigation/simulation/parameter_table.hpp"

#include "continuum_navigation/shared_quantities.hpp"
#include "continuum_navigation/validation.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstdlib>
#include <stdexcept>
#include <utility>

namespace continuum_navigation {

namespace {
[[noreturn]] void notA(const std::string& key, const std::string& text, const char* type) {
  throw std::invalid_argument("parameter '" + key + "' = '" + text + "' is not " + type);
}

double parseDouble(const std::string& key, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) {
    notA(key, text, "a number");
  }
  return v;
}

long long parseInteger(const std::string& key, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE) {
    notA(key, text, "an integer");
  }
  return v;
}
}  // namespace

void ParameterTable::add(const std::string& key, Entry entry) {
  if (!entries_.emplace(key, std::move(entry)).second) {
    throw std::logic_error("parameter '" + key + "' is bound twice");
  }
}

void ParameterTable::bind(const std::string& key, double* value) {
  add(key, {[key, value](const std::string& t) { *value = parseDouble(key, t); },
            [value] { return validation::formatValue(*value); }, value});
}

void ParameterTable::bind(const std::string& key, int* value) {
  add(key, {[key, value](const std::string& t) {
              const long long v = parseInteger(key, t);
              if (v < -2147483647LL || v > 2147483647LL) notA(key, t, "a 32-bit integer");
              *value = static_cast<int>(v);
            },
            [value] { return std::to_string(*value); }});
}

void ParameterTable::bind(const std::string& key, std::uint64_t* value) {
  add(key, {[key, value](const std::string& t) {
              char* end = nullptr;
              errno = 0;
              const unsigned long long v = std::strtoull(t.c_str(), &end, 10);
              if (t.empty() || t[0] == '-' || end != t.c_str() + t.size() || errno == ERANGE) {
                notA(key, t, "a non-negative integer");
              }
              *value = static_cast<std::uint64_t>(v);
            },
            [value] { return std::to_string(*value); }});
}

void ParameterTable::bind(const std::string& key, bool* value) {
  add(key, {[key, value](const std::string& t) {
              if (t == "true" || t == "1") {
                *value = true;
              } else if (t == "false" || t == "0") {
                *value = false;
              } else {
                notA(key, t, "a boolean (true/false)");
              }
            },
            [value] { return std::string(*value ? "true" : "false"); }});
}

void ParameterTable::bind(const std::string& key, std::string* value) {
  add(key, {[value](const std::string& t) { *value = t; }, [value] { return *value; }});
}

void ParameterTable::bind(const std::string& key, std::function<void(const std::string&)> set,
                          std::function<std::string()> get) {
  add(key, {std::move(set), std::move(get)});
}

namespace {
/// Binds each visited field into a table under "group.field".
class TableBinder : public FieldVisitor {
 public:
  TableBinder(ParameterTable* table, std::string group, const std::set<std::string>& skip)
      : table_(table), group_(std::move(group)), skip_(skip) {}
  void field(const char* name, double* value) override { bindIfWanted(name, value); }
  void field(const char* name, int* value) override { bindIfWanted(name, value); }
  void field(const char* name, std::uint64_t* value) override { bindIfWanted(name, value); }
  void choice(const char* name, std::function<std::string()> get,
              std::function<void(const std::string&)> set) override {
    if (skip_.count(name) == 0) table_->bind(group_ + "." + name, std::move(set), std::move(get));
  }

 private:
  template <typename T>
  void bindIfWanted(const char* name, T* value) {
    if (skip_.count(name) == 0) table_->bind(group_ + "." + name, value);
  }
  ParameterTable* table_;
  std::string group_;
  const std::set<std::string>& skip_;
};
}  // namespace

void ParameterTable::bindFields(const std::string& group,
                                const std::function<void(FieldVisitor&)>& visit,
                                const std::set<std::string>& skip) {
  TableBinder binder(this, group, skip);
  visit(binder);
}

std::vector<std::string> ParameterTable::keys() const {
  std::vector<std::string> keys;
  for (const auto& e : entries_) keys.push_back(e.first);
  return keys;
}

void ParameterTable::set(const std::string& key, const std::string& text) {
  const auto it = entries_.find(key);
  if (it == entries_.end()) throw std::invalid_argument("unknown parameter '" + key + "'");
  it->second.set(text);
  assigned_.insert(key);
}

std::string ParameterTable::get(const std::string& key) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) throw std::invalid_argument("unknown parameter '" + key + "'");
  return it->second.get();
}

void ParameterTable::loadYaml(const std::string& path, const std::set<std::string>& ignored) {
  loadGroups(path, ignored, nullptr);
}

void ParameterTable::loadYamlGroup(const std::string& path, const std::string& group) {
  loadGroups(path, {}, &group);
}

void ParameterTable::loadGroups(const std::string& path, const std::set<std::string>& ignored,
                                const std::string* only_group) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("cannot read config '" + path + "': " + e.what());
  }
  if (root.IsNull()) return;
  if (!root.IsMap()) throw std::invalid_argument("config '" + path + "': expected group: maps");
  for (const auto& group : root) {
    const std::string group_name = group.first.as<std::string>();
    if (only_group != nullptr && group_name != *only_group) continue;
    if (!group.second.IsMap()) {
      throw std::invalid_argument("config '" + path + "': '" + group_name +
                                  "' must map field names to values");
    }
    for (const auto& field : group.second) {
      const std::string key = group_name + "." + field.first.as<std::string>();
      if (ignored.count(key) != 0) continue;
      if (!field.second.IsScalar()) {
        throw std::invalid_argument("config '" + path + "': '" + key + "' must be a scalar");
      }
      if (!has(key)) {
        throw std::invalid_argument("config '" + path + "': unknown parameter '" + key + "'");
      }
      set(key, field.second.as<std::string>());
    }
  }
}

void ParameterTable::resolveSharedQuantities() {
  std::map<std::string, double> set_values;
  for (const auto& entry : entries_) {
    if (entry.second.number != nullptr && isSet(entry.first)) {
      set_values[entry.first] = *entry.second.number;
    }
  }
  for (const auto& resolved : continuum_navigation::resolveSharedQuantities(set_values)) {
    const auto entry = entries_.find(resolved.first);
    if (entry != entries_.end() && entry->second.number != nullptr) {
      *entry->second.number = resolved.second;
    }
  }
}

}  // namespace continuum_navigation
