#include "continuum_navigation/simulation/fixed_scenario.hpp"

#include "continuum_navigation/validation.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace continuum_navigation {

ScenarioMode scenarioModeFromName(const std::string& name) {
  if (name == "zero") return ScenarioMode::kZero;
  if (name == "circle") return ScenarioMode::kCircle;
  if (name == "avoidance") return ScenarioMode::kAvoidance;
  throw std::invalid_argument("'" + name + "' is not one of zero, circle, avoidance");
}

std::string scenarioModeName(ScenarioMode mode) {
  switch (mode) {
    case ScenarioMode::kZero:
      return "zero";
    case ScenarioMode::kCircle:
      return "circle";
    case ScenarioMode::kAvoidance:
      return "avoidance";
  }
  return "unknown";
}

Eigen::Vector3d CircleTrajectory::position(double t) const {
  const double a = 2.0 * M_PI * (t - start_time) / period;
  return centre + radius * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
}

Eigen::Vector3d CircleTrajectory::velocity(double t) const {
  const double w = 2.0 * M_PI / period;
  const double a = w * (t - start_time);
  return radius * w * Eigen::Vector3d(-std::sin(a), std::cos(a), 0.0);
}

bool FixedScenario::targetAt(double t, Eigen::Vector3d* position, Eigen::Vector3d* velocity) const {
  switch (mode) {
    case ScenarioMode::kZero:
      return false;
    case ScenarioMode::kCircle:
      *position = circle.position(t);
      *velocity = circle.velocity(t);
      return true;
    case ScenarioMode::kAvoidance:
      *position = target;
      velocity->setZero();
      return true;
  }
  return false;
}

namespace {
/// Reads the scenario group's YAML tree, naming every key it complains about.
class ScenarioParser {
 public:
  ScenarioParser(const ScenarioKeyNamer& name, int num_segments)
      : name_(name), num_segments_(num_segments) {}

  /// The `workspace:` group: static obstacles only.
  std::vector<Obstacle> parseWorkspace(const YAML::Node& group) {
    requireMap(group, "");
    requireKnown(group, "", {"obstacles"});
    std::vector<Obstacle> obstacles;
    if (group["obstacles"]) {
      const YAML::Node list = group["obstacles"];
      if (!list.IsSequence()) fail("obstacles", "is not a list of obstacles");
      for (std::size_t i = 0; i < list.size(); ++i) {
        obstacles.push_back(obstacle(list[i], "obstacles[" + std::to_string(i) + "]", false));
      }
    }
    try {
      validateObstacles(obstacles);
    } catch (const std::invalid_argument& e) {
      fail("obstacles", std::string(": ") + e.what());
    }
    return obstacles;
  }

  FixedScenario parse(const YAML::Node& group) {
    requireMap(group, "");
    requireKnown(group, "",
                 {"name", "mode", "duration", "initial_state", "target", "circle", "obstacles"});
    FixedScenario s;
    if (group["name"]) s.name = text(group["name"], "name");
    if (group["mode"]) {
      const std::string mode = text(group["mode"], "mode");
      try {
        s.mode = scenarioModeFromName(mode);
      } catch (const std::invalid_argument& e) {
        fail("mode", e.what());
      }
    }
    if (group["duration"]) s.duration = number(group["duration"], "duration");
    if (group["initial_state"]) {
      const std::vector<double> q = numbers(group["initial_state"], "initial_state");
      if (num_segments_ > 0 && static_cast<int>(q.size()) != 3 * num_segments_) {
        fail("initial_state", "has " + std::to_string(q.size()) + " entries, expected " +
                                  std::to_string(3 * num_segments_) + " (3 N)");
      }
      s.initial_state = Eigen::Map<const Eigen::VectorXd>(q.data(), q.size());
    }
    if (group["target"]) s.target = vector3(group["target"], "target");
    if (group["circle"]) s.circle = circle(group["circle"], "circle");
    if (group["obstacles"]) {
      const YAML::Node list = group["obstacles"];
      if (!list.IsSequence()) fail("obstacles", "is not a list of obstacles");
      for (std::size_t i = 0; i < list.size(); ++i) {
        s.obstacles.push_back(obstacle(list[i], "obstacles[" + std::to_string(i) + "]"));
      }
    }
    validate(s);
    return s;
  }

 private:
  std::string keyName(const std::string& key) const {
    if (name_) return name_(key);
    return "'scenario" + (key.empty() ? std::string() : "." + key) + "'";
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw std::invalid_argument("parameter " + keyName(key) + " " + what);
  }
  static std::string child(const std::string& key, const std::string& field) {
    return key.empty() ? field : key + "." + field;
  }

