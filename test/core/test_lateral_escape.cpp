// Sideways escape: the push turned out of the path of an approaching obstacle, against closed
// forms (head-on, oblique, a path along z, a rotating obstacle).
#include "continuum_navigation/lateral_escape.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace continuum_navigation;
using lateral_escape::lateralNormal;

namespace {
/// A distance whose gradient d rho / d p is `normal` and whose nearest obstacle point is `point`.
BodyDistance distanceWith(const Eigen::Vector3d& normal,
                          const Eigen::Vector3d& point = Eigen::Vector3d::Zero()) {
  BodyDistance d;
  d.normal = normal;
  d.obstacle_point = point;
  return d;
}

Obstacle movingAt(const Eigen::Vector3d& velocity) {
  return Obstacle::sphere("s", 0.01, Eigen::Vector3d::Zero(), velocity);
}
}  // namespace

TEST(LateralEscape, HeadOnWithFullLateralTakesTheSideAcrossThePathAndZ) {
  // Along the path exactly: turned = n - n = 0, so the fixed side path x z = x x z = -y.
  const Eigen::Vector3d n = lateralNormal(movingAt({0.02, 0.0, 0.0}), distanceWith({1, 0, 0}), 1.0);
  EXPECT_LT((n - Eigen::Vector3d(0.0, -1.0, 0.0)).norm(), 1e-15);
}

TEST(LateralEscape, HeadOnAlongZTakesTheSideAcrossThePathAndX) {
  // path x z vanishes for a path along z: path x x = z x x = +y.
  const Eigen::Vector3d n = lateralNormal(movingAt({0.0, 0.0, 0.03}), distanceWith({0, 0, 1}), 1.0);
  EXPECT_LT((n - Eigen::Vector3d::UnitY()).norm(), 1e-15);
}

TEST(LateralEscape, HeadOnWithPartialLateralKeepsTheDirection) {
  // n - 0.5 n is still along n: there is no side to turn to.
  const Eigen::Vector3d n = lateralNormal(movingAt({0.02, 0.0, 0.0}), distanceWith({1, 0, 0}), 0.5);
  EXPECT_LT((n - Eigen::Vector3d::UnitX()).norm(), 1e-15);
}

TEST(LateralEscape, ObliqueApproachRemovesTheFractionAlongThePath) {
  // n = (cos a, sin a, 0), path +x: turned = ((1 - l) cos a, sin a, 0), normalised.
  const double a = 0.4, l = 0.3;
  const Eigen::Vector3d normal(std::cos(a), std::sin(a), 0.0);
  const Eigen::Vector3d n = lateralNormal(movingAt({0.05, 0.0, 0.0}), distanceWith(normal), l);
  const Eigen::Vector3d expected =
      Eigen::Vector3d((1.0 - l) * std::cos(a), std::sin(a), 0.0).normalized();
  EXPECT_LT((n - expected).norm(), 1e-15);
  EXPECT_NEAR(n.norm(), 1.0, 1e-15);
}

TEST(LateralEscape, StaticOrRecedingObstacleLeavesTheGradient) {
  const Eigen::Vector3d normal = Eigen::Vector3d(0.3, 0.4, 0.5).normalized();
  EXPECT_EQ(lateralNormal(movingAt(Eigen::Vector3d::Zero()), distanceWith(normal), 1.0), normal);
  EXPECT_EQ(lateralNormal(movingAt({-0.02, 0.0, 0.0}), distanceWith(normal), 1.0), normal);
  // Moving across the gradient (n . v = 0): not toward the body point either.
  EXPECT_EQ(lateralNormal(movingAt({0.0, 0.02, 0.0}), distanceWith({1, 0, 0}), 1.0),
            Eigen::Vector3d::UnitX());
}

TEST(LateralEscape, UsesTheVelocityOfTheNearestPointOfARotatingObstacle) {
  // Spinning about z at the origin: the point (0, 1, 0) moves at z x y = -x. With the gradient
  // (-0.6, 0.8, 0) and l = 1 the whole -x component goes: straight +y.
  Obstacle spinning = movingAt(Eigen::Vector3d::Zero());
  spinning.angular_velocity = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d n =
      lateralNormal(spinning, distanceWith({-0.6, 0.8, 0.0}, {0.0, 1.0, 0.0}), 1.0);
  EXPECT_LT((n - Eigen::Vector3d::UnitY()).norm(), 1e-15);
}
