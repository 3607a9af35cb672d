#include "continuum_navigation/collision_world.hpp"

#include "continuum_navigation/validation.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace continuum_navigation {

namespace {

// [m]: a box's distance and an axis distance inside it are computed differently; a box is
// skipped only when it is farther than the nearest axis by more than their rounding.
constexpr double kBoxSlack = 1e-12;

std::shared_ptr<fcl::CollisionGeometryd> makeGeometry(const Obstacle& o) {
  const std::vector<double>& d = o.dimensions;
  switch (o.shape) {
    case ObstacleShape::SPHERE:
      return std::make_shared<fcl::Sphered>(d[0]);
    case ObstacleShape::BOX:
      return std::make_shared<fcl::Boxd>(d[0], d[1], d[2]);
    case ObstacleShape::CYLINDER:
      return std::make_shared<fcl::Cylinderd>(d[0], d[1]);
    case ObstacleShape::CAPSULE:
      return std::make_shared<fcl::Capsuled>(d[0], d[1]);
  }
  throw std::invalid_argument("obstacle shape is unknown");
}

fcl::Transform3d toFcl(const Eigen::Isometry3d& pose) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = pose.linear();
  t.translation() = pose.translation();
  return t;
}

/// Closest point of segment [a, b] to x, as the parameter t in [0, 1].
double closestParameter(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& x) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 <= 0.0) return 0.0;
  return std::clamp((x - a).dot(ab) / len2, 0.0, 1.0);
}

/// A unit vector perpendicular to axis (any, deterministic).
Eigen::Vector3d perpendicular(const Eigen::Vector3d& axis) {
  const Eigen::Vector3d a = axis.norm() > 0.0 ? axis.normalized() : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d helper =
      std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return a.cross(helper).normalized();
}

/// One FCL distance query; returns FCL's value (-1 on overlap for the analytic sphere paths).
double fclDistance(const fcl::CollisionObjectd& body, const fcl::CollisionObjectd& obstacle,
                   Eigen::Vector3d* body_point, Eigen::Vector3d* obstacle_point) {
  fcl::DistanceRequestd request(true);
  fcl::DistanceResultd result;  // fresh: update() keeps the smaller of old and new
  fcl::distance(&body, &obstacle, request, result);
  *body_point = result.nearest_points[0];
  *obstacle_point = result.nearest_points[1];
  return result.min_distance;
}

/// Every field Obstacle::validate() checks is equal.
bool sameExceptId(const Obstacle& a, const Obstacle& b) {
  return a.shape == b.shape && a.dimensions == b.dimensions &&
         a.pose.matrix() == b.pose.matrix() && a.linear_velocity == b.linear_velocity &&
         a.angular_velocity == b.angular_velocity && a.reference_time == b.reference_time &&
         a.range_of_influence == b.range_of_influence;
}

}  // namespace

void closestPoints(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1, const Eigen::Vector3d& b0,
                   const Eigen::Vector3d& b1, Eigen::Vector3d* on_a, Eigen::Vector3d* on_b) {
  const Eigen::Vector3d d1 = a1 - a0, d2 = b1 - b0, r = a0 - b0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  if (a <= 1e-24 && e <= 1e-24) {
    // both points
  } else if (a <= 1e-24) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-24) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-24 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  *on_a = a0 + s * d1;
  *on_b = b0 + t * d2;
}

double segmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                       const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
  Eigen::Vector3d on_p, on_q;
  closestPoints(p0, p1, q0, q1, &on_p, &on_q);
  return (on_p - on_q).norm();
}

struct CollisionWorld::Impl {
  // Body capsules of the body radius and radius-0 "axis" capsules (the backbone polyline); the
  // latter measure penetration once the body capsules overlap an obstacle.
  std::vector<std::shared_ptr<fcl::Capsuled>> body_shapes;
  std::vector<std::shared_ptr<fcl::Capsuled>> axis_shapes;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> body;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> axis;

