#include "continuum_navigation/ros/scenario.hpp"

#include <ros/console.h>


namespace continuum_navigation {
namespace ros_glue {

FixedScenario loadScenario(const ParameterReader& reader, int num_segments) {
  XmlRpc::XmlRpcValue group;
  if (!reader.getRaw("scenario", &group)) {
    ROS_INFO_STREAM("parameter " << reader.resolve("scenario") << " absent: mode zero, no "
                                 << "obstacles, straight arm");
    FixedScenario none;
    none.mode = ScenarioMode::kZero;
    return none;
  }
  // "obstacles[0].velocity" -> /plant_simulator/scenario/obstacles[0]/velocity.
  const std::string base = reader.resolve("scenario");
  const ScenarioKeyNamer name = [&base](const std::string& key) {
    return base + (key.empty() ? "" : "/" + rosParameterPath(key));
  };
  FixedScenario s;
  try {
    s = parseFixedScenario(yamlText(group), num_segments, name, /*group_only=*/true);
  } catch (const std::invalid_argument& e) {
    throw ParameterError(e.what());
  }
  ROS_INFO_STREAM("scenario '" << s.name << "': mode " << scenarioModeName(s.mode) << ", "
                               << s.duration << " s, " << s.obstacles.size() << " obstacles");
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const Obstacle& o = s.obstacles[i];
    ROS_INFO_STREAM("parameter " << base << "/obstacles[" << i << "] = " << shapeName(o.shape)
                                 << " '" << o.id << "' at [" << o.pose.translation().transpose()
                                 << "] m moving [" << o.linear_velocity.transpose()
                                 << "] m/s from tau = " << o.reference_time << " s");
  }
  return s;
}

std::vector<Obstacle> loadWorkspace(const ParameterReader& reader) {
  XmlRpc::XmlRpcValue group;
  if (!reader.getRaw("workspace", &group)) return {};
  const std::string base = reader.resolve("workspace");
  const ScenarioKeyNamer name = [&base](const std::string& key) {
    return base + (key.empty() ? "" : "/" + rosParameterPath(key));
  };
  std::vector<Obstacle> obstacles;
  try {
    obstacles = parseWorkspace(yamlText(group), name, /*group_only=*/true);
  } catch (const std::invalid_argument& e) {
    throw ParameterError(e.what());
  }
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const Obstacle& o = obstacles[i];
    ROS_INFO_STREAM("parameter " << base << "/obstacles[" << i << "] = static "
                                 << shapeName(o.shape)
                                 << " '" << o.id << "' at [" << o.pose.translation().transpose()
                                 << "] m" << (o.touches_base ? ", touching the base" : "")
                                 << ", range of influence "
                                 << (o.range_of_influence > 0.0
                                         ? std::to_string(o.range_of_influence) + " m"
                                         : std::string("avoidance/rho0")));
  }
  return obstacles;
}

}  // namespace ros_glue
}  // namespace continuum_navigation
