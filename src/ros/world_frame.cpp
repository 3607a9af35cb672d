#include "continuum_navigation/ros/world_frame.hpp"

#include <tf2_eigen/tf2_eigen.h>

#include <utility>

namespace continuum_navigation {
namespace ros_glue {

WorldFrame::WorldFrame(std::string world_frame) : world_frame_(std::move(world_frame)) {}

bool WorldFrame::lookup(const std::string& frame, Eigen::Isometry3d* world_from_frame,
                        std::string* reason) {
  if (frame.empty() || frame == world_frame_) {
    world_from_frame->setIdentity();
    return true;
  }
  if (!buffer_) {
    buffer_ = std::make_unique<tf2_ros::Buffer>();
    listener_ = std::make_unique<tf2_ros::TransformListener>(*buffer_);
  }
  std::string error;
  if (!buffer_->canTransform(world_frame_, frame, ros::Time(0), &error)) {
    *reason = "no transform from frame '" + frame + "' to '" + world_frame_ + "'" +
              (error.empty() ? std::string() : ": " + error);
    return false;
  }
  try {
    *world_from_frame =
        tf2::transformToEigen(buffer_->lookupTransform(world_frame_, frame, ros::Time(0)));
  } catch (const tf2::TransformException& e) {
    *reason = "no transform from frame '" + frame + "' to '" + world_frame_ + "': " + e.what();
    return false;
  }
  return true;
}

void transformFrame(const Eigen::Isometry3d& world_from_frame, TrackerFrame* frame) {
  for (std::size_t i = 0; i < frame->valid.size(); ++i) {
    if (!frame->valid[i]) continue;
    const Eigen::Index k = 3 * static_cast<Eigen::Index>(i);
    frame->positions.segment<3>(k) = world_from_frame * frame->positions.segment<3>(k).eval();
  }
}

void transformObstacles(const Eigen::Isometry3d& world_from_frame,
                        std::vector<Obstacle>* obstacles) {
  const Eigen::Matrix3d rotation = world_from_frame.linear();
  for (Obstacle& o : *obstacles) {
    o.pose = world_from_frame * o.pose;
    o.linear_velocity = rotation * o.linear_velocity;
    o.angular_velocity = rotation * o.angular_velocity;
  }
}

}  // namespace ros_glue
}  // namespace continuum_navigation