  struct Entry {
    Obstacle obstacle;
    double bounding_radius = 0.0;  // Obstacle::boundingRadius() [m]
    std::unique_ptr<fcl::CollisionObjectd> object;
  };
  std::vector<Entry> obstacles;
};

CollisionWorld::CollisionWorld(const Kinematics& kinematics, double body_radius)
    : kinematics_(&kinematics), body_radius_(body_radius), impl_(std::make_unique<Impl>()) {
  validation::requirePositive("avoidance.body_radius", body_radius);
  sample_points_ = kinematics.backboneSamples();
  samples_.assign(sample_points_.size(), Eigen::Vector3d::Zero());
  segment_boxes_.resize(kinematics.numSegments());
  const int capsules = static_cast<int>(sample_points_.size()) - 1;
  const double length = kinematics.parameters().segment_length;
  for (int k = 0; k < capsules; ++k) {
    const BackbonePoint& start = sample_points_[k];
    if ((start.segment + start.fraction) * length < body_radius) base_capsules_ = k + 1;
    impl_->body_shapes.push_back(std::make_shared<fcl::Capsuled>(body_radius, 1e-3));
    impl_->axis_shapes.push_back(std::make_shared<fcl::Capsuled>(0.0, 1e-3));
    impl_->body.push_back(std::make_unique<fcl::CollisionObjectd>(impl_->body_shapes.back()));
    impl_->axis.push_back(std::make_unique<fcl::CollisionObjectd>(impl_->axis_shapes.back()));
  }
}

CollisionWorld::~CollisionWorld() = default;

std::size_t CollisionWorld::numObstacles() const { return impl_->obstacles.size(); }
int CollisionWorld::numCapsules() const { return static_cast<int>(impl_->body.size()); }

void CollisionWorld::updateBody(const ChainState& chain) {
  if (chain.numSegments() != kinematics_->numSegments()) {
    throw std::invalid_argument(
        "collision body needs all " + std::to_string(kinematics_->numSegments()) +
        " segments, the chain holds " + std::to_string(chain.numSegments()));
  }
  for (std::size_t k = 0; k < sample_points_.size(); ++k) {
    samples_[k] = chain.position(sample_points_[k]);
  }
  bodyMoved();
}

void CollisionWorld::updateBody(const std::vector<Eigen::Vector3d>& samples) {
  validation::requireSize("collision body samples", static_cast<Eigen::Index>(samples.size()),
                          static_cast<Eigen::Index>(sample_points_.size()));
  for (std::size_t k = 0; k < samples.size(); ++k) {
    // The name is built only for the error: this runs for every pose of a look-ahead.
    if (!samples[k].allFinite()) {
      validation::requireFinite("collision body sample " + std::to_string(k), samples[k]);
    }
  }
  samples_ = samples;
  bodyMoved();
}

void CollisionWorld::bodyMoved() {
  placeSegmentBoxes();
  // The FCL capsules are moved when a query first needs them: most queries need one or two.
  capsule_placed_.assign(numCapsules(), false);
  body_set_ = true;
}

void CollisionWorld::placeCapsule(int k) const {
  if (capsule_placed_[k]) return;
  const Eigen::Vector3d& a = samples_[k];
  const Eigen::Vector3d& b = samples_[k + 1];
  const double length = (b - a).norm();
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.translation() = 0.5 * (a + b);
  if (length > 0.0) {
    t.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), (b - a) / length)
                     .toRotationMatrix();
  }
  // Arc lengths change with the tendons, so the capsules are resized, not only moved.
  impl_->body_shapes[k]->lz = length;
  impl_->axis_shapes[k]->lz = length;
  impl_->body_shapes[k]->computeLocalAABB();
  impl_->axis_shapes[k]->computeLocalAABB();
  impl_->body[k]->setTransform(t);
  impl_->axis[k]->setTransform(t);
  impl_->body[k]->computeAABB();
  impl_->axis[k]->computeAABB();
  capsule_placed_[k] = true;
}

