/**
 * @file world_frame.hpp
 * @brief Input messages in any frame tf knows, expressed in the world frame the nodes compute
 *        in, without ever blocking a callback: the latest transform tf has is used, or the
 *        message is refused with a reason that names the frame.
 *
 * The latest transform (not the one at the message's stamp) is what a static registration
 * (tracker field generator -> world, camera -> world) gives at any time, and asking for it
 * never waits for data that has not arrived yet.
 */
#pragma once

#include "continuum_navigation/obstacle.hpp"
#include "continuum_navigation/tracker_frame.hpp"

#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

class WorldFrame {
 public:
  /// @param world_frame the frame the node computes in (`~world_frame`).
  explicit WorldFrame(std::string world_frame);

  const std::string& name() const { return world_frame_; }
  /**
   * @brief world <- frame, the latest transform tf has; identity for the world frame itself or
   *        an empty frame id. Never waits. The tf listener starts with the first other frame, so
   *        a node whose inputs are all in the world frame does not subscribe to /tf.
   * @return false, with a reason naming the frame, if tf has no such transform (yet).
   */
  bool lookup(const std::string& frame, Eigen::Isometry3d* world_from_frame, std::string* reason);

 private:
  std::string world_frame_;
  std::unique_ptr<tf2_ros::Buffer> buffer_;
  std::unique_ptr<tf2_ros::TransformListener> listener_;
};

/// The valid tip positions of a tracker frame moved into the world frame [m].
void transformFrame(const Eigen::Isometry3d& world_from_frame, TrackerFrame* frame);

/// Obstacles given in a frame at rest in the world: poses and velocities in the world frame.
void transformObstacles(const Eigen::Isometry3d& world_from_frame,
                        std::vector<Obstacle>* obstacles);

}  // namespace ros_glue
}  // namespace continuum_navigation
