// Actuator bridge: tendon_velocity as motor velocity commands (ros_control), joint_states as the
// measured tendon deviations. Parameters: docs/hardware.md.
#include "continuum_navigation/ros/actuator_bridge.hpp"
#include "continuum_navigation/ros/node_main.hpp"

int main(int argc, char** argv) {
  using namespace continuum_navigation::ros_glue;
  return runNode<ActuatorBridge>(argc, argv, "actuator_bridge");
}
