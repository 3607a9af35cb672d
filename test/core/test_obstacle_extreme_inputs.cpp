// Obstacles: velocities that are finite but absurdly fast (the inputs the message fuzz target of
// test/fuzz found) still give the swept volume its documented pieces.
#include "continuum_navigation/obstacle.hpp"

#include <gtest/gtest.h>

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
