/**
 * @file scenario.hpp
 * @brief The simulated scenario from the parameter server: the `~scenario` group of the plant
 *        simulator (one YAML file per scenario in config/scenarios/, loaded with <rosparam>),
 *        read by the same parser as `evaluate --scenario-file` (fixed_scenario.hpp).
 *
 * Scenario time tau [s] starts at 0 with the plant simulator's first tracker frame.
 */
#pragma once

#include "continuum_navigation/ros/parameters.hpp"
#include "continuum_navigation/simulation/fixed_scenario.hpp"

#include <string>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

/**
 * @brief Reads `~scenario` (see docs/ros.md for the layout); absent: a scenario that asks
 *        nothing (mode zero, no obstacles, straight arm, no duration).
 * @param num_segments N, to check the size of the initial state.
 * @throws ParameterError naming the parameter.
 */
FixedScenario loadScenario(const ParameterReader& reader, int num_segments);

/**
 * @brief Reads `~workspace` (config/workspace.yaml: `workspace: {obstacles: [...]}`), the static
 *        obstacles around the arm, in the world frame; absent: none.
 * @throws ParameterError naming the parameter.
 */
std::vector<Obstacle> loadWorkspace(const ParameterReader& reader);

}  // namespace ros_glue
}  // namespace continuum_navigation
