#include "continuum_navigation/parameter_fields.hpp"

#include <cstdio>
#include <stdexcept>

namespace continuum_navigation {
namespace {

class FieldTexts : public FieldVisitor {
 public:
  std::map<std::string, std::string> texts;

  void field(const char* name, double* value) override {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.17g", *value);
    texts[name] = buffer;
  }
  void field(const char* name, int* value) override { texts[name] = std::to_string(*value); }
  void field(const char* name, std::uint64_t* value) override {
    texts[name] = std::to_string(*value);
  }
  void choice(const char* name, std::function<std::string()> get,
              std::function<void(const std::string&)>) override {
    texts[name] = get();
  }
};

}  // namespace

std::map<std::string, std::string> fieldTexts(const std::function<void(FieldVisitor&)>& visit) {
  FieldTexts visitor;
  visit(visitor);
  return visitor.texts;
}

void requireStartupFieldsUnchanged(const std::string& group,
                                   const std::map<std::string, std::string>& current,
                                   const std::map<std::string, std::string>& requested,
                                   const std::map<std::string, std::string>& live) {
  for (const auto& [name, value] : current) {
    if (live.count(name)) continue;
    const auto it = requested.find(name);
    if (it == requested.end() || it->second == value) continue;
    throw std::invalid_argument("parameter '" + group + "." + name + "' = " + it->second +
                                " cannot change while the node runs (it is " + value +
                                "): it is read at start-up only");
  }
}

}  // namespace continuum_navigation
