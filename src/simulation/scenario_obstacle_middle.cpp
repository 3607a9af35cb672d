// Scenario obstacle_middle: a 1 cm sphere moving at constant speed past the middle segment (Fig.
// 6b), avoidance on the estimated pose. The closed loop (plant, tracker, multi-stage EKF, avoidance
// controller on the ESTIMATED state) and the random aiming of the obstacles are in
// obstacle_scenario.cpp; see docs/avoidance.md.
#include "continuum_navigation/simulation/obstacle_scenario.hpp"

namespace continuum_navigation {
namespace {
class ObstacleMiddleScenario : public ObstacleScenario {
 public:
  ObstacleMiddleScenario() : ObstacleScenario(ObstacleScenarioKind::kMiddle) {}
};
}  // namespace

CONTINUUM_NAVIGATION_REGISTER_SCENARIO(ObstacleMiddleScenario, "obstacle_middle",
                                       "a 1 cm sphere moving at constant speed past the middle "
                                       "segment (Fig. 6b), avoidance on the estimated pose");

}  // namespace continuum_navigation
