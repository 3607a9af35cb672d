#include "continuum_navigation/obstacle.hpp"

#include "continuum_navigation/validation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace continuum_navigation {

const char* shapeName(ObstacleShape shape) {
  switch (shape) {
    case ObstacleShape::SPHERE:
      return "sphere";
    case ObstacleShape::BOX:
      return "box";
    case ObstacleShape::CYLINDER:
      return "cylinder";
    case ObstacleShape::CAPSULE:
      return "capsule";
  }
  return "unknown";
}

ObstacleShape shapeFromCode(int code) {
  if (code < 0 || code > 3) {
    throw std::invalid_argument("obstacle shape code " + std::to_string(code) +
                                " is out of range: expected 0 (SPHERE), 1 (BOX), 2 (CYLINDER) or "
                                "3 (CAPSULE)");
  }
  return static_cast<ObstacleShape>(code);
}

ObstacleShape shapeFromName(const std::string& name) {
  for (int code = 0; code <= 3; ++code) {
    if (name == shapeName(static_cast<ObstacleShape>(code)))
      return static_cast<ObstacleShape>(code);
  }
  throw std::invalid_argument("obstacle shape '" + name +
                              "' is unknown: expected sphere, box, cylinder or capsule");
}

std::size_t dimensionCount(ObstacleShape shape) {
  switch (shape) {
    case ObstacleShape::SPHERE:
      return 1;
    case ObstacleShape::BOX:
      return 3;
    case ObstacleShape::CYLINDER:
    case ObstacleShape::CAPSULE:
      return 2;
  }
  return 0;
}

void Obstacle::validate() const {
  using namespace validation;
  // The messages are built only on failure: the controller validates every obstacle every step.
  const auto name = [this] { return "obstacle '" + id + "'"; };
  const int code = static_cast<int>(shape);
  shapeFromCode(code);
  if (dimensions.size() != dimensionCount(shape)) {
    throw std::invalid_argument(name() + " (" + shapeName(shape) + ") has " +
                                std::to_string(dimensions.size()) + " dimensions, expected " +
                                std::to_string(dimensionCount(shape)));
  }
  // Beyond the physical range below, FCL's GJK (Debian's build keeps its assertions) can abort
  // the process instead of answering: a box of 1e248 x 1e214 x 1e-65 m did.
  for (std::size_t k = 0; k < dimensions.size(); ++k) {
    // A capsule's cylindrical part may vanish (it is then a sphere); everything else is solid.
    const double min = shape == ObstacleShape::CAPSULE && k == 1 ? 0.0 : kMinObstacleSize;
    if (!(dimensions[k] >= min && dimensions[k] <= kMaxObstacleSize)) {
      requireInRange(name() + ".dimensions[" + std::to_string(k) + "]", dimensions[k], min,
                     kMaxObstacleSize);
    }
  }
  if (!pose.translation().allFinite()) {
    requireFinite(name() + ".pose.translation", pose.translation());
  }
  if (!(pose.translation().norm() <= kMaxObstacleDistance)) {
    throw std::invalid_argument(name() + ".pose.translation is " +
                                formatValue(pose.translation().norm()) +
                                " m from the origin, beyond " + formatValue(kMaxObstacleDistance) +
                                " m");
  }
  const Eigen::Matrix3d rotation = pose.linear();
  if (!rotation.allFinite()) requireFinite(name() + ".pose.rotation", rotation);
  const double orthogonality =
      (rotation * rotation.transpose() - Eigen::Matrix3d::Identity()).norm();
  if (!(orthogonality < 1e-6) || rotation.determinant() < 0.0) {
    throw std::invalid_argument(name() + ".pose.rotation is not a rotation (|R R^T - I| = " +
                                formatValue(orthogonality) + ")");
  }
  if (!linear_velocity.allFinite()) requireFinite(name() + ".linear_velocity", linear_velocity);
  if (!angular_velocity.allFinite()) requireFinite(name() + ".angular_velocity", angular_velocity);
  if (!(linear_velocity.norm() <= kMaxObstacleSpeed) ||
      !(angular_velocity.norm() <= kMaxObstacleSpeed)) {
    throw std::invalid_argument(name() + " moves at " + formatValue(linear_velocity.norm()) +
                                " m/s, " + formatValue(angular_velocity.norm()) +
                                " rad/s: beyond " + formatValue(kMaxObstacleSpeed));
  }
  if (range_of_influence != 0.0 &&
      !(range_of_influence >= kMinObstacleSize && range_of_influence <= kMaxObstacleSize)) {
    throw std::invalid_argument(name() + ".range_of_influence = " +
                                formatValue(range_of_influence) +
                                " m is out of range: expected 0 (the controller's rho0) or [" +
                                formatValue(kMinObstacleSize) + ", " +
                                formatValue(kMaxObstacleSize) + "]");
  }
  if (!std::isfinite(reference_time)) {
    throw std::invalid_argument(name() + ".reference_time = " + formatValue(reference_time) +
                                " is not finite");
  }
}

Eigen::Isometry3d Obstacle::poseAt(double t) const {
  const double tau = t - reference_time;
  Eigen::Isometry3d result = pose;
  result.translation() += tau * linear_velocity;
  const double angle = tau * angular_velocity.norm();
  if (angle != 0.0) {
    result.linear() =
        Eigen::AngleAxisd(angle, angular_velocity.normalized()).toRotationMatrix() * pose.linear();
  }
  return result;
}

Eigen::Vector3d Obstacle::velocityAt(const Eigen::Vector3d& point) const {
  return linear_velocity + angular_velocity.cross(point - pose.translation());
}

