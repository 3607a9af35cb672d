// The three nodes as nodelets (nodelet_plugins.xml): plant_simulator, pose_estimator and
// avoidance_controller loaded into one manager exchange their messages as shared pointers,
// without serialisation. Each wraps the same class its node runs (docs/ros.md#nodelets).
#include "continuum_navigation/ros/avoidance_controller_node.hpp"
#include "continuum_navigation/ros/plant_simulator.hpp"
#include "continuum_navigation/ros/pose_estimator.hpp"

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include <memory>
#include <stdexcept>
#include <string>

namespace continuum_navigation {
namespace ros_glue {

/// A nodelet running Node (constructible from the public and the private node handle) on the
/// nodelet's own single-threaded callback queue, as its node runs on the global one.
template <typename Node>
class NodeNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    try {
      node_ = std::make_unique<Node>(getNodeHandle(), getPrivateNodeHandle());
    } catch (const ParameterError& e) {
      NODELET_FATAL("invalid parameter, not loaded: %s", e.what());
      throw std::runtime_error(std::string("invalid parameter: ") + e.what());
    } catch (const std::exception& e) {
      NODELET_FATAL("not loaded: %s", e.what());
      throw;
    }
  }

  std::unique_ptr<Node> node_;
};

class PlantSimulatorNodelet : public NodeNodelet<PlantSimulator> {};
class PoseEstimatorNodelet : public NodeNodelet<PoseEstimator> {};
class AvoidanceControllerNodelet : public NodeNodelet<AvoidanceControllerNode> {};

}  // namespace ros_glue
}  // namespace continuum_navigation

PLUGINLIB_EXPORT_CLASS(continuum_navigation::ros_glue::PlantSimulatorNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(continuum_navigation::ros_glue::PoseEstimatorNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(continuum_navigation::ros_glue::AvoidanceControllerNodelet,
                       nodelet::Nodelet)
