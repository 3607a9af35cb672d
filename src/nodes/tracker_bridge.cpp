// Tracker bridge: tracker/tip_positions from a tracker driver's tf frames, poses or pose array.
// Parameters and an NDI Aurora example: docs/hardware.md.
#include "continuum_navigation/ros/node_main.hpp"
#include "continuum_navigation/ros/tracker_bridge.hpp"

int main(int argc, char** argv) {
  using namespace continuum_navigation::ros_glue;
  return runNode<TrackerBridge>(argc, argv, "tracker_bridge");
}
