// The three nodes as nodelets (nodelet_plugins.xml): plant_simulator, pose_estimator and
// avoidance_controller loaded into one manager exchange their messages as shared pointers,
// without serialisation. Each wraps the same class its node runs (docs/ros.md#nodelets).
#include "continuum_navigation/ros/avoidance_controller_node.hpp"
#include "continuum_navigation/ros/plant_simulator.hpp"
#include "continuum_navigation/ros/pose_estimator.hpp"

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/callback_queue.h>

#include <atomic>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace continuum_navigation {
namespace ros_glue {

namespace {

/// One callback queue and one thread for this package's nodelets in a manager. A frame goes
/// plant -> estimator -> controller -> plant, each step waiting for the last: on one thread the
/// next callback runs as soon as the last returns, where the manager's queues wake a dispatcher
/// and then a worker thread at every hop (docs/ros.md#nodelets).
class SharedThread {
 public:
  /// The instance of the process, started by its first user and stopped after its last.
  static std::shared_ptr<SharedThread> acquire() {
    static std::mutex mutex;
    static std::weak_ptr<SharedThread> instance;
    std::lock_guard<std::mutex> lock(mutex);
    std::shared_ptr<SharedThread> shared = instance.lock();
    if (!shared) {
      shared = std::shared_ptr<SharedThread>(new SharedThread());
      instance = shared;
    }
    return shared;
  }

  ~SharedThread() {
    running_ = false;
    queue_.disable();
    thread_.join();
  }

  ros::CallbackQueue* queue() { return &queue_; }

 private:
  SharedThread() : thread_([this] { run(); }) {}

  void run() {
    while (running_ && ros::ok()) queue_.callAvailable(ros::WallDuration(0.1));
  }

  ros::CallbackQueue queue_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

}  // namespace

/// A nodelet running Node (constructible from the public and the private node handle): on the
/// thread this package's nodelets share (the manager's parameter `~shared_thread`, default
/// true), or on the nodelet's own single-threaded queue of the manager, as its node runs on the
/// global one.
template <typename Node>
class NodeNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    try {
      ros::NodeHandle node_handle = getNodeHandle();
      ros::NodeHandle private_node_handle = getPrivateNodeHandle();
      // "~" in a nodelet is the manager's namespace: the thread is the manager's.
      bool shared_thread = true;
      ros::NodeHandle("~").param("shared_thread", shared_thread, shared_thread);
      if (shared_thread) {
        shared_thread_ = SharedThread::acquire();
        node_handle.setCallbackQueue(shared_thread_->queue());
        private_node_handle.setCallbackQueue(shared_thread_->queue());
      }
      node_ = std::make_unique<Node>(node_handle, private_node_handle);
    } catch (const ParameterError& e) {
      NODELET_FATAL("invalid parameter, not loaded: %s", e.what());
      throw std::runtime_error(std::string("invalid parameter: ") + e.what());
    } catch (const std::exception& e) {
      NODELET_FATAL("not loaded: %s", e.what());
      throw;
    }
  }

  // Destroyed in reverse order: the node (its callbacks leave the queue) before the thread.
  std::shared_ptr<SharedThread> shared_thread_;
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
