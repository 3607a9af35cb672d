#include "continuum_navigation/ros/backbone_tf.hpp"

#include <geometry_msgs/TransformStamped.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include <cstdio>

namespace continuum_navigation {
namespace ros_glue {

std::string sampleFrame(const std::string& prefix, int index, int sample_count) {
  const int width = std::max(2, static_cast<int>(std::to_string(sample_count - 1).size()));
  char digits[32];
  std::snprintf(digits, sizeof(digits), "%0*d", width, index);
  return prefix + "/sample_" + digits;
}

BackboneTfPublisher::BackboneTfPublisher(const Kinematics& kinematics,
                                         const std::string& world_frame, const std::string& prefix)
    : kinematics_(&kinematics),
      prefix_(prefix),
      base_frame_(prefix + "/base"),
      publisher_(node_handle_.advertise<tf2_msgs::TFMessage>("/tf", 100)) {
  const int count = static_cast<int>(kinematics.backboneSamples().size());
  for (int i = 0; i < count; ++i) frame_names_.push_back(sampleFrame(prefix, i, count));
  geometry_msgs::TransformStamped base;
  base.header.stamp = ros::Time(0);
  base.header.frame_id = world_frame;
  base.child_frame_id = base_frame_;
  base.transform.rotation.w = 1.0;
  static_broadcaster_.sendTransform(base);
}

void BackboneTfPublisher::publish(const ChainState& chain, const ros::Time& stamp) {
  if (!wanted()) return;
  std::vector<Eigen::Isometry3d> poses;
  for (const BackbonePoint& p : kinematics_->backboneSamples(chain.numSegments())) {
    poses.push_back(chain.pose(p));
  }
  publish(poses, stamp);
}

void BackboneTfPublisher::publish(const std::vector<Eigen::Isometry3d>& sample_poses,
                                  const ros::Time& stamp) {
  if (!wanted()) return;
  tf2_msgs::TFMessage message;
  message.transforms.reserve(sample_poses.size());
  for (size_t i = 0; i < sample_poses.size() && i < frame_names_.size(); ++i) {
    geometry_msgs::TransformStamped t = tf2::eigenToTransform(sample_poses[i]);
    t.header.stamp = stamp;
    t.header.frame_id = base_frame_;
    t.child_frame_id = frame_names_[i];
    message.transforms.push_back(t);
  }
  publisher_.publish(message);
}

}  // namespace ros_glue
}  // namespace continuum_navigation
