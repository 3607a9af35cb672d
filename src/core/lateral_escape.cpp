#include "continuum_navigation/lateral_escape.hpp"

namespace continuum_navigation {
namespace lateral_escape {

namespace {
/// Below this length the turned normal is the zero vector up to rounding (the body point lies on
/// the path and lateral = 1): its direction is noise, so a fixed side is taken instead.
constexpr double kOnPathNorm = 1e-9;
/// Below this length path x z vanishes (a path along world z): x is used for the side instead.
constexpr double kAlongZNorm = 1e-6;

/// The side perpendicular to the path and to world z (then x): a fixed choice, so that it does
/// not flip from one step to the next.
Eigen::Vector3d fixedSide(const Eigen::Vector3d& along) {
  Eigen::Vector3d side = along.cross(Eigen::Vector3d::UnitZ());
  if (side.norm() < kAlongZNorm) side = along.cross(Eigen::Vector3d::UnitX());
  return side.normalized();
}
}  // namespace

Eigen::Vector3d lateralNormal(const Obstacle& obstacle, const BodyDistance& d, double lateral) {
  // Velocity of the obstacle's nearest point; the push is only turned when the obstacle comes
  // toward the body point (n . v > 0: the point is ahead of it on its path).
  const Eigen::Vector3d v = obstacle.velocityAt(d.obstacle_point);
  const double speed = v.norm();
  if (!(speed > 0.0)) return d.normal;
  const Eigen::Vector3d along = v / speed;
  const double ahead = d.normal.dot(along);
  if (ahead <= 0.0) return d.normal;
  const Eigen::Vector3d turned = d.normal - lateral * ahead * along;
  const double norm = turned.norm();
  // Exactly on the path with lateral = 1: no side is preferred by the geometry.
  if (norm < kOnPathNorm) return fixedSide(along);
  return turned / norm;
}

}  // namespace lateral_escape
}  // namespace continuum_navigation
