// Obstacles kept between control steps: which ones near() keeps (bounding sphere, travel over
// the interval, own range of influence, margin), what set() rejects, and the controller's step
// on a scene against its step on the whole list, in a closed loop with pinned escapes.
#include "continuum_navigation/obstacle_scene.hpp"

#include "continuum_navigation/avoidance_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

using namespace continuum_navigation;

namespace {
/// The backbone boxes of the straight arm: the z axis from 0 to 0.36 m, one box per segment.
std::vector<Eigen::AlignedBox3d> straightArm() {
  std::vector<Eigen::AlignedBox3d> boxes;
  for (int s = 0; s < 3; ++s) {
    boxes.emplace_back(Eigen::Vector3d(0.0, 0.0, 0.12 * s),
                       Eigen::Vector3d(0.0, 0.0, 0.12 * (s + 1)));
  }
  return boxes;
}

std::vector<std::size_t> nearOf(const ObstacleScene& scene, double time, double sweep) {
  std::vector<std::size_t> indices;
  scene.near(straightArm(), time, sweep, /*body_radius=*/0.015, /*rho0=*/0.07,
             /*margin=*/0.0, &indices);
  return indices;
}
}  // namespace

TEST(ObstacleScene, NearKeepsWhatMayComeWithinReach) {
  // A 1 cm sphere at x from the backbone: its reach is rho0 + body radius + its radius = 0.095 m.
  const ObstacleScene scene({
      Obstacle::sphere("inside reach", 0.01, {0.0949, 0.0, 0.1}),
      Obstacle::sphere("beyond reach", 0.01, {0.0951, 0.0, 0.1}),
      // 0.2 m beyond its reach, 0.1 m/s toward the arm from t = 0: in reach from t = 2 s.
      Obstacle::sphere("approaching", 0.01, {0.295, 0.0, 0.1}, {-0.1, 0.0, 0.0}),
  });
  EXPECT_EQ(nearOf(scene, 0.0, 0.0), (std::vector<std::size_t>{0}));
  EXPECT_EQ(nearOf(scene, 1.9, 0.0), (std::vector<std::size_t>{0}));
  EXPECT_EQ(nearOf(scene, 2.1, 0.0), (std::vector<std::size_t>{0, 2}));
  // With a sweep the interval counts: [1.5, 2.1] s reaches it.
  EXPECT_EQ(nearOf(scene, 1.5, 0.6), (std::vector<std::size_t>{0, 2}));
  // Travel is counted both ways from its reference time: before t = 0 it was nearer the base's
  // side only in the bound, which is conservative.
  EXPECT_EQ(nearOf(scene, -2.1, 0.0), (std::vector<std::size_t>{0, 2}));

  // Its own range of influence, beyond rho0, and the margin widen the reach.
  Obstacle wide = Obstacle::sphere("wide", 0.01, {0.0951, 0.0, 0.1});
  wide.range_of_influence = 0.08;
  const ObstacleScene own({wide});
  EXPECT_EQ(nearOf(own, 0.0, 0.0), (std::vector<std::size_t>{0}));
  std::vector<std::size_t> indices;
  scene.near(straightArm(), 0.0, 0.0, 0.015, 0.07, 0.001, &indices);
  EXPECT_EQ(indices, (std::vector<std::size_t>{0, 1}));
  // A box's bounding sphere is about its origin: half its diagonal.
  Obstacle box;
  box.id = "box";
  box.shape = ObstacleShape::BOX;
  box.dimensions = {0.02, 0.02, 0.02};  // bounding radius sqrt(3) 0.01
  box.pose.translation() = Eigen::Vector3d(0.085 + std::sqrt(3.0) * 0.01 - 1e-4, 0.0, 0.1);
  EXPECT_EQ(nearOf(ObstacleScene({box}), 0.0, 0.0), (std::vector<std::size_t>{0}));
  box.pose.translation().x() += 2e-4;
  EXPECT_TRUE(nearOf(ObstacleScene({box}), 0.0, 0.0).empty());
  // A bent arm: up z, then along x. In the corner of the box around both segments, 0.12 m from
  // each segment's own box, an obstacle is beyond reach.
  const std::vector<Eigen::AlignedBox3d> bent = {
      Eigen::AlignedBox3d(Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, 0.12)),
      Eigen::AlignedBox3d(Eigen::Vector3d(0.0, 0.0, 0.12), Eigen::Vector3d(0.12, 0.0, 0.12))};
  const ObstacleScene corner({Obstacle::sphere("corner", 0.01, {0.12, 0.0, 0.0})});
  corner.near(bent, 0.0, 0.0, 0.015, 0.07, 0.0, &indices);
  EXPECT_TRUE(indices.empty());
  corner.near(bent, 0.0, 0.0, 0.015, 0.07, 0.03, &indices);  // a margin that brings it in
  EXPECT_EQ(indices, (std::vector<std::size_t>{0}));
}

