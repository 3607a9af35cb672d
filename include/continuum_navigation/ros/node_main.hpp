/**
 * @file node_main.hpp
 * @brief The main() of every node: init, construct, spin; a bad parameter becomes one ROS_FATAL
 *        and exit status 1.
 */
#pragma once

#include "continuum_navigation/ros/parameters.hpp"

#include <ros/ros.h>

#include <exception>

namespace continuum_navigation {
namespace ros_glue {

/// Node must be constructible from (public node handle, private node handle).
template <typename Node>
int runNode(int argc, char** argv, const char* default_name) {
  ros::init(argc, argv, default_name);
  // The handles outlive the try block: the last one to go shuts roscpp and its logging down,
  // and the fatal message must still be printed.
  ros::NodeHandle node_handle;
  ros::NodeHandle private_node_handle("~");
  try {
    Node node(node_handle, private_node_handle);
    ros::spin();
  } catch (const ParameterError& e) {
    ROS_FATAL("invalid parameter, shutting down: %s", e.what());
    return 1;
  } catch (const std::exception& e) {
    ROS_FATAL("shutting down: %s", e.what());
    return 1;
  }
  return 0;
}

}  // namespace ros_glue
}  // namespace continuum_navigation
