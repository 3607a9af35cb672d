/**
 * @file backbone_tf.hpp
 * @brief tf frames for every backbone sample of one body (true or estimated).
 *
 * Frame tree (REP-103: metres, right-handed, z along the backbone at each sample):
 *
 *     world
 *     └── <prefix>/base            static, identity: the manipulator base, where the EM tracker's
 *         │                        field generator is registered (positions are in this frame)
 *         ├── <prefix>/sample_00   base of segment 1 (identity)
 *         ├── <prefix>/sample_01   ... samples_per_segment M samples per segment, evenly in arc
 *         └── <prefix>/sample_NM   tip of segment N; sample i*M is the tip of segment i
 *
 * with prefix `true` (plant simulator) and `estimated` (pose estimator). The estimated tree has
 * only the samples of the active segments: frames of a segment appear when the multi-stage EKF
 * activates it.
 */
#pragma once

#include "continuum_navigation/kinematics.hpp"

#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <ros/time.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include <string>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

/// Name of backbone sample `index` under `prefix`, zero-padded to the width of the largest index.
std::string sampleFrame(const std::string& prefix, int index, int sample_count);

class BackboneTfPublisher {
 public:
  /// Publishes the static world -> <prefix>/base transform once.
  BackboneTfPublisher(const Kinematics& kinematics, const std::string& world_frame,
                      const std::string& prefix);

  /// Publishes <prefix>/base -> <prefix>/sample_XX for every sample of the chain's segments,
  /// if anything subscribes to /tf (wanted()); else it does nothing.
  void publish(const ChainState& chain, const ros::Time& stamp);
  /// The same frames from given poses of the backbone samples (Kinematics::backboneSamples(),
  /// base frame), e.g. of a body that is not the chain (simulation/true_body.hpp).
  void publish(const std::vector<Eigen::Isometry3d>& sample_poses, const ros::Time& stamp);
  /// Whether /tf has a subscriber (a listener, rviz, a recorder): 31 frames cost every step.
  bool wanted() const { return publisher_.getNumSubscribers() > 0; }

  const std::string& baseFrame() const { return base_frame_; }

 private:
  const Kinematics* kinematics_;
  std::string prefix_;
  std::string base_frame_;
  std::vector<std::string> frame_names_;  // all N segments' samples
  ros::NodeHandle node_handle_;
  ros::Publisher publisher_;  // /tf, as tf2_ros::TransformBroadcaster advertises it
  tf2_ros::StaticTransformBroadcaster static_broadcaster_;
};

}  // namespace ros_glue
}  // namespace continuum_navigation