void CollisionWorld::placeSegmentBoxes() {
  const int per_segment = kinematics_->parameters().samples_per_segment;
  for (std::size_t s = 0; s < segment_boxes_.size(); ++s) {
    // Segment s runs from sample s m (its base) to sample (s + 1) m.
    Eigen::AlignedBox3d& box = segment_boxes_[s];
    box.setEmpty();
    const std::size_t first = s * per_segment;
    for (std::size_t k = first; k <= first + per_segment; ++k) box.extend(samples_[k]);
  }
}

void CollisionWorld::setObstacles(const std::vector<Obstacle>& obstacles) {
  auto& entries = impl_->obstacles;
  // Each is checked before anything changes (FCL must not see a degenerate shape), unless it
  // equals the one already held in its place, which was; ids need not be unique here.
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    if (!(i < entries.size() && sameExceptId(entries[i].obstacle, obstacles[i]))) {
      obstacles[i].validate();
    }
  }
  entries.resize(obstacles.size());
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    Impl::Entry& e = entries[i];
    const Obstacle& o = obstacles[i];
    const bool same_geometry =
        e.object && e.obstacle.shape == o.shape && e.obstacle.dimensions == o.dimensions;
    const bool same_pose = same_geometry && e.obstacle.pose.matrix() == o.pose.matrix();
    if (!same_geometry) e.object = std::make_unique<fcl::CollisionObjectd>(makeGeometry(o));
    e.obstacle = o;
    e.bounding_radius = o.boundingRadius();
    if (!same_pose) {
      e.object->setTransform(toFcl(o.pose));
      e.object->computeAABB();
    }
  }
}