TEST(ObstacleScene, SetValidatesAndKeepsTheSceneOnError) {
  ObstacleScene scene;
  EXPECT_EQ(scene.size(), 0u);
  const std::uint64_t empty = scene.version();
  scene.set({Obstacle::sphere("a", 0.01, {0.1, 0.0, 0.1})});
  EXPECT_GT(scene.version(), empty);
  const std::uint64_t one = scene.version();
  try {
    scene.set({Obstacle::sphere("b", 0.01, {0.1, 0.0, 0.1}),
               Obstacle::sphere("b", 0.01, {0.2, 0.0, 0.1})});
    FAIL() << "a repeated id was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'b' is used twice"), std::string::npos) << e.what();
  }
  Obstacle flat = Obstacle::sphere("flat", 0.01, {0.1, 0.0, 0.1});
  flat.dimensions = {-0.01};
  EXPECT_THROW(scene.set({flat}), std::invalid_argument);
  EXPECT_EQ(scene.version(), one);
  ASSERT_EQ(scene.size(), 1u);
  EXPECT_EQ(scene.obstacles()[0].id, "a");
  // Versions are unique across scenes: a controller that checked one does not take another
  // (at the same address, or set with the same count of set() calls) for it.
  const ObstacleScene other(scene.obstacles());
  EXPECT_NE(other.version(), scene.version());
}

namespace {
/// Three spheres that pin the arm's push (the controller's escape test), four that pass 5-8 cm
/// from the backbone (in and out of reach during the loop), and `far` obstacles of every shape
/// 0.6-1 m from the base, a third of them moving at up to 1 cm/s, every fourth without an id.
std::vector<Obstacle> crowdedScene(int far) {
  std::vector<Obstacle> obstacles = {
      Obstacle::sphere("o0", 0.01, {-0.025391, -0.040542, 0.096727},
                       {-0.018279, -0.020371, 0.00782}),
      Obstacle::sphere("o1", 0.01, {0.030597, 0.006186, 0.042781},
                       {-0.028184, 0.000356, 0.005549}),
      Obstacle::sphere("o2", 0.01, {0.005860, 0.010571, 0.236112},
                       {-0.018801, 0.005126, 0.001578})};
  for (int i = 0; i < 4; ++i) {
    // Crossing its closest point at t = 1 + 0.5 i s, 5 + i cm from the z axis at z = 0.08 i.
    const double angle = 1.7 * i;
    const Eigen::Vector3d side(std::cos(angle), std::sin(angle), 0.0);
    const Eigen::Vector3d along(-side.y(), side.x(), 0.0);
    const Eigen::Vector3d closest =
        (0.05 + 0.01 * i) * side + Eigen::Vector3d(0.0, 0.0, 0.08 * (i + 1));
    const double crossing = 1.0 + 0.5 * i, speed = 0.1;
    obstacles.push_back(Obstacle::sphere("passing" + std::to_string(i), 0.01,
                                         closest - crossing * speed * along, speed * along));
  }
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), range(0.6, 1.0);
  for (int i = 0; i < far; ++i) {
    Obstacle o;
    o.id = i % 4 == 0 ? "" : "far" + std::to_string(i);
    o.shape = static_cast<ObstacleShape>(i % 4);
    o.dimensions = o.shape == ObstacleShape::SPHERE ? std::vector<double>{0.02}
                   : o.shape == ObstacleShape::BOX  ? std::vector<double>{0.03, 0.02, 0.05}
                                                    : std::vector<double>{0.01, 0.04};
    const Eigen::Vector3d direction = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
    o.pose.translation() = range(rng) * direction;
    if (i % 3 == 0) o.linear_velocity = 0.01 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    obstacles.push_back(o);
  }
  return obstacles;
}
}  // namespace

