// Obstacles: velocities that are finite but absurdly fast (the inputs the message fuzz target of
// test/fuzz found) still give the swept volume its documented pieces; obstacles outside the
// physical range are refused before they reach FCL.
#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/obstacle.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace continuum_navigation;

TEST(ObstacleExtremeInputs, FastObstacleSweepsAtMostNineCopies) {
  // The fuzzer's capsule moved at 5e120 m/s across its axis: the number of intervals overflowed
  // an int (undefined; on x86 it became one interval, two copies, the path between them missed).
  Obstacle capsule;
  capsule.id = "capsule";
  capsule.shape = ObstacleShape::CAPSULE;
  capsule.dimensions = {0.01, 0.04};
  capsule.pose.translation() = Eigen::Vector3d(0.0, -0.06, 0.25);
  capsule.linear_velocity = Eigen::Vector3d(-5.164499756173817e+120, 0.0, 0.02);
  const std::vector<Obstacle> pieces = capsule.sweptVolume(0.5);
  ASSERT_EQ(pieces.size(), 9u);
  EXPECT_EQ(pieces.front().id, "capsule/0");
  EXPECT_EQ(pieces.back().id, "capsule/8");
}

TEST(ObstacleExtremeInputs, SweepJustBeyondTheCapStillHasNineCopies) {
  // A box moving 2^31 of its bounding radii in the horizon: the first count an int cannot hold.
  Obstacle box;
  box.shape = ObstacleShape::BOX;
  box.dimensions = {0.02, 0.02, 0.02};
  box.linear_velocity = Eigen::Vector3d(2.2e9 * box.boundingRadius(), 0.0, 0.0);
  EXPECT_EQ(box.sweptVolume(1.0).size(), 9u);
  // And a slow one keeps its finer count: a quarter of its radius, one interval, two copies.
  box.linear_velocity = Eigen::Vector3d(0.25 * box.boundingRadius(), 0.0, 0.0);
  EXPECT_EQ(box.sweptVolume(1.0).size(), 2u);
}

TEST(ObstacleExtremeInputs, AbsurdObstaclesAreRefusedNotPassedToFcl) {
  // The fuzzer's box of 1e248 x 1e214 x 9e-66 m made FCL's GJK assert ("A is not in region 1")
  // and abort the controller; outside the physical range an obstacle is now refused.
  const Kinematics kin{ManipulatorParameters{}};
  CollisionWorld world(kin, 0.015);
  world.updateBody(kin.evaluate(Eigen::VectorXd::Zero(9)));
  Obstacle box;
  box.id = "box";
  box.shape = ObstacleShape::BOX;
  box.dimensions = {1.0993429005775946e+248, 1.1723388130090978e+214, 9.0312353315654138e-66};
  box.pose.translation() = Eigen::Vector3d(0.1, 0.0, 0.2);
  EXPECT_THROW(world.setObstacles({box}), std::invalid_argument);
  box.dimensions = {0.1, 0.1, 1e-7};
  EXPECT_THROW(box.validate(), std::invalid_argument);
  box.dimensions = {0.1, 0.1, 0.1};
  box.pose.translation() = Eigen::Vector3d(2e4, 0.0, 0.0);
  EXPECT_THROW(box.validate(), std::invalid_argument);
  box.pose.translation() = Eigen::Vector3d(0.1, 0.0, 0.2);
  box.linear_velocity = Eigen::Vector3d(0.0, 2e3, 0.0);
  EXPECT_THROW(box.validate(), std::invalid_argument);
  // At the edges of the range: accepted, and FCL answers.
  box.linear_velocity = Eigen::Vector3d(0.0, 1e3, 0.0);
  box.dimensions = {kMaxObstacleSize, kMaxObstacleSize, kMinObstacleSize};
  box.pose.translation() = Eigen::Vector3d(0.0, 0.0, -0.5);
  world.setObstacles({box});
  EXPECT_TRUE(std::isfinite(world.distance(0).distance));
}
