/**
 * @file collision_world.hpp
 * @brief Distances between the manipulator body and the obstacles with FCL 0.7 (Sec. III-B, rho
 *        of Eq. 13).
 *
 * The body is a chain of capsules of radius body_radius, one between each pair of consecutive
 * backbone samples (Kinematics::backboneSamples(), M per segment). FCL objects are built once;
 * after updateBody() a capsule is moved and resized (setTransform + computeAABB) when a distance
 * query first needs it. FCL's quirks are handled here and nowhere else: sphere-capsule distance
 * returns -1 on overlap (not a signed distance), DistanceResult keeps the minimum so it is
 * cleared before every query.
 */
#pragma once

#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/obstacle.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <vector>

namespace continuum_navigation {

/// Closest points of the segments [a0, a1] and [b0, b1] (either may be a point; Ericson,
/// Real-Time Collision Detection, 5.1.9) [m].
void closestPoints(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1, const Eigen::Vector3d& b0,
                   const Eigen::Vector3d& b1, Eigen::Vector3d* on_a, Eigen::Vector3d* on_b);

/// Smallest distance between the segments [p0, p1] and [q0, q1] [m] (closestPoints()).
double segmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                       const Eigen::Vector3d& q0, const Eigen::Vector3d& q1);

/// Result of one body-obstacle distance query.
struct BodyDistance {
  /**
   * @brief Body surface to obstacle surface [m]. > 0: separated (exact, from FCL).
   *        <= 0: overlapping; then it is an estimate of minus the penetration depth: exact for a
   *        sphere obstacle, otherwise (axis distance - body_radius), or -body_radius if the
   *        obstacle even reaches the backbone axis.
   */
  double distance = 0.0;
  bool overlapping = false;  ///< the body capsules and the obstacle intersect
  /// The obstacle reaches the backbone polyline itself (the axis of the body capsules); then
  /// distance <= -body_radius.
  bool reaches_backbone = false;
  Eigen::Vector3d body_point =
      Eigen::Vector3d::Zero();  ///< nearest point on the body surface, world [m]
  Eigen::Vector3d obstacle_point =
      Eigen::Vector3d::Zero();  ///< nearest point on the obstacle surface, world [m]
  /// d rho / d p: unit vector pointing from the obstacle toward the body (the direction in which
  /// the body point must move to increase the distance); always finite and of unit length.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();
  BackbonePoint backbone_point;  ///< backbone point closest to the obstacle
  Eigen::Vector3d backbone_position = Eigen::Vector3d::Zero();  ///< its position, world [m]
  int capsule_index = 0;  ///< capsule (between samples k and k+1) that is closest
};

/**
 * @brief FCL collision objects of one manipulator body and a set of obstacles.
 *
 * Use one instance per body: the controller's on the ESTIMATED state, the evaluator's on the TRUE
 * state (for clearance and collision metrics). Not thread-safe; copy-free (owns FCL objects).
 */
class CollisionWorld {
 public:
  /**
   * @param kinematics geometry (samples_per_segment sets the number of capsules); must outlive
   *        this object.
   * @param body_radius radius of the body capsules [m], > 0.
   * @throws std::invalid_argument on a bad radius.
   */
  CollisionWorld(const Kinematics& kinematics, double body_radius);
  ~CollisionWorld();
  CollisionWorld(const CollisionWorld&) = delete;
  CollisionWorld& operator=(const CollisionWorld&) = delete;

  /**
   * @brief Moves the body to the chain's state (which must hold all N segments).
   * @throws std::invalid_argument if the chain holds fewer than N segments.
   */
  void updateBody(const ChainState& chain);

  /**
   * @brief Moves the body to given backbone samples, world [m]: the points of samplePoints() on
   *        another model of the arm (a Cosserat rod), in that order.
   * @throws std::invalid_argument if the count is not samplePoints().size() or a sample is not
   *         finite.
   */
  void updateBody(const std::vector<Eigen::Vector3d>& samples);

  /// The backbone points the capsules run between: the base, then samples_per_segment per segment.
  const std::vector<BackbonePoint>& samplePoints() const { return sample_points_; }

  /**
   * @brief Sets the obstacles (each validated; their ids need not be unique). FCL shapes are
   *        rebuilt only for obstacles whose shape or dimensions changed, moved only if they moved.
   * @throws std::invalid_argument on an invalid obstacle (see Obstacle::validate).
   */
  void setObstacles(const std::vector<Obstacle>& obstacles);

  std::size_t numObstacles() const;
  int numCapsules() const;
  double bodyRadius() const { return body_radius_; }
  /// Capsules not checked against an obstacle that touches the base (Obstacle::touches_base):
  /// those that start within one body radius of the base, by nominal arc length.
  int baseCapsules() const { return base_capsules_; }

  /**
   * @brief Distance from the body (as of the last updateBody) to obstacle i, with nearest points,
   *        the gradient direction and the closest backbone point. Never NaN.
   * @throws std::out_of_range if i >= numObstacles(); std::logic_error before updateBody().
   */
  BodyDistance distance(std::size_t i) const;

  /// Distance to every obstacle.
  std::vector<BodyDistance> distances() const;

  /**
   * @brief A lower bound on distance(i).distance [m], from obstacle i's bounding sphere to the
   *        axis-aligned boxes around each segment's backbone samples, less the body radius: a few
   *        nanoseconds per segment, for a broad phase that skips the exact query of an obstacle
   *        beyond its range of influence.
   * @throws std::out_of_range if i >= numObstacles(); std::logic_error before updateBody().
   */
  double distanceLowerBound(std::size_t i) const;

  /**
   * @brief Body surface to obstacle surface clearance [m] of obstacle i: distance(i).distance
   *        (of a sphere in closed form, the same to rounding, without FCL or nearest points).
   *        <= 0 means the body touches the obstacle (collision metric of the evaluator).
   */
  double clearance(std::size_t i) const;

  /// Smallest clearance over all obstacles [m]; +inf without obstacles.
  double minClearance() const;

  /// Capsule end points (the backbone samples) as of the last updateBody(), world [m].
  const std::vector<Eigen::Vector3d>& samplePositions() const { return samples_; }

  /// The axis-aligned boxes around each segment's backbone samples as of the last updateBody()
  /// [m] (the body lies within body_radius of their union); empty boxes before.
  const std::vector<Eigen::AlignedBox3d>& segmentBoxes() const { return segment_boxes_; }

 private:
  struct Impl;
  const Kinematics* kinematics_;
  double body_radius_;
  std::vector<BackbonePoint> sample_points_;
  std::vector<Eigen::Vector3d> samples_;
  std::vector<Eigen::AlignedBox3d> segment_boxes_;  // around each segment's samples (and its base)
  bool body_set_ = false;
  int base_capsules_ = 0;
  std::unique_ptr<Impl> impl_;

  void bodyMoved();             // after samples_ changed
  void placeSegmentBoxes();     // segment_boxes_ around samples_
  void placeCapsule(int k) const;  // FCL capsule k (body and axis) between samples_ k and k + 1
  double sphereClearance(const Obstacle& sphere) const;  // clearance() of a sphere, closed form
  int firstCapsule(const Obstacle& obstacle) const;  // the first capsule checked against it
  double axisDistance(int k, const Eigen::Vector3d& point) const;  // point to capsule k's axis
  mutable std::vector<bool> capsule_placed_;  // FCL capsule k is where samples_ put it
  mutable std::vector<double> box_distances_;  // sphereClearance's scratch, one per segment
};

}  // namespace continuum_navigation