TEST(ObstacleScene, TheControllerCommandsAsWithTheWholeList) {
  // A closed loop on the model (the estimate is the state): the step on the kept scene gives the
  // command of the step on every obstacle moved to the step's time, bit for bit, through the
  // pinned poses and their escapes, and measures only obstacles the list step measures too.
  const Kinematics kinematics{ManipulatorParameters{}};
  const std::vector<Obstacle> obstacles = crowdedScene(60);
  const ObstacleScene scene(obstacles);
  const AvoidanceParameters p;  // the default: qp, look-ahead, escape search
  AvoidanceController with_list(kinematics, p), with_scene(kinematics, p);
  Eigen::VectorXd q(9);
  q << 0.03002, -0.03009, -0.03005, -0.03007, 0.03006, 0.03010, 0.01582, 0.03010, 0.03008;
  const Eigen::Vector3d target(0.021539, 0.021368, 0.352002);
  const Eigen::Vector3d still = Eigen::Vector3d::Zero();
  const double dt = kinematics.parameters().dt;
  std::vector<Obstacle> moved;
  int searched = 0, left_out = 0;
  for (int k = 0; k < 160; ++k) {
    const double t = k * dt;
    obstaclesAt(obstacles, t, &moved);
    AvoidanceDiagnostics list_diag, scene_diag;
    const Eigen::VectorXd u_list = with_list.step(q, Eigen::MatrixXd(), Eigen::VectorXd(), 0.027,
                                                  target, still, moved, &list_diag);
    const Eigen::VectorXd u_scene = with_scene.step(q, Eigen::MatrixXd(), Eigen::VectorXd(), 0.027,
                                                    target, still, scene, t, &scene_diag);
    ASSERT_EQ(u_list, u_scene) << "step " << k;
    EXPECT_EQ(list_diag.escape_searched, scene_diag.escape_searched) << "step " << k;
    ASSERT_EQ(scene_diag.scene_indices.size(), scene_diag.obstacles.size());
    EXPECT_EQ(scene_diag.scene_left_out + scene_diag.obstacles.size(), obstacles.size());
    std::vector<bool> kept(obstacles.size(), false);
    for (std::size_t e = 0; e < scene_diag.obstacles.size(); ++e) {
      const std::size_t i = scene_diag.scene_indices[e];
      kept[i] = true;
      EXPECT_EQ(scene_diag.obstacles[e].id, obstacles[i].id);
      EXPECT_EQ(scene_diag.obstacles[e].rho, list_diag.obstacles[i].rho) << "step " << k;
    }
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      if (!kept[i]) {
        EXPECT_TRUE(list_diag.obstacles[i].culled) << "step " << k << ", " << i;
      }
    }
    if (scene_diag.escape_searched) ++searched;
    left_out += static_cast<int>(scene_diag.scene_left_out);
    q = potential_field::limitCommand(q, u_scene, p) * dt + q;
  }
  EXPECT_GT(searched, 0);               // the escape search ran on the scene's reachable part
  EXPECT_GT(left_out, 160 * 50);        // most far obstacles were never measured
}

TEST(ObstacleScene, TheControllerChecksItsOwnLimitsOncePerVersion) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceController controller(kinematics, AvoidanceParameters{});
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  const Eigen::Vector3d target(0.0, 0.0, 0.35), still = Eigen::Vector3d::Zero();
  // A far obstacle whose own range of influence is below min_distance: no push could come of it,
  // so the scene is refused although the obstacle is never near.
  Obstacle narrow = Obstacle::sphere("narrow", 0.01, {0.8, 0.0, 0.1});
  narrow.range_of_influence = 0.5 * AvoidanceParameters{}.min_distance;
  ObstacleScene scene({narrow});
  try {
    controller.step(q, Eigen::MatrixXd(), Eigen::VectorXd(), 0.0, target, still, scene, 0.0);
    FAIL() << "a range of influence below min_distance was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'narrow'.range_of_influence"), std::string::npos)
        << e.what();
  }
  narrow.range_of_influence = 0.0;
  scene.set({narrow});
  AvoidanceDiagnostics diag;
  EXPECT_NO_THROW(controller.step(q, Eigen::MatrixXd(), Eigen::VectorXd(), 0.0, target, still,
                                  scene, 0.0, &diag));
  EXPECT_TRUE(diag.obstacles.empty());
  EXPECT_EQ(diag.scene_left_out, 1u);
  EXPECT_THROW(controller.step(q, Eigen::MatrixXd(), Eigen::VectorXd(), 0.0, target, still, scene,
                               std::nan("")),
               std::invalid_argument);
  // Two segments estimated: no body, nothing measured, everything left out.
  controller.step(q.head(6), Eigen::MatrixXd(), Eigen::VectorXd(), 0.0, target, still, scene, 0.0,
                  &diag);
  EXPECT_TRUE(diag.obstacles.empty());
  EXPECT_EQ(diag.scene_left_out, 1u);
}
