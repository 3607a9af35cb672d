// Obstacles: constant-velocity motion and validation of shapes, dimensions and poses.
#include "continuum_navigation/obstacle.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace continuum_navigation;

TEST(Obstacle, MovesAtConstantVelocity) {
  const Obstacle o = Obstacle::sphere("s", 0.01, {0.1, 0.0, 0.2}, {-0.02, 0.01, 0.0}, 1.0);
  EXPECT_LT((o.poseAt(3.5).translation() - Eigen::Vector3d(0.05, 0.025, 0.2)).norm(), 1e-15);
  EXPECT_LT((o.poseAt(1.0).translation() - o.pose.translation()).norm(), 1e-15);
  const Obstacle later = o.at(2.0);
  EXPECT_DOUBLE_EQ(later.reference_time, 2.0);
  EXPECT_LT((later.poseAt(3.5).translation() - o.poseAt(3.5).translation()).norm(), 1e-15);
}

TEST(Obstacle, RotatesAtConstantAngularVelocity) {
  Obstacle o;
  o.shape = ObstacleShape::BOX;
  o.dimensions = {0.02, 0.04, 0.06};
  o.angular_velocity = {0.0, 0.0, M_PI / 2};  // quarter turn per second
  const Eigen::Matrix3d r = o.poseAt(1.0).linear();
  EXPECT_LT((r * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_NO_THROW(o.validate());
}

TEST(Obstacle, DimensionCountsFollowTheMessage) {
  EXPECT_EQ(dimensionCount(ObstacleShape::SPHERE), 1u);
  EXPECT_EQ(dimensionCount(ObstacleShape::BOX), 3u);
  EXPECT_EQ(dimensionCount(ObstacleShape::CYLINDER), 2u);
  EXPECT_EQ(dimensionCount(ObstacleShape::CAPSULE), 2u);
  EXPECT_EQ(shapeFromCode(3), ObstacleShape::CAPSULE);
  EXPECT_EQ(shapeFromName("cylinder"), ObstacleShape::CYLINDER);
  EXPECT_THROW(shapeFromCode(4), std::invalid_argument);
  EXPECT_THROW(shapeFromName("cone"), std::invalid_argument);
}

TEST(Obstacle, BoundingRadius) {
  Obstacle o;
  o.shape = ObstacleShape::CYLINDER;
  o.dimensions = {0.03, 0.08};
  EXPECT_DOUBLE_EQ(o.boundingRadius(), 0.05);
  o.shape = ObstacleShape::CAPSULE;
  EXPECT_DOUBLE_EQ(o.boundingRadius(), 0.07);
}

namespace {
void expectRejected(const Obstacle& o, const std::string& fragment) {
  try {
    o.validate();
    FAIL() << "accepted an invalid obstacle, expected an error containing '" << fragment << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(Obstacle, RejectsBadDimensionsAndPoses) {
  Obstacle o = Obstacle::sphere("ball", 0.01, Eigen::Vector3d::Zero());
  EXPECT_NO_THROW(o.validate());
  Obstacle bad = o;
  bad.dimensions = {0.01, 0.02};
  expectRejected(bad, "obstacle 'ball' (sphere) has 2 dimensions, expected 1");
  bad.dimensions = {-0.01};
  expectRejected(bad, "'obstacle 'ball'.dimensions[0]' = -0.01");
  bad.dimensions = {std::nan("")};
  expectRejected(bad, "dimensions[0]' = nan");
  bad = o;
  bad.shape = ObstacleShape::BOX;
  bad.dimensions = {0.01, 0.0, 0.01};
  expectRejected(bad, "dimensions[1]' = 0");
  bad = o;
  bad.shape = ObstacleShape::CAPSULE;
  bad.dimensions = {0.01, 0.0};  // a capsule without cylinder part is a sphere: fine
  EXPECT_NO_THROW(bad.validate());
  bad = o;
  bad.pose.translation().x() = std::nan("");
  expectRejected(bad, "pose.translation[0] = nan");
  bad = o;
  bad.pose.linear() *= 2.0;
  expectRejected(bad, "is not a rotation");
  bad = o;
  bad.linear_velocity.z() = INFINITY;
  expectRejected(bad, "linear_velocity[2] = inf");
  bad = o;
  bad.shape = static_cast<ObstacleShape>(9);
  expectRejected(bad, "shape code 9");
}

TEST(Obstacle, RejectsDuplicateIds) {
  const std::vector<Obstacle> obstacles = {Obstacle::sphere("a", 0.01, Eigen::Vector3d::Zero()),
                                           Obstacle::sphere("a", 0.02, Eigen::Vector3d::Ones())};
  EXPECT_THROW(validateObstacles(obstacles), std::invalid_argument);
  EXPECT_EQ(obstaclesAt(obstacles, 1.0).size(), 2u);
}
