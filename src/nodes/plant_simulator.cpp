// Simulated continuum manipulator, EM tracker, moving obstacles and (optionally) /clock.
// Topics, frames and parameters: docs/ros.md.
#include "continuum_navigation/ros/plant_simulator.hpp"
#include "continuum_navigation/ros/node_main.hpp"

int main(int argc, char** argv) {
  using namespace continuum_navigation::ros_glue;
  return runNode<PlantSimulator>(argc, argv, "plant_simulator");
}
