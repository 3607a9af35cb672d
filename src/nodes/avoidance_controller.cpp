// PSP potential-field avoidance controller on the estimated pose (also circle / zero input).
// Topics, frames and parameters: docs/ros.md.
#include "continuum_navigation/ros/avoidance_controller_node.hpp"
#include "continuum_navigation/ros/node_main.hpp"

int main(int argc, char** argv) {
  using namespace continuum_navigation::ros_glue;
  return runNode<AvoidanceControllerNode>(argc, argv, "avoidance_controller");
}
