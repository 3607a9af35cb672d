#include "continuum_navigation/ros/scenario.hpp"

#include "continuum_navigation/validation.hpp"

#include <ros/console.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <cmath>

namespace continuum_navigation {
namespace ros_glue {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;

double number(XmlRpc::XmlRpcValue& v, const std::string& name) {
  if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(v);
  throw ParameterError("parameter " + name + " = " + valueText(v) + " is not a number");
}

std::vector<double> numbers(XmlRpc::XmlRpcValue& v, const std::string& name) {
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) {
    throw ParameterError("parameter " + name + " = " + valueText(v) + " is not a list of numbers");
  }
  std::vector<double> values;
  for (int i = 0; i < v.size(); ++i) {
    values.push_back(number(v[i], name + "[" + std::to_string(i) + "]"));
  }
  return values;
}

Eigen::Vector3d vector3(XmlRpc::XmlRpcValue& v, const std::string& name) {
  const std::vector<double> values = numbers(v, name);
  if (values.size() != 3) {
    throw ParameterError("parameter " + name + " has " + std::to_string(values.size()) +
                         " entries, expected 3 (x, y, z)");
  }
  return Eigen::Vector3d(values[0], values[1], values[2]);
}

/// One entry of scenario/obstacles: {id, shape, dimensions, position, velocity, start_time}.
Obstacle parseObstacle(XmlRpc::XmlRpcValue& v, const std::string& name) {
  if (v.getType() != XmlRpc::XmlRpcValue::TypeStruct) {
    throw ParameterError("parameter " + name + " is not a dictionary");
  }
  static const std::vector<std::string> known = {"id",       "shape",    "dimensions",
                                                 "position", "velocity", "start_time"};
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (std::find(known.begin(), known.end(), it->first) == known.end()) {
      throw ParameterError("parameter " + name + "/" + it->first +
                           " is unknown; an obstacle has id, shape, dimensions, position, "
                           "velocity, start_time");
    }
  }
  Obstacle o;
  o.id = v.hasMember("id") ? static_cast<std::string>(v["id"]) : name;
  try {
    if (v.hasMember("shape")) o.shape = shapeFromName(static_cast<std::string>(v["shape"]));
  } catch (const std::exception& e) {
    throw ParameterError("parameter " + name + "/shape: " + e.what());
  }
  if (v.hasMember("dimensions")) o.dimensions = numbers(v["dimensions"], name + "/dimensions");
  if (v.hasMember("position")) o.pose.translation() = vector3(v["position"], name + "/position");
  if (v.hasMember("velocity")) o.linear_velocity = vector3(v["velocity"], name + "/velocity");
  if (v.hasMember("start_time")) o.reference_time = number(v["start_time"], name + "/start_time");
  try {
    o.validate();
  } catch (const std::invalid_argument& e) {
    throw ParameterError("parameter " + name + ": " + e.what());
  }
  return o;
}

}  // namespace

ControllerMode controllerModeFromString(const std::string& name, const std::string& parameter) {
  if (name == "zero") return ControllerMode::kZero;
  if (name == "circle") return ControllerMode::kCircle;
  if (name == "avoidance") return ControllerMode::kAvoidance;
  throw ParameterError("parameter " + parameter + " = '" + name +
                       "' is out of range: expected one of zero, circle, avoidance");
}

std::string toString(ControllerMode mode) {
  switch (mode) {
    case ControllerMode::kZero:
      return "zero";
    case ControllerMode::kCircle:
      return "circle";
    case ControllerMode::kAvoidance:
      return "avoidance";
  }
  return "unknown";
}

Eigen::Vector3d CircleTrajectory::position(double tau) const {
  const double a = kTwoPi * tau / period;
  return centre + radius * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
}

Eigen::Vector3d CircleTrajectory::velocity(double tau) const {
  const double w = kTwoPi / period;
  const double a = w * tau;
  return radius * w * Eigen::Vector3d(-std::sin(a), std::cos(a), 0.0);
}

SimulationScenario loadScenario(const ParameterReader& reader, int num_segments) {
  SimulationScenario s;
  reader.get("scenario/name", &s.name);
  std::string mode = toString(s.mode);
  reader.get("scenario/mode", &mode);
  s.mode = controllerModeFromString(mode, reader.resolve("scenario/mode"));
  reader.get("scenario/duration", &s.duration);
  reader.get("scenario/initial_state", &s.initial_state);
  reader.get("scenario/target", &s.target);
  reader.get("scenario/circle/centre", &s.circle.centre);
  reader.get("scenario/circle/radius", &s.circle.radius);
  reader.get("scenario/circle/period", &s.circle.period);

  XmlRpc::XmlRpcValue list;
  const std::string list_name = reader.resolve("scenario/obstacles");
  if (reader.getRaw("scenario/obstacles", &list)) {
    if (list.getType() != XmlRpc::XmlRpcValue::TypeArray) {
      throw ParameterError("parameter " + list_name + " is not a list of obstacles");
    }
    for (int i = 0; i < list.size(); ++i) {
      s.obstacles.push_back(parseObstacle(list[i], list_name + "[" + std::to_string(i) + "]"));
      const Obstacle& o = s.obstacles.back();
      ROS_INFO_STREAM("parameter " << list_name << "[" << i << "] = " << shapeName(o.shape) << " '"
                                   << o.id << "' at [" << o.pose.translation().transpose()
                                   << "] m moving [" << o.linear_velocity.transpose()
                                   << "] m/s from tau = " << o.reference_time << " s");
    }
  } else {
    ROS_INFO_STREAM("parameter " << list_name << " = [] (default)");
  }

  validateParameters(reader, [&] {
    using namespace validation;
    requireNonNegative("scenario.duration", s.duration);
    requireFinite("scenario.target", s.target);
    requireFinite("scenario.circle.centre", s.circle.centre);
    requirePositive("scenario.circle.radius", s.circle.radius);
    requirePositive("scenario.circle.period", s.circle.period);
    if (!s.initial_state.empty()) {
      requireSize("scenario.initial_state", static_cast<Eigen::Index>(s.initial_state.size()),
                  3 * num_segments);
      requireFinite("scenario.initial_state", Eigen::Map<const Eigen::VectorXd>(
                                                  s.initial_state.data(), s.initial_state.size()));
    }
    validateObstacles(s.obstacles);
  });
  return s;
}

}  // namespace ros_glue
}  // namespace continuum_navigation
