/**
 * @file tracker_bridge.hpp
 * @brief ROS node: `tracker/tip_positions` from what a tracker's driver publishes (a tf frame
 *        per sensor, a PoseStamped or TransformStamped topic per sensor, or one PoseArray), in
 *        the driver's units and frame, with the driver's stamps; and the tracker's registration
 *        to the arm's base on /tf_static. Parameters and an NDI Aurora example: docs/hardware.md.
 *
 * The readings go through a SensorAssembly (one frame per stamp, sensor offsets, a missing
 * sensor invalid). The frames keep the tracker's frame id; the estimator moves them into its
 * world frame with tf, that is, with the registration this node publishes.
 */
#pragma once

#include "continuum_navigation/ros/parameters.hpp"
#include "continuum_navigation/sensor_assembly.hpp"

#include <continuum_navigation/TipPositions.h>

#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/PoseArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <ros/ros.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <memory>
#include <string>
#include <tuple>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

class TrackerBridge {
 public:
  /// How the driver publishes its sensors (`~input`).
  enum class Input { kTf, kPose, kTransform, kPoseArray };

  /// @throws ParameterError on a bad parameter.
  TrackerBridge(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle);

 private:
  void loadSensors(const ParameterReader& reader, const SensorAssemblyParameters& parameters);
  void loadRegistration(const ParameterReader& reader);
  void subscribe(std::uint32_t queue_size);
  void onPose(const geometry_msgs::PoseStamped::ConstPtr& msg, std::size_t sensor);
  void onTransform(const geometry_msgs::TransformStamped::ConstPtr& msg, std::size_t sensor);
  void onPoseArray(const geometry_msgs::PoseArray::ConstPtr& msg);
  /// tf input: the newest transform of every sensor, at `~rate`.
  void onPollTimer(const ros::WallTimerEvent& event);
  /// Sends a frame left incomplete for ~max_delay; diagnostics.
  void onTimer(const ros::TimerEvent& event);
  /// False (counted, throttled WARN) if a message is in another frame than ~tracker_frame.
  bool inTrackerFrame(const std::string& frame_id);
  /// A reading in a wrong frame arrived less than 1 s (ROS time) ago: ERROR until it clears.
  bool wrongFrameRecently(const ros::Time& now) const;
  void add(std::size_t sensor, const SensorReading& reading);
  void publish(const StampedTrackerFrame& frame);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& status);

  ros::NodeHandle node_handle_;
  ros::NodeHandle private_node_handle_;
  Input input_ = Input::kTf;
  std::string tracker_frame_ = "tracker";
  std::string pose_array_topic_ = "tracker/pose_array";
  double rate_ = 80.0;             // [Hz] tf polling, wall time
  double reading_timeout_ = 0.1;   // [s] ROS time without a frame: WARN, 10 x: ERROR
  int num_segments_ = 0;
  std::unique_ptr<SensorAssembly> assembly_;
  std::vector<std::string> segment_sensor_;  // per segment: its sensor's source, or empty

  ros::Publisher tip_publisher_;
  std::vector<ros::Subscriber> subscribers_;
  ros::WallTimer poll_timer_;
  ros::Timer timer_;
  std::unique_ptr<tf2_ros::Buffer> buffer_;
  std::unique_ptr<tf2_ros::TransformListener> listener_;
  std::vector<double> polled_stamps_;  // tf input: per sensor, the stamp last read [s]
  std::unique_ptr<tf2_ros::StaticTransformBroadcaster> static_broadcaster_;
  diagnostic_updater::Updater updater_;

  ros::Time frame_time_;              // ROS time the last frame went out (zero: none yet)
  std::vector<bool> last_valid_;      // per segment, in the last frame
  long frames_ = 0;
  long wrong_frame_messages_ = 0;     // messages in another frame than ~tracker_frame
  std::string wrong_frame_;           // the last such frame id
  ros::Time wrong_frame_time_;        // ROS time of the last such reading (zero: none)
  std::tuple<int, int, bool> reported_{0, 0, false};  // silence, invalid tips, wrong frame
};

}  // namespace ros_glue
}  // namespace continuum_navigation
