// Obstacles inside the estimated body: an obstacle that reaches the backbone as it is now, found
// from the controller's distances without the look-ahead, and measured again as it is now when
// only the volume it sweeps was measured; one that got there while it was within rho0 is a
// collision under way, not inside.
#include "continuum_navigation/inside_obstacles.hpp"

#include "continuum_navigation/look_ahead.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

using namespace continuum_navigation;

namespace {
constexpr double kBody = 0.015;
constexpr double kRho0 = 0.07;

/// The straight arm (backbone on z from 0 to 0.36 m) and what the controller measures.
struct Fixture {
  Kinematics kinematics{ManipulatorParameters{}};
  ChainState chain{kinematics, Eigen::VectorXd::Zero(9)};
  CollisionWorld world{kinematics, kBody};
  InsideObstacles inside{kinematics, kBody, kRho0};

  /// One step's flags with the controller's distances over look-ahead `horizon` [s]; indices:
  /// what follows an obstacle without an id (InsideObstacles::find).
  std::vector<bool> find(const std::vector<Obstacle>& obstacles, double horizon,
                         const std::vector<std::size_t>* indices = nullptr) {
    LookAhead look_ahead(horizon);
    world.updateBody(chain);
    look_ahead.setObstacles(obstacles, &world);
    std::vector<BodyDistance> measured;
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      measured.push_back(look_ahead.distance(world, i));
    }
    return inside.find(chain, obstacles, measured, !(horizon > 0.0), indices);
  }
};
}  // namespace

TEST(InsideObstacles, AnObstacleReachingTheBackboneIsInside) {
  Fixture f;
  Obstacle box;
  box.id = "box";
  box.shape = ObstacleShape::BOX;
  box.dimensions = {20.0, 20.0, 20.0};
  const std::vector<Obstacle> obstacles = {
      Obstacle::sphere("on the backbone", 0.01, {0.0, 0.0, 0.18}),
      Obstacle::sphere("shallow", 0.01, {0.02, 0.0, 0.18}),  // 5 mm into the body
      Obstacle::sphere("apart", 0.01, {0.05, 0.0, 0.18}),
      Obstacle::sphere("containing the arm", 10.0, {0.1, 0.2, 0.3}),
      box};
  for (const double horizon : {0.0, 0.5}) {  // static obstacles: the same either way
    f.inside.reset();
    for (int step = 0; step < 3; ++step) {  // and in every step while they stay
      EXPECT_EQ(f.find(obstacles, horizon), std::vector<bool>({true, false, false, true, true}))
          << horizon << " " << step;
    }
  }
}

TEST(InsideObstacles, AnObstacleReachingTheBackboneWhileRepelledIsACollisionUnderWay) {
  // A sphere approaching the straight arm along -x, its centre at x: within rho0 (0.08, 55 mm
  // clearance), 5 mm into the body (0.02), through the backbone (0.005, 0). Step by step it is
  // pushed out, not held.
  Fixture f;
  const auto at = [](double x) { return Obstacle::sphere("s", 0.01, {x, 0.0, 0.18}); };
  const std::vector<bool> in = {true}, out = {false};
  for (const double horizon : {0.0, 0.5}) {
    f.inside.reset();
    EXPECT_EQ(f.find({at(0.08)}, horizon), out);
    EXPECT_EQ(f.find({at(0.02)}, horizon), out);
    EXPECT_EQ(f.find({at(0.005)}, horizon), out);
    EXPECT_EQ(f.find({at(0.0)}, horizon), out);
    // Beyond rho0 (175 mm), then at the backbone in one step: inside, while it stays there.
    EXPECT_EQ(f.find({at(0.2)}, horizon), out);
    EXPECT_EQ(f.find({at(0.0)}, horizon), in);
    EXPECT_EQ(f.find({at(0.0)}, horizon), in);
    // Partly out (the backbone clear, within rho0): back in from there is a collision under way.
    EXPECT_EQ(f.find({at(0.02)}, horizon), out);
    EXPECT_EQ(f.find({at(0.0)}, horizon), out);
    // Another id, or after a reset: first seen there, inside.
    Obstacle other = at(0.0);
    other.id = "other";
    EXPECT_EQ(f.find({other}, horizon), in);
    f.inside.reset();
    EXPECT_EQ(f.find({at(0.0)}, horizon), in);
  }
  // Without ids the obstacles are followed by index.
  Obstacle unnamed = at(0.02);
  unnamed.id.clear();
  f.inside.reset();
  EXPECT_EQ(f.find({unnamed}, 0.0), out);
  unnamed.pose.translation().x() = 0.0;
  EXPECT_EQ(f.find({unnamed}, 0.0), out);
  EXPECT_EQ(f.find({at(0.5), unnamed}, 0.0), std::vector<bool>({false, true}));
  // Or by the index the caller gives (a scene's, when only its near part is measured): the same
  // index is the same obstacle wherever it sits in the list, another index another one.
  f.inside.reset();
  unnamed.pose.translation().x() = 0.02;
  const std::vector<std::size_t> seven = {7}, far_and_seven = {2, 7}, three = {3};
  EXPECT_EQ(f.find({unnamed}, 0.0, &seven), out);
  unnamed.pose.translation().x() = 0.0;
  EXPECT_EQ(f.find({at(0.5), unnamed}, 0.0, &far_and_seven), std::vector<bool>({false, false}));
  EXPECT_EQ(f.find({unnamed}, 0.0, &three), in);
  EXPECT_THROW(f.find({unnamed}, 0.0, &far_and_seven), std::invalid_argument);
}

TEST(InsideObstacles, WithTheLookAheadOnlyTheObstacleAsItIsNowCounts) {
  Fixture f;
  // Both swept capsules reach the backbone within 0.5 s; only the second sphere already does
  // (first seen there).
  const std::vector<Obstacle> obstacles = {
      Obstacle::sphere("arriving", 0.01, {0.04, 0.0, 0.18}, {-0.1, 0.0, 0.0}),
      Obstacle::sphere("passing through", 0.01, {0.005, 0.0, 0.1}, {-0.1, 0.0, 0.0})};
  EXPECT_EQ(f.find(obstacles, 0.5), std::vector<bool>({false, true}));
  LookAhead look_ahead(0.5);
  look_ahead.setObstacles(obstacles, &f.world);
  EXPECT_TRUE(look_ahead.distance(f.world, 0).reaches_backbone);  // the swept volume does
  f.inside.reset();
  EXPECT_EQ(f.find(obstacles, 0.0), std::vector<bool>({false, true}));
  // No obstacles: nothing to find.
  EXPECT_TRUE(f.find({}, 0.5).empty());
}

TEST(InsideObstacles, RejectsMismatchedDistances) {
  Fixture f;
  EXPECT_THROW(f.inside.find(f.chain, {Obstacle::sphere("s", 0.01, {0.0, 0.0, 0.1})}, {}, true),
               std::invalid_argument);
}
