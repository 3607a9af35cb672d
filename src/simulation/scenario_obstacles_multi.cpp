// Scenario obstacles_multi: three 1 cm spheres moving past the bottom, middle and top segments at
// once, avoidance on the estimated pose. The closed loop (plant, tracker, multi-stage EKF,
// avoidance controller on the ESTIMATED state) and the random aiming of the obstacles are in
// obstacle_scenario.cpp; see docs/avoidance.md.
#include "continuum_navigation/simulation/obstacle_scenario.hpp"

namespace continuum_navigation {
namespace {
class ObstaclesMultiScenario : public ObstacleScenario {
 public:
  ObstaclesMultiScenario() : ObstacleScenario(ObstacleScenarioKind::kMulti) {}
};
}  // namespace

CONTINUUM_NAVIGATION_REGISTER_SCENARIO(ObstaclesMultiScenario, "obstacles_multi",
                                       "three 1 cm spheres moving past the bottom, middle and top "
                                       "segments at once, avoidance on the estimated pose");

}  // namespace continuum_navigation