BodyDistance CollisionWorld::distance(std::size_t i) const {
  if (!body_set_) throw std::logic_error("CollisionWorld::distance() called before updateBody()");
  if (i >= impl_->obstacles.size()) {
    throw std::out_of_range("obstacle index " + std::to_string(i) +
                            " >= " + std::to_string(impl_->obstacles.size()));
  }
  const Impl::Entry& entry = impl_->obstacles[i];
  const Obstacle& obstacle = entry.obstacle;
  const Eigen::Vector3d centre = obstacle.pose.translation();
  const double bound = obstacle.boundingRadius();
  const int capsules = numCapsules();
  const int first = firstCapsule(obstacle);

  // Lower bounds from the obstacle's bounding sphere order the FCL queries and prune them: the
  // capsule closest to the centre is exact for a sphere, so one FCL call usually suffices.
  std::vector<double> lower(capsules, std::numeric_limits<double>::infinity());
  for (int k = first; k < capsules; ++k) lower[k] = axisDistance(k, centre) - bound - body_radius_;
  std::vector<int> order(capsules - first);
  std::iota(order.begin(), order.end(), first);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return lower[a] < lower[b]; });

  BodyDistance best;
  best.distance = std::numeric_limits<double>::infinity();
  best.capsule_index = first;
  bool overlap = false;
  for (int k : order) {
    if (lower[k] >= best.distance) break;
    Eigen::Vector3d pb, po;
    placeCapsule(k);
    const double d = fclDistance(*impl_->body[k], *entry.object, &pb, &po);
    if (d <= 0.0) {
      overlap = true;
      best.capsule_index = k;
      break;
    }
    if (d < best.distance) {
      best.distance = d;
      best.body_point = pb;
      best.obstacle_point = po;
      best.capsule_index = k;
    }
  }

  if (!overlap) {
    const Eigen::Vector3d gap = best.body_point - best.obstacle_point;
    // The nearest points define d rho / d p; below 1e-9 m their difference is numerical noise, so
    // the backbone direction is used instead (it is the same direction for convex shapes).
    const int k = best.capsule_index;
    const double t = closestParameter(samples_[k], samples_[k + 1], best.body_point);
    best.backbone_position = samples_[k] + t * (samples_[k + 1] - samples_[k]);
    if (gap.norm() > 1e-9) {
      best.normal = gap.normalized();
    } else {
      const Eigen::Vector3d out = best.backbone_position - best.body_point;
      best.normal =
          out.norm() > 0.0 ? out.normalized() : perpendicular(samples_[k + 1] - samples_[k]);
    }
  } else {
    // FCL gives -1 without points on overlap. Measure the backbone polyline (radius-0 capsules)
    // instead: body distance = axis distance - body radius (the capsules are its Minkowski sum).
    best.overlapping = true;
    double axis_best = std::numeric_limits<double>::infinity();
    bool axis_overlap = false;
    Eigen::Vector3d axis_point = Eigen::Vector3d::Zero();
    Eigen::Vector3d obstacle_point = Eigen::Vector3d::Zero();
    int axis_k = best.capsule_index;
    for (int k : order) {
      if (lower[k] + body_radius_ >= axis_best) break;
      Eigen::Vector3d pa, po;
      placeCapsule(k);
      const double d = fclDistance(*impl_->axis[k], *entry.object, &pa, &po);
      if (d <= 0.0) {
        axis_overlap = true;
        axis_k = k;
        break;
      }
      if (d < axis_best) {
        axis_best = d;
        axis_point = pa;
        obstacle_point = po;
        axis_k = k;
      }
    }
    best.capsule_index = axis_k;
    if (!axis_overlap && (axis_point - obstacle_point).norm() > 1e-9) {
      best.normal = (axis_point - obstacle_point).normalized();
      best.distance = std::min(axis_best - body_radius_, 0.0);
      best.backbone_position = axis_point;
      best.obstacle_point = obstacle_point;
    } else {
      // The obstacle reaches the backbone: push away from its core (the centre of a sphere, the
      // axis of a capsule, where the depth is exact, or the centre of the other shapes, for which
      // -body_radius is reported).
      best.reaches_backbone = true;
      Eigen::Vector3d core_a = centre, core_b = centre;
      if (obstacle.shape == ObstacleShape::CAPSULE) {
        const Eigen::Vector3d half = 0.5 * obstacle.dimensions[1] * obstacle.pose.linear().col(2);
        core_a = centre - half;
        core_b = centre + half;
      }
      int kc = first;
      double kc_gap = std::numeric_limits<double>::infinity();
      Eigen::Vector3d kc_core = centre;
      for (int k = first; k < capsules; ++k) {
        Eigen::Vector3d on_axis, on_core;
        closestPoints(samples_[k], samples_[k + 1], core_a, core_b, &on_axis, &on_core);
        const double gap = (on_axis - on_core).norm();
        if (gap < kc_gap) {
          kc_gap = gap;
          kc = k;
          best.backbone_position = on_axis;
          kc_core = on_core;
        }
      }
      best.capsule_index = kc;
      const Eigen::Vector3d& ac = samples_[kc];
      const Eigen::Vector3d& bc = samples_[kc + 1];
      const Eigen::Vector3d out = best.backbone_position - kc_core;
      best.normal = out.norm() > 1e-12 ? out.normalized() : perpendicular(bc - ac);
      if (obstacle.shape == ObstacleShape::SPHERE || obstacle.shape == ObstacleShape::CAPSULE) {
        best.distance = out.norm() - obstacle.dimensions[0] - body_radius_;
        best.obstacle_point = kc_core + obstacle.dimensions[0] * best.normal;
      } else {
        best.distance = -body_radius_;
        best.obstacle_point = best.backbone_position;
      }
    }
    best.body_point = best.backbone_position - body_radius_ * best.normal;
  }

  const int k = best.capsule_index;
  const double t = closestParameter(samples_[k], samples_[k + 1], best.backbone_position);
  const BackbonePoint start = sample_points_[k];
  const BackbonePoint end = sample_points_[k + 1];
  // Sample k + 1 is always inside the capsule's segment; sample k may be the previous segment's
  // tip.
  best.backbone_point.segment = end.segment;
  const double f0 = start.segment == end.segment ? start.fraction : 0.0;
  best.backbone_point.fraction = std::clamp(f0 + t * (end.fraction - f0), 0.0, 1.0);
  return best;
}

