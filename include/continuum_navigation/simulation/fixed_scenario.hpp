/**
 * @file fixed_scenario.hpp
 * @brief A scenario with everything fixed: the initial true state, what the arm is asked to do
 *        (nothing, hold a static target, follow a circle) and the moving obstacles. The files in
 *        config/scenarios/ are of this kind: the ROS plant simulator runs them (from the
 *        parameter server), and `evaluate --scenario-file` runs the same file over many trials
 *        that differ only in the tracker's noise. Layout: docs/ros.md.
 */
#pragma once

#include "continuum_navigation/obstacle.hpp"

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

namespace continuum_navigation {

/// What a scenario asks of the arm.
enum class ScenarioMode {
  kZero,       ///< u = 0 at every step (Figs. 3, 4: estimation with zero input)
  kCircle,     ///< the tip follows a circle (Fig. 5)
  kAvoidance,  ///< the tip holds a static target while obstacles pass (Fig. 6)
};

/// "zero" | "circle" | "avoidance". @throws std::invalid_argument otherwise.
ScenarioMode scenarioModeFromName(const std::string& name);
std::string scenarioModeName(ScenarioMode mode);

/**
 * @brief A circle parallel to the world x-y plane, counter-clockwise seen from above:
 *        p_d(t) = centre + radius (cos a, sin a, 0), a = 2 pi (t - start_time) / period.
 */
struct CircleTrajectory {
  Eigen::Vector3d centre{0.0, 0.0, 0.33};  ///< [m]
  double radius = 0.03;                    ///< [m], > 0
  double period = 10.0;                    ///< one turn [s], > 0
  double start_time = 0.0;                 ///< time at which p_d is at centre + radius e_x [s]

  Eigen::Vector3d position(double t) const;  ///< p_d(t) [m]
  Eigen::Vector3d velocity(double t) const;  ///< dp_d/dt [m/s]
};

struct FixedScenario {
  std::string name = "unnamed";
  ScenarioMode mode = ScenarioMode::kAvoidance;
  double duration = 0.0;  ///< scenario length [s] (0 = run until stopped; the evaluator needs > 0)
  /// True tendon deviations at t = 0, 3 N [m] (empty = all zero, a straight arm).
  Eigen::VectorXd initial_state;
  Eigen::Vector3d target{0.0, 0.0, 0.36};  ///< p_d of Eq. 12 in avoidance mode [m]
  CircleTrajectory circle;                 ///< p_d(t) in circle mode
  std::vector<Obstacle> obstacles;         ///< reference_time in scenario time [s]

  /// The target at scenario time t: p_d [m] and dp_d/dt [m/s]; false in zero mode (no target).
  bool targetAt(double t, Eigen::Vector3d* position, Eigen::Vector3d* velocity) const;
};

/// Names a key of the scenario group in messages, e.g. "obstacles[0].velocity" ->
/// "'scenario.obstacles[0].velocity'" (the default) or a ROS parameter name.
using ScenarioKeyNamer = std::function<std::string(const std::string& key)>;

/**
 * @brief Parses the `scenario:` group of a YAML text (the whole file, or the group's value
 *        alone with group_only) into a FixedScenario, and validates it.
 * @param num_segments N, to check the size of initial_state (<= 0: not checked here).
 * @throws std::invalid_argument naming the key on a parse error, an unknown key, a wrong type or
 *         a value out of range.
 */
FixedScenario parseFixedScenario(const std::string& yaml, int num_segments,
                                 const ScenarioKeyNamer& name = {}, bool group_only = false);

/// parseFixedScenario() of a file. @throws std::invalid_argument if it cannot be read.
FixedScenario readFixedScenario(const std::string& path, int num_segments);

/**
 * @brief Parses the `workspace:` group (config/workspace.yaml): the static obstacles of the
 *        arm's surroundings, a mounting plate, a table, boxes, cylinders, as scenario obstacles
 *        without velocity and start time. The controller avoids them like the moving ones; the
 *        simulator and the evaluator count collisions with them.
 * @throws std::invalid_argument naming the key, as parseFixedScenario.
 */
std::vector<Obstacle> parseWorkspace(const std::string& yaml, const ScenarioKeyNamer& name = {},
                                     bool group_only = false);

/// parseWorkspace() of a file. @throws std::invalid_argument if it cannot be read.
std::vector<Obstacle> readWorkspace(const std::string& path);

}  // namespace continuum_navigation