Obstacle Obstacle::at(double t) const {
  Obstacle moved = *this;
  moved.pose = poseAt(t);
  moved.reference_time = t;
  return moved;
}

std::vector<Obstacle> Obstacle::sweptVolume(double horizon) const {
  std::vector<Obstacle> pieces;
  sweptVolume(horizon, &pieces);
  return pieces;
}

void Obstacle::sweptVolume(double horizon, std::vector<Obstacle>* pieces) const {
  if (!std::isfinite(horizon) || horizon < 0.0) {
    throw std::invalid_argument("swept volume horizon = " + validation::formatValue(horizon) +
                                " is out of range: expected [0, inf)");
  }
  const Eigen::Vector3d travel = horizon * linear_velocity;
  // A sphere looks the same at any rotation.
  const bool rotates = shape != ObstacleShape::SPHERE && horizon * angular_velocity.norm() > 0.0;
  const double length = travel.norm();
  if (length == 0.0 && !rotates) {
    pieces->resize(1);
    pieces->front() = *this;
    return;
  }
  const Eigen::Vector3d start = pose.translation();
  if (!rotates && (shape == ObstacleShape::SPHERE || shape == ObstacleShape::CAPSULE)) {
    const Eigen::Vector3d axis =
        shape == ObstacleShape::SPHERE ? travel / length : Eigen::Vector3d(pose.linear().col(2));
    const bool along_axis =
        shape == ObstacleShape::SPHERE || travel.cross(axis).norm() <= 1e-12 * length;
    if (along_axis) {
      const double base_length = shape == ObstacleShape::SPHERE ? 0.0 : dimensions[1];
      const double radius = dimensions[0];
      pieces->resize(1);
      Obstacle& swept = pieces->front();
      swept = *this;
      swept.shape = ObstacleShape::CAPSULE;
      swept.dimensions.assign({radius, base_length + length});
      swept.pose = Eigen::Isometry3d::Identity();
      swept.pose.linear() =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
      swept.pose.translation() = start + 0.5 * travel;
      swept.angular_velocity.setZero();
      return;
    }
  }
  // Copies at evenly spaced instants; a rotating shape moves its far points by about
  // angle * bounding radius.
  const double bound = boundingRadius();
  const double motion = length + horizon * angular_velocity.norm() * bound;
  // Clamped before the conversion, which a fast obstacle's count would overflow (NaN: one).
  const double wanted = std::ceil(motion / std::max(bound, 1e-9));
  const int intervals = wanted >= 8.0 ? 8 : wanted >= 1.0 ? static_cast<int>(wanted) : 1;
  pieces->resize(intervals + 1);
  for (int k = 0; k <= intervals; ++k) {
    Obstacle& copy = (*pieces)[k];
    copy = at(reference_time + horizon * k / intervals);
    if (!id.empty()) copy.id = id + "/" + std::to_string(k);
  }
}

double Obstacle::boundingRadius() const {
  switch (shape) {
    case ObstacleShape::SPHERE:
      return dimensions.at(0);
    case ObstacleShape::BOX:
      return 0.5 * Eigen::Vector3d(dimensions.at(0), dimensions.at(1), dimensions.at(2)).norm();
    case ObstacleShape::CYLINDER:
      return std::hypot(dimensions.at(0), 0.5 * dimensions.at(1));
    case ObstacleShape::CAPSULE:
      return dimensions.at(0) + 0.5 * dimensions.at(1);
  }
  return 0.0;
}

Obstacle Obstacle::sphere(const std::string& id, double radius, const Eigen::Vector3d& centre,
                          const Eigen::Vector3d& velocity, double t0) {
  Obstacle o;
  o.id = id;
  o.shape = ObstacleShape::SPHERE;
  o.dimensions = {radius};
  o.pose = Eigen::Isometry3d::Identity();
  o.pose.translation() = centre;
  o.linear_velocity = velocity;
  o.reference_time = t0;
  return o;
}

void validateObstacles(const std::vector<Obstacle>& obstacles) {
  std::vector<const std::string*> ids;
  ids.reserve(obstacles.size());
  for (const Obstacle& o : obstacles) {
    o.validate();
    if (!o.id.empty()) ids.push_back(&o.id);
  }
  // Sorted, a repeated id is next to its twin.
  std::sort(ids.begin(), ids.end(),
            [](const std::string* a, const std::string* b) { return *a < *b; });
  const auto twin = std::adjacent_find(
      ids.begin(), ids.end(), [](const std::string* a, const std::string* b) { return *a == *b; });
  if (twin != ids.end()) {
    throw std::invalid_argument("obstacle id '" + **twin + "' is used twice");
  }
}

std::vector<Obstacle> obstaclesAt(const std::vector<Obstacle>& obstacles, double t) {
  std::vector<Obstacle> moved;
  obstaclesAt(obstacles, t, &moved);
  return moved;
}

namespace {
/// `to` = `from` moved to time t; assignment keeps to's storage of id and dimensions.
void moveInto(const Obstacle& from, double t, Obstacle* to) {
  *to = from;
  to->pose = from.poseAt(t);
  to->reference_time = t;
}
}  // namespace

void obstaclesAt(const std::vector<Obstacle>& obstacles, double t, std::vector<Obstacle>* moved) {
  moved->resize(obstacles.size());
  for (std::size_t i = 0; i < obstacles.size(); ++i) moveInto(obstacles[i], t, &(*moved)[i]);
}

void obstaclesAt(const std::vector<Obstacle>& obstacles, const std::vector<std::size_t>& indices,
                 double t, std::vector<Obstacle>* moved) {
  moved->resize(indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k) {
    moveInto(obstacles.at(indices[k]), t, &(*moved)[k]);
  }
}

}  // namespace continuum_navigation