double CollisionWorld::distanceLowerBound(std::size_t i) const {
  if (!body_set_) {
    throw std::logic_error("CollisionWorld::distanceLowerBound() called before updateBody()");
  }
  if (i >= impl_->obstacles.size()) {
    throw std::out_of_range("obstacle index " + std::to_string(i) +
                            " >= " + std::to_string(impl_->obstacles.size()));
  }
  const Impl::Entry& entry = impl_->obstacles[i];
  // The capsule axes lie in the boxes, so no body point is nearer the centre than the boxes.
  const Eigen::Vector3d centre = entry.obstacle.pose.translation();
  double nearest = std::numeric_limits<double>::infinity();
  for (const Eigen::AlignedBox3d& box : segment_boxes_) {
    nearest = std::min(nearest, box.exteriorDistance(centre));
  }
  return nearest - entry.bounding_radius - body_radius_;
}

std::vector<BodyDistance> CollisionWorld::distances() const {
  std::vector<BodyDistance> all;
  all.reserve(numObstacles());
  for (std::size_t i = 0; i < numObstacles(); ++i) all.push_back(distance(i));
  return all;
}

double CollisionWorld::clearance(std::size_t i) const {
  // distance() reports a missing body or a bad index.
  if (body_set_ && i < impl_->obstacles.size() &&
      impl_->obstacles[i].obstacle.shape == ObstacleShape::SPHERE) {
    return sphereClearance(impl_->obstacles[i].obstacle);
  }
  return distance(i).distance;
}

double CollisionWorld::sphereClearance(const Obstacle& sphere) const {
  // A sphere's distance to a capsule is its centre's distance to the capsule's axis less both
  // radii, separated or not: what distance() gets from FCL and, on overlap, from the axis.
  const Eigen::Vector3d centre = sphere.pose.translation();
  const int per_segment = kinematics_->parameters().samples_per_segment;
  const int first = firstCapsule(sphere);
  const int segments = static_cast<int>(segment_boxes_.size());
  // A segment's axes lie in its box: segments are visited nearest box first, and one whose box
  // is no nearer than the nearest axis found (less a rounding slack) holds no nearer capsule.
  box_distances_.resize(segments);
  for (int s = 0; s < segments; ++s) {
    box_distances_[s] = (s + 1) * per_segment <= first
                            ? std::numeric_limits<double>::infinity()
                            : segment_boxes_[s].exteriorDistance(centre);
  }
  double nearest = std::numeric_limits<double>::infinity();
  for (int visited = 0; visited < segments; ++visited) {
    const auto next = std::min_element(box_distances_.begin(), box_distances_.end());
    if (!(*next < nearest + kBoxSlack)) break;
    const int s = static_cast<int>(next - box_distances_.begin());
    *next = std::numeric_limits<double>::infinity();
    for (int k = std::max(first, s * per_segment); k < (s + 1) * per_segment; ++k) {
      nearest = std::min(nearest, axisDistance(k, centre));
    }
  }
  return nearest - sphere.dimensions[0] - body_radius_;
}

int CollisionWorld::firstCapsule(const Obstacle& obstacle) const {
  // A plate under the base is not checked against the capsules that always touch it.
  return obstacle.touches_base ? std::min(base_capsules_, numCapsules() - 1) : 0;
}

double CollisionWorld::axisDistance(int k, const Eigen::Vector3d& point) const {
  const double t = closestParameter(samples_[k], samples_[k + 1], point);
  return (samples_[k] + t * (samples_[k + 1] - samples_[k]) - point).norm();
}

double CollisionWorld::minClearance() const {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < numObstacles(); ++i) best = std::min(best, clearance(i));
  return best;
}

}  // namespace continuum_navigation
