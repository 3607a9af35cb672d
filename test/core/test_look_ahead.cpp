// Look-ahead: rho to the volume an obstacle sweeps over the horizon, on a straight arm (closed
// forms) and, for several obstacles, equal to the distance to that obstacle's own swept pieces.
#include "continuum_navigation/look_ahead.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

using namespace continuum_navigation;

namespace {
constexpr double kBodyRadius = 0.015;  // [m]
constexpr double kRadius = 0.01;       // of the spheres [m]
constexpr double kHeight = 0.174;      // on segment 2 of the straight arm [m]

/// The straight arm (state 0) along z in a collision world.
struct StraightArm {
  StraightArm() : chain(kinematics, Eigen::VectorXd::Zero(9)), world(kinematics, kBodyRadius) {
    world.updateBody(chain);
  }
  Kinematics kinematics{ManipulatorParameters{}};
  ChainState chain;
  CollisionWorld world;
};

/// rho from the arm to a sphere at x on the x axis (at kHeight), moving at vx, with horizon h.
double rhoToSphere(double x, double vx, double h) {
  StraightArm arm;
  LookAhead look_ahead(h);
  look_ahead.setObstacles({Obstacle::sphere("s", kRadius, {x, 0.0, kHeight}, {vx, 0.0, 0.0})},
                          &arm.world);
  return look_ahead.distance(arm.world, 0).distance;
}

Obstacle movingBox(const std::string& id, const Eigen::Vector3d& centre,
                   const Eigen::Vector3d& velocity) {
  Obstacle box;
  box.id = id;
  box.shape = ObstacleShape::BOX;
  box.dimensions = {0.02, 0.03, 0.02};
  box.pose.translation() = centre;
  box.linear_velocity = velocity;
  box.angular_velocity = Eigen::Vector3d(0.0, 0.0, 0.5);
  return box;
}
}  // namespace

TEST(LookAhead, ApproachingSphereIsMeasuredAtTheEndOfItsPath) {
  // From x = 0.1 m at -0.1 m/s for 0.5 s: the swept capsule reaches x = 0.05 m.
  EXPECT_NEAR(rhoToSphere(0.1, -0.1, 0.5), 0.05 - kRadius - kBodyRadius, 1e-9);
  // Without look-ahead: where it is now.
  EXPECT_NEAR(rhoToSphere(0.1, -0.1, 0.0), 0.1 - kRadius - kBodyRadius, 1e-9);
}

TEST(LookAhead, RecedingSphereIsMeasuredWhereItIsNow) {
  EXPECT_NEAR(rhoToSphere(0.1, 0.1, 0.5), 0.1 - kRadius - kBodyRadius, 1e-9);
}

TEST(LookAhead, GradientPointsAwayFromTheSweptVolume) {
  StraightArm arm;
  LookAhead look_ahead(0.5);
  look_ahead.setObstacles({Obstacle::sphere("s", kRadius, {0.1, 0.0, kHeight}, {-0.1, 0, 0})},
                          &arm.world);
  const BodyDistance d = look_ahead.distance(arm.world, 0);
  EXPECT_LT((d.normal + Eigen::Vector3d::UnitX()).norm(), 1e-6);
  EXPECT_NEAR(d.obstacle_point.x(), 0.05 - kRadius, 1e-9);
}

TEST(LookAhead, EachObstacleIsMeasuredToItsOwnSweptPieces) {
  // A static sphere, a rotating box (swept as several copies) and a moving sphere.
  const std::vector<Obstacle> obstacles = {
      Obstacle::sphere("still", kRadius, {-0.06, 0.0, 0.1}),
      movingBox("box", {0.0, 0.09, 0.2}, {0.0, -0.08, 0.0}),
      Obstacle::sphere("coming", kRadius, {0.08, 0.08, 0.25}, {-0.05, -0.05, 0.0})};
  const double h = 0.6;
  StraightArm arm;
  LookAhead look_ahead(h);
  look_ahead.setObstacles(obstacles, &arm.world);
  std::size_t pieces = 0;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    // The reference: a world with only this obstacle's pieces.
    const std::vector<Obstacle> own = obstacles[i].sweptVolume(h);
    pieces += own.size();
    StraightArm alone;
    alone.world.setObstacles(own);
    double expected = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < own.size(); ++k) {
      expected = std::min(expected, alone.world.distance(k).distance);
    }
    EXPECT_EQ(look_ahead.distance(arm.world, i).distance, expected) << obstacles[i].id;
  }
  EXPECT_GT(pieces, obstacles.size() + 1);  // the box is swept as several copies
  EXPECT_EQ(arm.world.numObstacles(), pieces);
  // The look-ahead brings the moving obstacles closer, and leaves the static one alone.
  StraightArm now;
  now.world.setObstacles(obstacles);
  EXPECT_EQ(look_ahead.distance(arm.world, 0).distance, now.world.distance(0).distance);
  EXPECT_LT(look_ahead.distance(arm.world, 1).distance, now.world.distance(1).distance);
  EXPECT_LT(look_ahead.distance(arm.world, 2).distance, now.world.distance(2).distance);
}
