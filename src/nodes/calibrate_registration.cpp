// Registration of the tracker's frame to the arm's base: drives the arm through known
// configurations, records the tracker, writes the tracker bridge's registration file.
// Parameters: docs/hardware.md.
#include "continuum_navigation/ros/parameters.hpp"
#include "continuum_navigation/ros/registration_calibration.hpp"

#include <ros/ros.h>

#include <exception>

int main(int argc, char** argv) {
  using namespace continuum_navigation::ros_glue;
  ros::init(argc, argv, "calibrate_registration");
  ros::NodeHandle node_handle;
  ros::NodeHandle private_node_handle("~");
  try {
    RegistrationCalibration node(node_handle, private_node_handle);
    ros::spin();
    // Stopped before the end (Ctrl-C): nothing was written.
    return node.exitStatus() == 0 ? 0 : 1;
  } catch (const ParameterError& e) {
    ROS_FATAL("invalid parameter, shutting down: %s", e.what());
  } catch (const std::exception& e) {
    ROS_FATAL("shutting down: %s", e.what());
  }
  return 1;
}
