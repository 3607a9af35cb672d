/**
 * @file scenario.hpp
 * @brief A simulated scenario as the ROS nodes run it (group `scenario`, one YAML file per scenario
 * in config/scenarios/): the initial true state, the moving obstacles, the target and the
 * controller mode.
 *
 * Scenario time tau [s] starts at 0 with the plant simulator's first tracker frame.
 */
#pragma once

#include "continuum_navigation/obstacle.hpp"
#include "continuum_navigation/ros/parameters.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

/// What the controller node commands.
enum class ControllerMode {
  kZero,       ///< u = 0 at every step (Figs. 3, 4: estimation with zero input)
  kCircle,     ///< the tip follows a circle (Fig. 5)
  kAvoidance,  ///< PSP potential field to a static or dragged target (Fig. 6)
};

/// "zero" | "circle" | "avoidance". @throws ParameterError naming scenario/mode otherwise.
ControllerMode controllerModeFromString(const std::string& name, const std::string& parameter);
std::string toString(ControllerMode mode);

/**
 * @brief Circle of the Fig. 5 scenario in a plane parallel to the world x-y plane:
 *        p_d(tau) = centre + radius (cos(2 pi tau / period), sin(2 pi tau / period), 0).
 */
struct CircleTrajectory {
  Eigen::Vector3d centre{0.0, 0.0, 0.33};  ///< [m]
  double radius = 0.03;                    ///< [m], > 0
  double period = 10.0;                    ///< one turn [s], > 0

  Eigen::Vector3d position(double tau) const;  ///< [m]
  Eigen::Vector3d velocity(double tau) const;  ///< [m/s]
};

struct SimulationScenario {
  std::string name = "unnamed";
  ControllerMode mode = ControllerMode::kAvoidance;
  double duration = 0.0;  ///< scenario length [s]; the plant stops the run after it (0 = never)
  /// True tendon deviations at tau = 0, 3 N [m] (empty = all zero, a straight arm).
  std::vector<double> initial_state;
  Eigen::Vector3d target{0.0, 0.0, 0.36};  ///< p_d of Eq. 12 in avoidance mode [m]
  CircleTrajectory circle;                 ///< p_d(tau) in circle mode
  std::vector<Obstacle> obstacles;         ///< reference_time in scenario time tau [s]
};

/**
 * @brief Reads `scenario/...` (see docs/ros.md for the layout of scenario/obstacles).
 * @param num_segments N, to check the size of the initial state.
 * @throws ParameterError naming the parameter.
 */
SimulationScenario loadScenario(const ParameterReader& reader, int num_segments);

}  // namespace ros_glue
}  // namespace continuum_navigation
