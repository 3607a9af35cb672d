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

TEST(Obstacle, MovingIntoAVectorEqualsMovingIntoANewOne) {
  Obstacle box;
  box.id = "a box with a name too long for a short string";
  box.shape = ObstacleShape::BOX;
  box.dimensions = {0.02, 0.04, 0.06};
  box.linear_velocity = {0.01, -0.02, 0.0};
  box.angular_velocity = {0.0, 0.3, 0.1};
  const std::vector<Obstacle> placed = {
      box, Obstacle::sphere("s", 0.01, {0.1, 0.0, 0.2}, {-0.02, 0.01, 0.0}, 1.0)};
  // Reused: longer and shorter than before, holding other obstacles.
  std::vector<Obstacle> moved(3, Obstacle::sphere("old", 0.5, {1.0, 1.0, 1.0}));
  for (const double t : {0.0, 2.5, -1.0}) {
    obstaclesAt(placed, t, &moved);
    const std::vector<Obstacle> fresh = obstaclesAt(placed, t);
    ASSERT_EQ(moved.size(), fresh.size());
    for (std::size_t i = 0; i < fresh.size(); ++i) {
      EXPECT_EQ(moved[i].id, fresh[i].id);
      EXPECT_EQ(moved[i].shape, fresh[i].shape);
      EXPECT_EQ(moved[i].dimensions, fresh[i].dimensions);
      EXPECT_EQ(moved[i].pose.matrix(), fresh[i].pose.matrix());
      EXPECT_EQ(moved[i].linear_velocity, fresh[i].linear_velocity);
      EXPECT_EQ(moved[i].angular_velocity, fresh[i].angular_velocity);
      EXPECT_EQ(moved[i].reference_time, t);
    }
  }
  obstaclesAt({}, 1.0, &moved);
  EXPECT_TRUE(moved.empty());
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
// A 2 cm cube moving at 3 cm/s along x.
Obstacle movingBox() {
  Obstacle box;
  box.id = "box";
  box.shape = ObstacleShape::BOX;
  box.dimensions = {0.02, 0.02, 0.02};
  box.linear_velocity = {0.03, 0.0, 0.0};
  return box;
}
}  // namespace

TEST(Obstacle, SweptVolumeOfASphereIsTheCapsuleAlongItsPath) {
  const Obstacle o = Obstacle::sphere("s", 0.01, {0.1, 0.0, 0.2}, {0.0, -0.02, 0.0}, 1.0);
  const std::vector<Obstacle> swept = o.sweptVolume(1.5);
  ASSERT_EQ(swept.size(), 1u);
  const Obstacle& c = swept[0];
  EXPECT_EQ(c.shape, ObstacleShape::CAPSULE);
  EXPECT_EQ(c.id, "s");
  EXPECT_DOUBLE_EQ(c.dimensions[0], 0.01);
  EXPECT_NEAR(c.dimensions[1], 0.03, 1e-15);  // 1.5 s at 2 cm/s
  // The axis runs from the centre now to the centre at t + 1.5 s.
  const Eigen::Vector3d axis = c.pose.linear().col(2);
  const Eigen::Vector3d a = c.pose.translation() - 0.015 * axis;
  const Eigen::Vector3d b = c.pose.translation() + 0.015 * axis;
  const Eigen::Vector3d later = o.poseAt(2.5).translation();
  EXPECT_LT(std::min((a - o.pose.translation()).norm() + (b - later).norm(),
                     (b - o.pose.translation()).norm() + (a - later).norm()),
            1e-12);
  EXPECT_NO_THROW(c.validate());
  // A capsule moving along its own axis sweeps a longer capsule.
  Obstacle rod = o;
  rod.shape = ObstacleShape::CAPSULE;
  rod.dimensions = {0.01, 0.04};
  rod.pose.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const std::vector<Obstacle> rod_swept = rod.sweptVolume(1.0);
  ASSERT_EQ(rod_swept.size(), 1u);
  EXPECT_NEAR(rod_swept[0].dimensions[1], 0.06, 1e-12);
}

TEST(Obstacle, SweptVolumeIntoKeptStorageIsTheSame) {
  // Pieces assigned into a vector that held other pieces (more, fewer, other shapes and ids)
  // equal the returned ones.
  Obstacle box = movingBox();
  const Obstacle sphere = Obstacle::sphere("s", 0.01, {0.1, 0.0, 0.2}, {0.0, -0.02, 0.0}, 1.0);
  const Obstacle resting = Obstacle::sphere("rest", 0.02, {0.0, 0.1, 0.0});
  std::vector<Obstacle> kept(5, box);
  const std::vector<const Obstacle*> sequence = {&sphere, &box, &resting, &sphere, &box};
  for (const Obstacle* o : sequence) {
    o->sweptVolume(1.0, &kept);
    const std::vector<Obstacle> returned = o->sweptVolume(1.0);
    ASSERT_EQ(kept.size(), returned.size()) << o->id;
    for (std::size_t k = 0; k < kept.size(); ++k) {
      EXPECT_EQ(kept[k].id, returned[k].id);
      EXPECT_EQ(kept[k].shape, returned[k].shape);
      EXPECT_EQ(kept[k].dimensions, returned[k].dimensions);
      EXPECT_TRUE(kept[k].pose.isApprox(returned[k].pose, 0.0)) << o->id << " " << k;
      EXPECT_EQ(kept[k].linear_velocity, returned[k].linear_velocity);
      EXPECT_EQ(kept[k].angular_velocity, returned[k].angular_velocity);
      EXPECT_EQ(kept[k].reference_time, returned[k].reference_time);
    }
  }
  EXPECT_THROW(sphere.sweptVolume(-1.0, &kept), std::invalid_argument);
}

TEST(Obstacle, SweptVolumeOfOtherShapesIsCoveredByCopies) {
  Obstacle box = movingBox();
  // 3 cm travel, bounding radius 1.73 cm: two intervals, three copies at 0, 1.5 and 3 cm.
  const std::vector<Obstacle> copies = box.sweptVolume(1.0);
  ASSERT_EQ(copies.size(), 3u);
  for (std::size_t k = 0; k < copies.size(); ++k) {
    EXPECT_EQ(copies[k].id, "box/" + std::to_string(k));
    EXPECT_NEAR(copies[k].pose.translation().x(), 0.015 * k, 1e-12);
  }
  EXPECT_NO_THROW(validateObstacles(copies));
  // A static obstacle or a zero horizon: the obstacle itself.
  box.linear_velocity.setZero();
  ASSERT_EQ(box.sweptVolume(2.0).size(), 1u);
  EXPECT_EQ(box.sweptVolume(2.0)[0].id, "box");
  const Obstacle s = Obstacle::sphere("s", 0.01, {0.0, 0.0, 0.0}, {0.1, 0.0, 0.0});
  EXPECT_EQ(s.sweptVolume(0.0)[0].shape, ObstacleShape::SPHERE);
  // A sphere that only spins sweeps nothing more than itself.
  Obstacle spinning = Obstacle::sphere("spin", 0.01, {0.1, 0.0, 0.2});
  spinning.angular_velocity = {0.0, 0.0, 2.0};
  const std::vector<Obstacle> spun = spinning.sweptVolume(1.0);
  ASSERT_EQ(spun.size(), 1u);
  EXPECT_EQ(spun[0].shape, ObstacleShape::SPHERE);
  EXPECT_NO_THROW(spun[0].validate());
  EXPECT_THROW(s.sweptVolume(-1.0), std::invalid_argument);
  EXPECT_THROW(s.sweptVolume(std::nan("")), std::invalid_argument);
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
