// Scenario obstacle_bottom: a 1 cm sphere moving at constant speed past the bottom segment (Fig.
// 6a), avoidance on the estimated pose. The closed loop (plant, tracker, multi-stage EKF, avoidance
// controller on the ESTIMATED state) and the random aiming of the obstacles are in
// obstacle_scenario.cpp; see docs/avoidance.md.
#include "continuum_navigation/simulation/obstacle_scenario.hpp"

namespace continuum_navigation {
namespace {
class ObstacleBottomScenario : public ObstacleScenario {
 public:
  ObstacleBottomScenario() : ObstacleScenario(ObstacleScenarioKind::kBottom) {}
};
}  // namespace

CONTINUUM_NAVIGATION_REGISTER_SCENARIO(ObstacleBottomScenario, "obstacle_bottom",
                                       "a 1 cm sphere moving at constant speed past the bottom "
                                       "segment (Fig. 6a), avoidance on the estimated pose");

}  // namespace continuum_navigation