  void requireMap(const YAML::Node& node, const std::string& key) const {
    if (!node.IsMap()) fail(key, "is not a dictionary");
  }
  void requireKnown(const YAML::Node& node, const std::string& key,
                    const std::vector<std::string>& known) const {
    for (const auto& entry : node) {
      const std::string field = entry.first.as<std::string>();
      if (std::find(known.begin(), known.end(), field) == known.end()) {
        std::string list;
        for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
        fail(child(key, field), "is unknown; expected one of " + list);
      }
    }
  }
  std::string text(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(key, "is not a string");
    return node.as<std::string>();
  }
  bool boolean(const YAML::Node& node, const std::string& key) const {
    try {
      if (node.IsScalar()) return node.as<bool>();
    } catch (const YAML::Exception&) {
    }
    fail(key, "is not true or false");
  }
  double number(const YAML::Node& node, const std::string& key) const {
    try {
      if (node.IsScalar()) return node.as<double>();
    } catch (const YAML::Exception&) {
    }
    fail(key, "= " + (node.IsScalar() ? "'" + node.as<std::string>() + "'" : std::string("...")) +
                  " is not a number");
  }
  std::vector<double> numbers(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence()) fail(key, "is not a list of numbers");
    std::vector<double> values;
    for (std::size_t i = 0; i < node.size(); ++i) {
      values.push_back(number(node[i], key + "[" + std::to_string(i) + "]"));
    }
    return values;
  }
  Eigen::Vector3d vector3(const YAML::Node& node, const std::string& key) const {
    const std::vector<double> v = numbers(node, key);
    if (v.size() != 3) {
      fail(key, "has " + std::to_string(v.size()) + " entries, expected 3 (x, y, z)");
    }
    return Eigen::Vector3d(v[0], v[1], v[2]);
  }
  CircleTrajectory circle(const YAML::Node& node, const std::string& key) const {
    requireMap(node, key);
    requireKnown(node, key, {"centre", "radius", "period"});
    CircleTrajectory c;
    if (node["centre"]) c.centre = vector3(node["centre"], child(key, "centre"));
    if (node["radius"]) c.radius = number(node["radius"], child(key, "radius"));
    if (node["period"]) c.period = number(node["period"], child(key, "period"));
    return c;
  }
  /// {id, shape, dimensions, position, orientation, velocity, start_time, touches_base,
  /// range_of_influence}; a static one (the workspace) without velocity and start_time.
  Obstacle obstacle(const YAML::Node& node, const std::string& key, bool moving = true) const {
    requireMap(node, key);
    if (moving) {
      requireKnown(node, key, {"id", "shape", "dimensions", "position", "orientation", "velocity",
                               "start_time", "touches_base", "range_of_influence"});
    } else {
      requireKnown(node, key,
                   {"id", "shape", "dimensions", "position", "orientation", "touches_base",
                    "range_of_influence"});
    }
    Obstacle o;
    o.id = node["id"] ? text(node["id"], child(key, "id")) : key;
    if (node["shape"]) {
      try {
        o.shape = shapeFromName(text(node["shape"], child(key, "shape")));
      } catch (const std::invalid_argument& e) {
        fail(child(key, "shape"), e.what());
      }
    }
    if (node["dimensions"]) o.dimensions = numbers(node["dimensions"], child(key, "dimensions"));
    if (node["position"]) o.pose.translation() = vector3(node["position"], child(key, "position"));
    if (node["orientation"]) {
      // Roll, pitch, yaw about the world's x, y, z axes [rad].
      const Eigen::Vector3d rpy = vector3(node["orientation"], child(key, "orientation"));
      o.pose.linear() = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                         Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                         Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                            .toRotationMatrix();
    }
    if (node["touches_base"]) {
      o.touches_base = boolean(node["touches_base"], child(key, "touches_base"));
    }
    if (node["range_of_influence"]) {
      o.range_of_influence = number(node["range_of_influence"], child(key, "range_of_influence"));
    }
    if (node["velocity"]) o.linear_velocity = vector3(node["velocity"], child(key, "velocity"));
    if (node["start_time"]) o.reference_time = number(node["start_time"], child(key, "start_time"));
    try {
      o.validate();
    } catch (const std::invalid_argument& e) {
      fail(key, std::string(": ") + e.what());
    }
    return o;
  }
  void validate(const FixedScenario& s) const {
    const auto check = [this](const std::string& key, double value, double min, double max) {
      if (!(value >= min && value <= max)) {
        fail(key, "= " + validation::formatValue(value) + " is out of range: expected [" +
                      validation::formatValue(min) + ", " + validation::formatValue(max) + "]");
      }
    };
    check("duration", s.duration, 0.0, 1e6);
    if (!s.target.allFinite()) fail("target", "is not finite");
    if (!s.circle.centre.allFinite()) fail("circle.centre", "is not finite");
    check("circle.radius", s.circle.radius, 1e-6, 10.0);
    check("circle.period", s.circle.period, 1e-3, 1e6);
    if (s.initial_state.size() > 0 && !s.initial_state.allFinite()) {
      fail("initial_state", "is not finite");
    }
    try {
      validateObstacles(s.obstacles);
    } catch (const std::invalid_argument& e) {
      fail("obstacles", std::string(": ") + e.what());
    }
  }

  const ScenarioKeyNamer& name_;
  int num_segments_;
};
}  // namespace

FixedScenario parseFixedScenario(const std::string& yaml, int num_segments,
                                 const ScenarioKeyNamer& name, bool group_only) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string("scenario: cannot parse YAML: ") + e.what());
  }
  ScenarioParser parser(name, num_segments);
  if (group_only) return parser.parse(root);
  if (!root.IsMap() || !root["scenario"]) {
    throw std::invalid_argument("scenario: expected a group 'scenario:'");
  }
  return parser.parse(root["scenario"]);
}

std::vector<Obstacle> parseWorkspace(const std::string& yaml, const ScenarioKeyNamer& name,
                                     bool group_only) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string("workspace: cannot parse YAML: ") + e.what());
  }
  const ScenarioKeyNamer namer = name ? name : [](const std::string& key) {
    return "'workspace" + (key.empty() ? std::string() : "." + key) + "'";
  };
  ScenarioParser parser(namer, 0);
  if (group_only) return parser.parseWorkspace(root);
  if (!root.IsMap() || !root["workspace"]) {
    throw std::invalid_argument("workspace: expected a group 'workspace:'");
  }
  return parser.parseWorkspace(root["workspace"]);
}

std::vector<Obstacle> readWorkspace(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read workspace file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  try {
    return parseWorkspace(text.str());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

FixedScenario readFixedScenario(const std::string& path, int num_segments) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read scenario file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  try {
    return parseFixedScenario(text.str(), num_segments);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

}  // namespace continuum_navigation
