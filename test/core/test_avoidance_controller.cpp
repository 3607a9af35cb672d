// The avoidance controller (Eq. 14) on the estimated state: gate, attraction, repulsion through
// the closest PSP of each obstacle, limits, overlap and bad inputs.
#include "continuum_navigation/avoidance_controller.hpp"

#include "continuum_navigation/collision_world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace continuum_navigation;

namespace {
Eigen::VectorXd state() {
  Eigen::VectorXd q(9);
  q << 0.004, -0.003, -0.001, -0.002, 0.004, -0.002, 0.001, 0.002, -0.003;
  return q;
}

AvoidanceParameters unlimited() {
  AvoidanceParameters p;
  p.tendon_velocity_max = 10.0;
  p.tendon_min = -1.0;
  p.tendon_max = 1.0;
  p.centering_gain = 0.0;      // Eq. 14 exactly
  p.prediction_horizon = 0.0;  // rho to the obstacle as it is now (Eq. 13)
  p.lateral_escape = 0.0;      // the push along d rho / d p (Eq. 13)
  p.escape_horizon = 0.0;      // no escape from pinned poses
  return p;
}
}  // namespace

TEST(AvoidanceController, GateClosedOrPartialEstimateGivesZero) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceController controller(kinematics, AvoidanceParameters{});
  const Eigen::Vector3d target(0.05, 0.05, 0.3);
  const std::vector<Obstacle> obstacles = {Obstacle::sphere("s", 0.01, {0.03, 0.0, 0.1})};
  AvoidanceDiagnostics diag;
  Eigen::VectorXd u = controller.step(state(), 0.06, target, obstacles, &diag);
  EXPECT_EQ(u.size(), 9);
  EXPECT_EQ(u.norm(), 0.0);
  EXPECT_EQ(diag.gate, 0.0);
  ASSERT_EQ(diag.obstacles.size(), 1u);
  EXPECT_FALSE(diag.obstacles[0].active);
  EXPECT_GT(diag.obstacles[0].rho, 0.0);  // distances still reported for markers
  // Only two segments estimated (multi-stage EKF, stage 2): no command at all.
  u = controller.step(state().head(6), 0.0, target, obstacles, &diag);
  EXPECT_EQ(u.size(), 9);
  EXPECT_EQ(u.norm(), 0.0);
  EXPECT_EQ(diag.active_segments, 2);
  EXPECT_EQ(diag.gate, 0.0);
}

TEST(AvoidanceController, AttractionAloneIsDampedInverseOfEquationTwelve) {
  // Every combination: qp solves the normal equations of the same least-squares problem.
  const Kinematics kinematics{ManipulatorParameters{}};
  for (const auto combination :
       {AvoidanceParameters::Combination::PaperSum, AvoidanceParameters::Combination::Priority,
        AvoidanceParameters::Combination::Qp}) {
    AvoidanceParameters p = unlimited();
    p.combination = combination;
    AvoidanceController controller(kinematics, p);
    const Eigen::Vector3d target(0.05, 0.02, 0.32);
    AvoidanceDiagnostics diag;
    const Eigen::VectorXd u = controller.step(state(), 0.01, target, {}, &diag);
    const ChainState chain(kinematics, state());
    const Eigen::Vector3d tip = chain.position(tipOf(2));
    const Eigen::VectorXd expected = potential_field::dampedInverseTimes(
        chain.jacobian(tipOf(2)), 2.0 * (target - tip), p.damping);
    EXPECT_LT((u - expected).norm(), 1e-10 * expected.norm()) << p.combinationName(combination);
    EXPECT_EQ(diag.gate, 1.0);
    EXPECT_LT((diag.attractive_velocity - 2.0 * (target - tip)).norm(), 1e-15);
    // An obstacle beyond rho0 changes nothing.
    const Eigen::VectorXd far =
        controller.step(state(), 0.01, target, {Obstacle::sphere("s", 0.01, {0.3, 0.0, 0.1})});
    EXPECT_EQ((far - u).norm(), 0.0);
  }
}

TEST(AvoidanceController, CenteringActsInTheNullSpaceOfTheTip) {
  const Kinematics kinematics{ManipulatorParameters{}};
  for (const auto combination :
       {AvoidanceParameters::Combination::PaperSum, AvoidanceParameters::Combination::Priority,
        AvoidanceParameters::Combination::Qp}) {
    AvoidanceParameters p;
    p.combination = combination;
    p.c = 0.0;
    p.damping = 1e-4;
    AvoidanceController controller(kinematics, p);
    const ChainState chain(kinematics, state());
    const Eigen::VectorXd u = controller.step(state(), 0.0, chain.position(tipOf(2)), {});
    ASSERT_GT(u.norm(), 0.0) << p.combinationName(combination);
    EXPECT_LT((chain.jacobian(tipOf(2)) * u).norm(), 1e-6 * u.norm());  // tip does not move
    EXPECT_LT(u.dot(state()), 0.0);                                     // toward mid-range (0)
    p.centering_gain = 0.0;
    AvoidanceController plain(kinematics, p);
    EXPECT_EQ(plain.step(state(), 0.0, chain.position(tipOf(2)), {}).norm(), 0.0);
  }
}

TEST(AvoidanceController, ClosedLoopReachesTarget) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceController controller(kinematics, AvoidanceParameters{});
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  const ChainState goal(kinematics, state());
  const Eigen::Vector3d target = goal.position(tipOf(2));  // reachable
  for (int k = 0; k < 800; ++k) q += 0.025 * controller.step(q, 0.0, target, {});
  EXPECT_LT((ChainState(kinematics, q).position(tipOf(2)) - target).norm(), 1e-3);
}

TEST(AvoidanceController, RepulsionActsThroughTheClosestPsp) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters p = unlimited();
  p.c = 0.0;  // repulsion only
  AvoidanceController controller(kinematics, p);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  // Obstacle beside the middle of segment 2 (index 1), 2 cm from the body surface.
  const Obstacle o = Obstacle::sphere("s", 0.01, {0.045, 0.0, 0.174});
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd u = controller.step(q, 0.0, Eigen::Vector3d::Zero(), {o}, &diag);
  ASSERT_EQ(diag.obstacles.size(), 1u);
  const ObstacleInfluence& inf = diag.obstacles[0];
  EXPECT_TRUE(inf.active);
  EXPECT_NEAR(inf.rho, 0.02, 1e-9);
  const BackbonePoint a = controller.psps()[inf.psp_index];
  EXPECT_EQ(a.segment, 1);
  EXPECT_NEAR(a.fraction, 0.4, 1e-12);  // PSPs at 1, 0.8, ..., 0.2; backbone point at 0.45
  const double magnitude = 2e-7 * (1.0 / 0.02 - 1.0 / 0.07) / (0.02 * 0.02);
  EXPECT_LT((inf.repulsive_velocity - magnitude * Eigen::Vector3d(-1, 0, 0)).norm(), 1e-9);
  // Moving along u increases the distance, and the PSP moves away from the obstacle.
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d psp_velocity = chain.jacobian(a) * u;
  EXPECT_LT(psp_velocity.x(), 0.0);
  CollisionWorld world(kinematics, p.body_radius);
  world.setObstacles({o});
  world.updateBody(ChainState(kinematics, q + 0.025 * u));
  EXPECT_GT(world.distance(0).distance, 0.02);
}

TEST(AvoidanceController, AnObstaclesOwnRangeOfInfluenceReplacesRho0) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters p = unlimited();
  p.c = 0.0;  // repulsion only
  AvoidanceController controller(kinematics, p);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  Obstacle o = Obstacle::sphere("s", 0.01, {0.045, 0.0, 0.174});  // 2 cm from the body
  AvoidanceDiagnostics diag;
  o.range_of_influence = 0.015;  // beyond it: not felt, though within avoidance.rho0
  EXPECT_EQ(controller.step(q, 0.0, Eigen::Vector3d::Zero(), {o}, &diag),
            Eigen::VectorXd::Zero(9));
  EXPECT_FALSE(diag.obstacles[0].active);
  EXPECT_EQ(diag.obstacles[0].range_of_influence, 0.015);
  o.range_of_influence = 0.03;  // Eq. 13 with rho0 = 3 cm
  controller.step(q, 0.0, Eigen::Vector3d::Zero(), {o}, &diag);
  ASSERT_TRUE(diag.obstacles[0].active);
  const double magnitude = 2e-7 * (1.0 / 0.02 - 1.0 / 0.03) / (0.02 * 0.02);
  EXPECT_LT((diag.obstacles[0].repulsive_velocity - magnitude * Eigen::Vector3d(-1, 0, 0)).norm(),
            1e-9);
  o.range_of_influence = 0.0;  // the controller's rho0
  controller.step(q, 0.0, Eigen::Vector3d::Zero(), {o}, &diag);
  EXPECT_EQ(diag.obstacles[0].range_of_influence, p.rho0);
}

TEST(AvoidanceController, AnUncertainBodyKeepsMoreDistance) {
  // The sphere 2 cm from the straight arm's segment 2; P = s^2 I. rho of Eq. 13 is lowered by
  // k sqrt(n^T J_a P J_a^T n) + m = k s |J_a^T n| + m.
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters p = unlimited();
  p.c = 0.0;
  p.uncertainty_margin = 2.0;
  p.model_error_margin = 0.003;
  AvoidanceController controller(kinematics, p);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  const Obstacle o = Obstacle::sphere("s", 0.01, {0.045, 0.0, 0.174});
  const double s = 2e-4;  // [m] per tendon
  const Eigen::MatrixXd covariance = s * s * Eigen::MatrixXd::Identity(9, 9);
  AvoidanceDiagnostics diag;
  controller.step(q, covariance, 0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {o},
                  &diag);
  const ObstacleInfluence& inf = diag.obstacles[0];
  const Eigen::Matrix3Xd j = ChainState(kinematics, q).jacobian(controller.psps()[inf.psp_index]);
  const double margin = 2.0 * s * (j.transpose() * inf.gradient).norm() + 0.003;
  EXPECT_GT(margin, 0.003 + 1e-4);
  EXPECT_NEAR(inf.margin, margin, 1e-12);
  EXPECT_NEAR(inf.rho, 0.02 - margin, 1e-9);
  const double r = 0.02 - margin;
  const double magnitude = 2e-7 * (1.0 / r - 1.0 / 0.07) / (r * r);
  EXPECT_NEAR(inf.repulsive_velocity.norm(), magnitude, 1e-9);
  // Without a covariance only the model-error margin is left; a wrong size is refused.
  controller.step(q, 0.0, Eigen::Vector3d::Zero(), {o}, &diag);
  EXPECT_NEAR(diag.obstacles[0].margin, 0.003, 1e-15);
  EXPECT_THROW(controller.step(q, Eigen::MatrixXd::Identity(6, 6), 0.0, Eigen::Vector3d::Zero(),
                               Eigen::Vector3d::Zero(), {o}),
               std::invalid_argument);
  Eigen::MatrixXd bad = covariance;
  bad(3, 4) = std::nan("");
  EXPECT_THROW(controller.step(q, bad, 0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {o}),
               std::invalid_argument);
  // Off (the default): the measured distance.
  AvoidanceController plain(kinematics, unlimited());
  plain.step(q, covariance, 0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {o}, &diag);
  EXPECT_EQ(diag.obstacles[0].margin, 0.0);
  EXPECT_NEAR(diag.obstacles[0].rho, 0.02, 1e-9);
}

TEST(AvoidanceController, ObstaclesBeyondReachAreCulledWithoutChangingTheCommand) {
  // One sphere within rho0 and 60 obstacles of every shape 0.4-0.8 m away (and one just beyond
  // rho0): the broad phase culls the far ones, and the command is the one without them, bit for
  // bit, for each combination and with the look-ahead.
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::VectorXd q = state();
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d target = chain.position(tipOf(2)) + Eigen::Vector3d(0.01, 0, 0);
  const Obstacle near =
      Obstacle::sphere("near", 0.01, chain.position({1, 0.5}) + Eigen::Vector3d(0.04, 0.0, 0.0));
  std::vector<Obstacle> all = {near};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), range(0.4, 0.8);
  for (int i = 0; i < 60; ++i) {
    Obstacle o;
    o.id = "far" + std::to_string(i);
    o.shape = static_cast<ObstacleShape>(i % 4);
    o.dimensions = o.shape == ObstacleShape::SPHERE ? std::vector<double>{0.02}
                   : o.shape == ObstacleShape::BOX  ? std::vector<double>{0.03, 0.02, 0.05}
                                                    : std::vector<double>{0.01, 0.04};
    const Eigen::Vector3d direction = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
    o.pose.translation() = chain.position({1, 0.5}) + range(rng) * direction;
    o.linear_velocity = 0.01 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    all.push_back(o);
  }
  for (const auto combination :
       {AvoidanceParameters::Combination::Qp, AvoidanceParameters::Combination::PaperSum,
        AvoidanceParameters::Combination::Priority}) {
    for (const double horizon : {0.0, 0.5}) {
      AvoidanceParameters p = unlimited();
      p.combination = combination;
      p.prediction_horizon = horizon;
      AvoidanceController controller(kinematics, p);
      AvoidanceDiagnostics alone, crowded;
      const Eigen::VectorXd u_alone = controller.step(q, 0.0, target, {near}, &alone);
      const Eigen::VectorXd u_crowded = controller.step(q, 0.0, target, all, &crowded);
      EXPECT_EQ(u_alone, u_crowded);
      ASSERT_EQ(crowded.obstacles.size(), all.size());
      EXPECT_TRUE(crowded.obstacles[0].active);
      EXPECT_FALSE(crowded.obstacles[0].culled);
      EXPECT_EQ(crowded.obstacles[0].rho, alone.obstacles[0].rho);
      CollisionWorld exact(kinematics, p.body_radius);
      exact.updateBody(chain);
      exact.setObstacles(all);
      for (std::size_t i = 1; i < all.size(); ++i) {
        const ObstacleInfluence& inf = crowded.obstacles[i];
        EXPECT_TRUE(inf.culled) << inf.id;
        EXPECT_FALSE(inf.active) << inf.id;
        EXPECT_EQ(inf.tendon_velocity, Eigen::VectorXd::Zero(9)) << inf.id;
        EXPECT_GE(inf.rho, p.rho0) << inf.id;
        if (horizon == 0.0) {
          EXPECT_LE(inf.rho, exact.distance(i).distance + 1e-12) << inf.id;  // rounding
        }
      }
    }
  }
}

TEST(AvoidanceController, TheBroadPhaseKeepsObstaclesTheMarginBringsIntoReach) {
  // A sphere 75 mm from the straight arm, beyond rho0 = 70 mm: culled without a margin; with a
  // model-error margin of 10 mm (or an uncertain estimate) it is within reach and pushes.
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  const Obstacle o = Obstacle::sphere("s", 0.01, {0.1, 0.0, 0.174});  // 0.1 - 0.01 - 0.015
  AvoidanceDiagnostics diag;
  AvoidanceController plain(kinematics, unlimited());
  plain.step(q, 0.0, Eigen::Vector3d::Zero(), {o}, &diag);
  EXPECT_TRUE(diag.obstacles[0].culled);
  EXPECT_FALSE(diag.obstacles[0].active);
  AvoidanceParameters p = unlimited();
  p.model_error_margin = 0.01;
  AvoidanceController margin(kinematics, p);
  margin.step(q, 0.0, Eigen::Vector3d::Zero(), {o}, &diag);
  EXPECT_FALSE(diag.obstacles[0].culled);
  EXPECT_TRUE(diag.obstacles[0].active);
  EXPECT_NEAR(diag.obstacles[0].rho, 0.075 - 0.01, 1e-9);
  p.model_error_margin = 0.0;
  p.uncertainty_margin = 3.0;
  AvoidanceController uncertain(kinematics, p);
  const Eigen::MatrixXd covariance = 1e-5 * Eigen::MatrixXd::Identity(9, 9);  // 3 mm per tendon
  uncertain.step(q, covariance, 0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {o},
                 &diag);
  EXPECT_FALSE(diag.obstacles[0].culled);
  EXPECT_GT(diag.obstacles[0].margin, 0.005);
  EXPECT_TRUE(diag.obstacles[0].active);
}

TEST(AvoidanceController, TheTendonLimitsCanActOnTheActuators) {
  // The estimate has every tendon at mid-range; the actuators have each tendon that the command
  // on the estimate lengthens at its upper limit. Limits on the actuators hold those tendons.
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::VectorXd q = state();
  AvoidanceParameters p;  // the default limits: +-30 mm, 10 mm/s
  const Eigen::Vector3d target =
      ChainState(kinematics, q).position(tipOf(2)) + Eigen::Vector3d(0.03, -0.02, 0.0);
  AvoidanceController on_estimate(kinematics, p);
  const Eigen::VectorXd none;
  const Eigen::VectorXd u_estimate =
      on_estimate.step(q, Eigen::MatrixXd(), none, 0.0, target, Eigen::Vector3d::Zero(), {});
  Eigen::VectorXd actuators = Eigen::VectorXd::Zero(9);
  int lengthened = 0;
  for (int j = 0; j < 9; ++j) {
    if (u_estimate[j] > 1e-4) {
      actuators[j] = p.tendon_max;
      ++lengthened;
    }
  }
  ASSERT_GT(lengthened, 0);
  ASSERT_LT(lengthened, 9);
  // Given but not used with limits on the estimate: the same command.
  EXPECT_EQ(on_estimate.step(q, Eigen::MatrixXd(), actuators, 0.0, target,
                             Eigen::Vector3d::Zero(), {}),
            u_estimate);
  p.tendon_limits = AvoidanceParameters::TendonLimits::Actuators;
  AvoidanceController on_actuators(kinematics, p);
  const Eigen::VectorXd u =
      on_actuators.step(q, Eigen::MatrixXd(), actuators, 0.0, target, Eigen::Vector3d::Zero(), {});
  for (int j = 0; j < 9; ++j) {
    EXPECT_LE(actuators[j] + p.dt * u[j], p.tendon_max + 1e-15) << j;
    EXPECT_GE(actuators[j] + p.dt * u[j], p.tendon_min - 1e-15) << j;
  }
  EXPECT_GT(u.norm(), 1e-4);  // the free tendons still move the tip
  // A missing, short, non-finite or out-of-range actuator state is refused.
  EXPECT_THROW(on_actuators.step(q, 0.0, target, {}), std::invalid_argument);
  EXPECT_THROW(on_actuators.step(q, Eigen::MatrixXd(), Eigen::VectorXd::Zero(6), 0.0, target,
                                 Eigen::Vector3d::Zero(), {}),
               std::invalid_argument);
  Eigen::VectorXd bad = actuators;
  bad[4] = std::nan("");
  EXPECT_THROW(on_actuators.step(q, Eigen::MatrixXd(), bad, 0.0, target, Eigen::Vector3d::Zero(),
                                 {}),
               std::invalid_argument);
  bad[4] = 0.2;  // beyond L
  EXPECT_THROW(on_estimate.step(q, Eigen::MatrixXd(), bad, 0.0, target, Eigen::Vector3d::Zero(),
                                {}),
               std::invalid_argument);
}

TEST(AvoidanceController, SeveralObstaclesEachActThroughTheirOwnPsp) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters p = unlimited();
  p.combination = AvoidanceParameters::Combination::PaperSum;
  AvoidanceController controller(kinematics, p);
  const Eigen::VectorXd q = state();
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d target = chain.position(tipOf(2)) + Eigen::Vector3d(0.01, 0, 0);
  const Eigen::Vector3d b0 = chain.position({0, 0.5}), b2 = chain.position({2, 0.9});
  const std::vector<Obstacle> obstacles = {
      Obstacle::sphere("low", 0.01, b0 + Eigen::Vector3d(0.045, 0.0, 0.0)),
      Obstacle::sphere("high", 0.01, b2 + Eigen::Vector3d(0.0, -0.05, 0.0))};
  AvoidanceDiagnostics both;
  const Eigen::VectorXd u = controller.step(q, 0.0, target, obstacles, &both);
  ASSERT_EQ(both.obstacles.size(), 2u);
  EXPECT_EQ(controller.psps()[both.obstacles[0].psp_index].segment, 0);
  EXPECT_EQ(controller.psps()[both.obstacles[1].psp_index].segment, 2);
  EXPECT_TRUE(both.obstacles[0].active && both.obstacles[1].active);
  // Eq. 14 sums the terms: u = u(attraction) + u(low) + u(high).
  AvoidanceDiagnostics low, high;
  const Eigen::VectorXd u0 = controller.step(q, 0.0, target, {});
  controller.step(q, 0.0, target, {obstacles[0]}, &low);
  controller.step(q, 0.0, target, {obstacles[1]}, &high);
  const Eigen::VectorXd sum =
      u0 + low.obstacles[0].tendon_velocity + high.obstacles[0].tendon_velocity;
  EXPECT_LT((u - sum).norm(), 1e-12);
  EXPECT_EQ(both.obstacles[0].psp_index, low.obstacles[0].psp_index);
  EXPECT_EQ(both.obstacles[1].psp_index, high.obstacles[0].psp_index);
}

TEST(AvoidanceController, OverlapPushesOutWithoutNaN) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceController controller(kinematics, AvoidanceParameters{});
  const Eigen::VectorXd q = state();
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d b = chain.position({1, 0.5});
  // The surfaces overlap, the backbone is not reached: pushed out at the velocity limit.
  const Obstacle o = Obstacle::sphere("s", 0.01, b + Eigen::Vector3d(0.0, 0.018, 0.0));
  AvoidanceDiagnostics diag;
  Eigen::VectorXd u = controller.step(q, 0.0, chain.position(tipOf(2)), {o}, &diag);
  ASSERT_TRUE(u.allFinite());
  EXPECT_TRUE(diag.obstacles[0].overlapping);
  EXPECT_FALSE(diag.obstacles[0].inside);
  EXPECT_LE(diag.obstacles[0].rho, 0.0);
  EXPECT_NEAR(u.cwiseAbs().maxCoeff(), controller.parameters().tendon_velocity_max, 1e-12);
  CollisionWorld world(kinematics, controller.parameters().body_radius);
  world.setObstacles({o});
  world.updateBody(ChainState(kinematics, q + 0.025 * u));
  EXPECT_GT(world.distance(0).distance, diag.obstacles[0].rho);
  // A sphere first seen on the backbone itself is inside the body: held
  // (test_impossible_inputs).
  const Obstacle on = Obstacle::sphere("on the backbone", 0.01, b);
  u = controller.step(q, 0.0, chain.position(tipOf(2)), {on}, &diag);
  EXPECT_EQ(u, Eigen::VectorXd::Zero(9));
  EXPECT_TRUE(diag.obstacles[0].inside);
  EXPECT_LE(diag.obstacles[0].rho, -controller.parameters().body_radius);
}

TEST(AvoidanceController, ClosedLoopNeverExceedsLimits) {
  const Kinematics kinematics{ManipulatorParameters{}};
  for (const auto combination :
       {AvoidanceParameters::Combination::PaperSum, AvoidanceParameters::Combination::Priority,
        AvoidanceParameters::Combination::Qp}) {
    AvoidanceParameters p;
    p.combination = combination;
    p.tendon_min = -0.012;
    p.tendon_max = 0.012;
    p.tendon_velocity_max = 0.03;
    p.approach_gain = 1.0;
    AvoidanceController controller(kinematics, p);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
    for (int k = 0; k < 600; ++k) {
      if (k % 100 == 0) q.setZero();
      // Unreachable targets and obstacles close to the body push every tendon to its limits.
      const Eigen::Vector3d target(0.3 * uni(rng), 0.3 * uni(rng), 0.2 + 0.1 * uni(rng));
      const ChainState chain(kinematics, q);
      std::vector<Obstacle> obstacles;
      for (int i = 0; i < 2; ++i) {
        const Eigen::Vector3d b = chain.position({(k + i) % 3, 0.5});
        obstacles.push_back(Obstacle::sphere("s" + std::to_string(i), 0.01,
                                             b + 0.03 * Eigen::Vector3d(uni(rng), uni(rng), 0),
                                             0.02 * Eigen::Vector3d(uni(rng), uni(rng), 0)));
      }
      const Eigen::VectorXd u = controller.step(q, 0.0, target, obstacles);
      ASSERT_LE(u.cwiseAbs().maxCoeff(), p.tendon_velocity_max);
      q += p.dt * u;
      ASSERT_LE(q.maxCoeff(), p.tendon_max);
      ASSERT_GE(q.minCoeff(), p.tendon_min);
    }
  }
}

namespace {
// Velocity of the PSP of obstacle i along its gradient n_i (> 0: away from the obstacle) [m/s].
double awaySpeed(const Kinematics& kinematics, const AvoidanceController& controller,
                 const Eigen::VectorXd& q, const ObstacleInfluence& inf, const Eigen::VectorXd& u) {
  const ChainState chain(kinematics, q);
  return inf.gradient.dot(chain.jacobian(controller.psps()[inf.psp_index]) * u);
}
}  // namespace

namespace {
// One step at the straight arm toward the origin with `variant` and with unlimited() (Eq. 13).
struct Compared {
  AvoidanceDiagnostics variant, plain;
};
Compared compareAtStraightArm(const AvoidanceParameters& variant, const Obstacle& obstacle) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceController a(kinematics, variant), b(kinematics, unlimited());
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  Compared c;
  a.step(q, 0.0, Eigen::Vector3d::Zero(), {obstacle}, &c.variant);
  b.step(q, 0.0, Eigen::Vector3d::Zero(), {obstacle}, &c.plain);
  return c;
}
}  // namespace

TEST(AvoidanceController, PriorityRealisesRepulsionAgainstTheAttraction) {
  // A strong attraction pulls the tip straight through an obstacle: the paper's sum (Eq. 14) lets
  // the PSP approach it, the priority combination realises the repulsion along the gradient.
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::VectorXd q = state();
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d tip = chain.position(tipOf(2));
  const Obstacle o = Obstacle::sphere("s", 0.01, tip + Eigen::Vector3d(0.055, 0.0, 0.0));
  const Eigen::Vector3d target = tip + Eigen::Vector3d(0.2, 0.0, 0.0);
  AvoidanceParameters p = unlimited();
  p.combination = AvoidanceParameters::Combination::PaperSum;
  AvoidanceController sum(kinematics, p);
  AvoidanceDiagnostics ds;
  const Eigen::VectorXd us = sum.step(q, 0.0, target, {o}, &ds);
  ASSERT_TRUE(ds.obstacles[0].active);
  const double wanted = ds.obstacles[0].repulsive_velocity.norm();
  EXPECT_LT(awaySpeed(kinematics, sum, q, ds.obstacles[0], us), 0.0);  // approaches
  p.combination = AvoidanceParameters::Combination::Priority;
  AvoidanceController priority(kinematics, p);
  AvoidanceDiagnostics dp;
  const Eigen::VectorXd up = priority.step(q, 0.0, target, {o}, &dp);
  EXPECT_NEAR(awaySpeed(kinematics, priority, q, dp.obstacles[0], up), wanted, 1e-3 * wanted);
  // The attraction still acts in the null space: the tip moves toward the target.
  EXPECT_GT((chain.jacobian(tipOf(2)) * up).dot(target - tip), 0.0);
}

TEST(AvoidanceController, PriorityRealisesOppositeRepulsions) {
  // Two obstacles on opposite sides of the body (segment 2 from +x, segment 3 from -x): in the
  // paper's sum each term disturbs the other PSP; the stacked task realises both.
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::VectorXd q = state();
  const ChainState chain(kinematics, q);
  const std::vector<Obstacle> obstacles = {
      Obstacle::sphere("a", 0.01, chain.position({1, 0.8}) + Eigen::Vector3d(0.04, 0.0, 0.0)),
      Obstacle::sphere("b", 0.01, chain.position({2, 0.4}) + Eigen::Vector3d(-0.045, 0.0, 0.0))};
  AvoidanceParameters p = unlimited();
  p.combination = AvoidanceParameters::Combination::PaperSum;
  AvoidanceController sum(kinematics, p);
  AvoidanceDiagnostics ds;
  const Eigen::VectorXd us = sum.step(q, 0.0, chain.position(tipOf(2)), obstacles, &ds);
  double worst_sum = 1.0;
  for (const ObstacleInfluence& inf : ds.obstacles) {
    ASSERT_TRUE(inf.active);
    worst_sum =
        std::min(worst_sum, awaySpeed(kinematics, sum, q, inf, us) / inf.repulsive_velocity.norm());
  }
  EXPECT_LT(worst_sum, 0.9);  // one repulsion is realised at most at 90 %
  p.combination = AvoidanceParameters::Combination::Priority;
  AvoidanceController priority(kinematics, p);
  AvoidanceDiagnostics dp;
  const Eigen::VectorXd up = priority.step(q, 0.0, chain.position(tipOf(2)), obstacles, &dp);
  for (const ObstacleInfluence& inf : dp.obstacles) {
    const double wanted = inf.repulsive_velocity.norm();
    EXPECT_NEAR(awaySpeed(kinematics, priority, q, inf, up), wanted, 1e-3 * wanted) << inf.id;
  }
  // The shares of the obstacles add up to the primary command.
  EXPECT_GT(dp.obstacles[0].tendon_velocity.norm(), 0.0);
}

TEST(AvoidanceController, QpWithoutObstaclesOrLimitsIsTheDampedInverse) {
  // No repulsion row and bounds far away: minimising |J_e u - v_e|^2 + lambda^2 |u|^2 gives
  // (J^T J + lambda^2 I)^-1 J^T v_e = J^T (J J^T + lambda^2 I)^-1 v_e, the paper's first term.
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::VectorXd q = state();
  AvoidanceParameters p = unlimited();
  p.combination = AvoidanceParameters::Combination::Qp;
  AvoidanceController controller(kinematics, p);
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d target = chain.position(tipOf(2)) + Eigen::Vector3d(0.01, -0.02, 0.005);
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd u = controller.step(q, 0.0, target, {}, &diag);
  const Eigen::VectorXd expected = potential_field::dampedInverseTimes(
      chain.jacobian(tipOf(2)), diag.attractive_velocity, p.damping);
  EXPECT_LT((u - expected).norm(), 1e-9 * expected.norm());
}

TEST(AvoidanceController, QpRealisesRepulsionsAgainstAttractionAndEachOther) {
  // The two situations of the priority tests: an attraction through an obstacle, and two
  // obstacles on opposite sides. Every PSP leaves its obstacle (nearly) as fast as Eq. 13 asks.
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::VectorXd q = state();
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d tip = chain.position(tipOf(2));
  AvoidanceParameters p = unlimited();
  p.combination = AvoidanceParameters::Combination::Qp;
  AvoidanceController controller(kinematics, p);
  const Eigen::Vector3d through = tip + Eigen::Vector3d(0.2, 0.0, 0.0);
  const std::vector<std::pair<Eigen::Vector3d, std::vector<Obstacle>>> cases = {
      {through, {Obstacle::sphere("s", 0.01, tip + Eigen::Vector3d(0.055, 0.0, 0.0))}},
      {tip,
       {Obstacle::sphere("a", 0.01, chain.position({1, 0.8}) + Eigen::Vector3d(0.04, 0.0, 0.0)),
        Obstacle::sphere("b", 0.01, chain.position({2, 0.4}) + Eigen::Vector3d(-0.045, 0, 0))}}};
  for (const auto& c : cases) {
    AvoidanceDiagnostics diag;
    const Eigen::VectorXd u = controller.step(q, 0.0, c.first, c.second, &diag);
    for (const ObstacleInfluence& inf : diag.obstacles) {
      ASSERT_TRUE(inf.active) << inf.id;
      const double wanted = inf.repulsive_velocity.norm();
      // At least 99 %: stage 1 damps the repulsion rows as the priority combination does.
      EXPECT_GE(awaySpeed(kinematics, controller, q, inf, u), 0.99 * wanted) << inf.id;
      EXPECT_GT(inf.tendon_velocity.norm(), 0.0) << inf.id;
    }
  }
  // The attraction still acts where it does not cost the repulsion: the tip moves toward p_d.
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd u = controller.step(q, 0.0, through, cases[0].second, &diag);
  EXPECT_GT((chain.jacobian(tipOf(2)) * u).dot(through - tip), 0.0);
}

TEST(AvoidanceController, QpUsesTheFreeTendonsWhenOthersAreAtTheirLimits) {
  // Segment 1's tendons at their limits, a sphere beside it: the bounds keep those tendons in
  // range, the PSP still moves away, and no tendon exceeds its speed.
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters p;
  p.combination = AvoidanceParameters::Combination::Qp;
  p.prediction_horizon = 0.0;
  AvoidanceController controller(kinematics, p);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  q.head(3) << p.tendon_max, p.tendon_max, p.tendon_min;
  const ChainState chain(kinematics, q);
  const Obstacle o =
      Obstacle::sphere("s", 0.01, chain.position({0, 0.8}) + Eigen::Vector3d(0.035, 0.0, 0.0));
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd u = controller.step(q, 0.0, chain.position(tipOf(2)), {o}, &diag);
  ASSERT_TRUE(diag.obstacles[0].active);
  EXPECT_GT(awaySpeed(kinematics, controller, q, diag.obstacles[0], u), 0.0);
  EXPECT_LE(u.cwiseAbs().maxCoeff(), p.tendon_velocity_max);
  const Eigen::VectorXd next = q + p.dt * u;
  EXPECT_LE(next.maxCoeff(), p.tendon_max);
  EXPECT_GE(next.minCoeff(), p.tendon_min);
}

TEST(AvoidanceController, ApproachGainAddsTheApproachSpeed) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters p = unlimited();
  p.approach_gain = 1.0;
  AvoidanceController controller(kinematics, p);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  const Eigen::Vector3d centre(0.045, 0.0, 0.174);  // 2 cm from the body surface, gradient -x
  const double magnitude = 2e-7 * (1.0 / 0.02 - 1.0 / 0.07) / (0.02 * 0.02);
  AvoidanceDiagnostics toward, away;
  controller.step(q, 0.0, Eigen::Vector3d::Zero(),
                  {Obstacle::sphere("s", 0.01, centre, {-0.02, 0.01, 0.0})}, &toward);
  controller.step(q, 0.0, Eigen::Vector3d::Zero(),
                  {Obstacle::sphere("s", 0.01, centre, {0.02, 0.0, 0.0})}, &away);
  EXPECT_NEAR(toward.obstacles[0].repulsive_velocity.x(), -(magnitude + 0.02), 1e-9);
  EXPECT_NEAR(away.obstacles[0].repulsive_velocity.x(), -magnitude, 1e-9);  // receding: Eq. 13
}

TEST(AvoidanceController, PredictionReactsToWhereTheObstacleIsGoing) {
  AvoidanceParameters p = unlimited();
  p.prediction_horizon = 1.0;
  // A sphere 9 cm from the body surface (beyond rho0 = 7 cm), heading for it at 5 cm/s: in one
  // second it will be 4 cm away, so only the predicting controller repels.
  const Compared coming =
      compareAtStraightArm(p, Obstacle::sphere("s", 0.01, {0.115, 0.0, 0.174}, {-0.05, 0.0, 0.0}));
  EXPECT_FALSE(coming.plain.obstacles[0].active);
  EXPECT_NEAR(coming.plain.obstacles[0].rho, 0.09, 1e-6);
  EXPECT_TRUE(coming.variant.obstacles[0].active);
  EXPECT_NEAR(coming.variant.obstacles[0].rho, 0.04, 1e-6);
  EXPECT_LT((coming.variant.obstacles[0].gradient - Eigen::Vector3d::UnitX() * -1.0).norm(), 1e-6);
  // The same sphere moving away, or standing still: Eq. 13 on the obstacle as it is.
  for (const Eigen::Vector3d& v :
       {Eigen::Vector3d(0.05, 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, 0.0)}) {
    const Compared c = compareAtStraightArm(p, Obstacle::sphere("s", 0.01, {0.065, 0.0, 0.174}, v));
    EXPECT_NEAR(c.variant.obstacles[0].rho, c.plain.obstacles[0].rho, 1e-9);
    EXPECT_LT((c.variant.obstacles[0].repulsive_velocity - c.plain.obstacles[0].repulsive_velocity)
                  .norm(),
              1e-12);
  }
  // Passing beside the arm, 3 cm off the backbone: the swept capsule is closest straight to
  // the side, so the push is across the path (-y), not along it.
  const Compared passing =
      compareAtStraightArm(p, Obstacle::sphere("s", 0.01, {0.03, -0.045, 0.174}, {0.0, 0.05, 0.0}));
  EXPECT_TRUE(passing.variant.obstacles[0].active);
  EXPECT_NEAR(passing.variant.obstacles[0].rho, 0.03 - 0.01 - 0.015, 1e-6);
  EXPECT_LT((passing.variant.obstacles[0].gradient - Eigen::Vector3d(-1.0, 0.0, 0.0)).norm(), 1e-6);
}

TEST(AvoidanceController, LateralEscapeTurnsThePushOutOfTheObstaclesPath) {
  // A sphere heading along +x for a body point 3 cm ahead of it and 1 cm to the side (+y):
  // d rho / d p points mostly along the path; lateral = 0.5 removes half of that component.
  BodyDistance d;
  d.obstacle_point = Eigen::Vector3d(0.01, 0.0, 0.0);
  d.normal = Eigen::Vector3d(0.03, 0.01, 0.0).normalized();
  const Obstacle coming = Obstacle::sphere("s", 0.01, Eigen::Vector3d::Zero(), {0.02, 0.0, 0.0});
  const Eigen::Vector3d n = AvoidanceController::lateralNormal(coming, d, 0.5);
  const Eigen::Vector3d expected =
      (d.normal - 0.5 * d.normal.x() * Eigen::Vector3d::UnitX()).normalized();
  EXPECT_LT((n - expected).norm(), 1e-12);
  EXPECT_NEAR(n.norm(), 1.0, 1e-12);
  EXPECT_LT(n.x(), d.normal.x());  // less along the path
  EXPECT_GT(n.y(), d.normal.y());  // more to the side it is already on
  // lateral = 1: straight to the side; on the path itself a fixed side, perpendicular to the
  // path and to z.
  EXPECT_LT((AvoidanceController::lateralNormal(coming, d, 1.0) - Eigen::Vector3d::UnitY()).norm(),
            1e-12);
  BodyDistance on_path = d;
  on_path.normal = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d side = AvoidanceController::lateralNormal(coming, on_path, 1.0);
  EXPECT_NEAR(side.norm(), 1.0, 1e-12);
  EXPECT_NEAR(side.dot(Eigen::Vector3d::UnitX()), 0.0, 1e-12);
  EXPECT_NEAR(side.dot(Eigen::Vector3d::UnitZ()), 0.0, 1e-12);
  // Unchanged for a static or a receding obstacle.
  const Obstacle still = Obstacle::sphere("s", 0.01, Eigen::Vector3d::Zero());
  const Obstacle leaving = Obstacle::sphere("s", 0.01, Eigen::Vector3d::Zero(), {-0.02, 0, 0});
  EXPECT_EQ(AvoidanceController::lateralNormal(still, d, 0.5), d.normal);
  EXPECT_EQ(AvoidanceController::lateralNormal(leaving, d, 0.5), d.normal);
  // In a step: the diagnostics' gradient is the turned one, and 0 gives d rho / d p. Straight
  // arm along z; a sphere 2.5 cm beside segment 2 (+x), coming at it obliquely.
  AvoidanceParameters p = unlimited();
  p.lateral_escape = 0.5;
  const Obstacle toward = Obstacle::sphere("s", 0.01, {0.05, 0.0, 0.174}, {-0.02, 0.01, 0.0});
  const Compared c = compareAtStraightArm(p, toward);
  ASSERT_TRUE(c.plain.obstacles[0].active);
  EXPECT_LT((c.plain.obstacles[0].gradient + Eigen::Vector3d::UnitX()).norm(), 1e-6);  // away: -x
  BodyDistance measured;
  measured.normal = c.plain.obstacles[0].gradient;
  measured.obstacle_point = c.plain.obstacles[0].obstacle_point;
  const Eigen::Vector3d expected_step = AvoidanceController::lateralNormal(toward, measured, 0.5);
  EXPECT_LT((c.variant.obstacles[0].gradient - expected_step).norm(), 1e-12);
  EXPECT_LT(c.variant.obstacles[0].gradient.y(), -0.1);  // turned toward -y, out of the path
  EXPECT_NEAR(c.variant.obstacles[0].rho, c.plain.obstacles[0].rho, 1e-15);  // same distance
}

namespace {
/// A constrained local minimum: every tendon at a limit (a pose a hard dodge left behind in
/// obstacle_bottom), the target far. Defaults (unwind_delay 1 s, centering_gain 1 1/s) with the
/// priority combination, whose held tendons stay stuck in this pose; qp moves them off their
/// limits by itself.
struct BlockedCase {
  BlockedCase() : q(9), target(0.0215, 0.0214, 0.352) {
    p.combination = AvoidanceParameters::Combination::Priority;
    q << -0.03, 0.03, -0.03, -0.03, -0.03, 0.03, 0.03, 0.03, 0.03;
    delay_steps = static_cast<int>(std::lround(p.unwind_delay / p.dt));
  }
  AvoidanceParameters p;
  Eigen::VectorXd q;  // estimated state [m]
  Eigen::Vector3d target;
  int delay_steps = 0;  // unwind_delay in control steps
};
}  // namespace

TEST(AvoidanceController, UnwindsOutOfAConstrainedLocalMinimum) {
  const Kinematics kinematics{ManipulatorParameters{}};
  const BlockedCase blocked_case;
  const AvoidanceParameters& p = blocked_case.p;
  const Eigen::VectorXd& q = blocked_case.q;
  const Eigen::Vector3d& target = blocked_case.target;
  const int delay_steps = blocked_case.delay_steps;
  for (const bool obstacle_near : {false, true}) {
    AvoidanceController controller(kinematics, p);
    std::vector<Obstacle> obstacles;
    const ChainState chain(kinematics, q);
    if (obstacle_near) {
      obstacles.push_back(
          Obstacle::sphere("s", 0.01, chain.position({1, 0.5}) + Eigen::Vector3d(0.0, 0.0, 0.05)));
    }
    AvoidanceDiagnostics diag;
    Eigen::VectorXd u;
    for (int k = 0; k < delay_steps; ++k) {
      u = controller.step(q, 0.0, target, obstacles, &diag);
      EXPECT_FALSE(diag.unwinding) << "step " << k;
    }
    ASSERT_GT(diag.limits.saturated, 0);
    u = controller.step(q, 0.0, target, obstacles, &diag);
    if (obstacle_near) {
      // An obstacle within rho0 needs the arm: Eq. 14 as usual.
      EXPECT_TRUE(diag.obstacles[0].active);
      EXPECT_FALSE(diag.unwinding);
      continue;
    }
    EXPECT_TRUE(diag.unwinding);
    // u = k (l_mid - l): every tendon toward the middle, 30 mm/s from a limit.
    for (Eigen::Index j = 0; j < q.size(); ++j) {
      EXPECT_NEAR(u[j], -p.centering_gain * q[j], 1e-15) << j;
    }
    // It goes on until every tendon is within a quarter of its range of the middle.
    Eigen::VectorXd state = q;
    int steps = 0;
    while (diag.unwinding && steps < 1000) {
      state += p.dt * u;
      u = controller.step(state, 0.0, target, obstacles, &diag);
      ++steps;
    }
    EXPECT_FALSE(diag.unwinding);
    EXPECT_LE(state.cwiseAbs().maxCoeff(), 0.015 + 0.05 * p.dt);
  }
  // The qp combination (default) leaves this pose without unwinding: its bounds let every tendon
  // move back from its limit, and the tip reaches the target.
  AvoidanceController qp(kinematics, AvoidanceParameters{});
  Eigen::VectorXd state = q;
  AvoidanceDiagnostics diag;
  for (int k = 0; k < 400; ++k) {
    state += p.dt * qp.step(state, 0.0, target, {}, &diag);
    ASSERT_FALSE(diag.unwinding) << "step " << k;
  }
  EXPECT_LT((ChainState(kinematics, state).position(tipOf(2)) - target).norm(), 1e-3);
}

namespace {
/// The smallest clearance over the next `horizon` of the pose u held leads to (obstacles moved
/// ahead as far), sampled every 25 ms: how the escape is judged, measured independently.
double clearanceAhead(const Kinematics& kinematics, const AvoidanceParameters& p,
                      const Eigen::VectorXd& q, const Eigen::VectorXd& u,
                      const std::vector<Obstacle>& obstacles, double horizon) {
  CollisionWorld world(kinematics, p.body_radius);
  double worst = INFINITY;
  for (double tau = 0.025; tau <= horizon + 1e-9; tau += 0.025) {
    const ChainState chain(kinematics, (q + tau * u).cwiseMax(p.tendon_min).cwiseMin(p.tendon_max));
    world.updateBody(chain);
    world.setObstacles(obstaclesAt(obstacles, tau));
    worst = std::min(worst, world.minClearance());
  }
  return worst;
}

/// A pinned pose, recorded from an obstacles_multi trial run without the escape (evaluate
/// --timeseries): the dodge of a first sphere has left 8 tendons at their limits; a second sphere
/// is 9.7 mm from the estimated body, and every direction that increases rho is blocked.
struct PinnedCase {
  PinnedCase() : q(9), target(0.021539, 0.021368, 0.352002) {
    q << 0.03002, -0.03009, -0.03005, -0.03007, 0.03006, 0.03010, 0.01582, 0.03010, 0.03008;
    obstacles = {Obstacle::sphere("o0", 0.01, {-0.025391, -0.040542, 0.096727},
                                  {-0.018279, -0.020371, 0.00782}),
                 Obstacle::sphere("o1", 0.01, {0.030597, 0.006186, 0.042781},
                                  {-0.028184, 0.000356, 0.005549}),
                 Obstacle::sphere("o2", 0.01, {0.005860, 0.010571, 0.236112},
                                  {-0.018801, 0.005126, 0.001578})};
  }
  Eigen::VectorXd q;  // estimated state [m]
  Eigen::Vector3d target;
  std::vector<Obstacle> obstacles;
};
}  // namespace

TEST(AvoidanceController, ResetModesForgetsTheUnwinding) {
  // BlockedCase: after unwind_delay of a blocked attraction the controller unwinds;
  // resetModes() (a new target) starts the count again.
  const Kinematics kinematics{ManipulatorParameters{}};
  const BlockedCase c;
  const Eigen::VectorXd& q = c.q;
  const Eigen::Vector3d& target = c.target;
  const int delay_steps = c.delay_steps;
  AvoidanceController controller(kinematics, c.p);
  AvoidanceDiagnostics diag;
  for (int k = 0; k <= delay_steps; ++k) controller.step(q, 0.0, target, {}, &diag);
  ASSERT_TRUE(diag.unwinding);
  controller.resetModes();
  for (int k = 0; k < delay_steps; ++k) {
    controller.step(q, 0.0, target, {}, &diag);
    EXPECT_FALSE(diag.unwinding) << "step " << k;
  }
  controller.step(q, 0.0, target, {}, &diag);
  EXPECT_TRUE(diag.unwinding);
}

TEST(AvoidanceController, CommandSmoothingRemembersTheLastCommandUntilResetModes) {
  // The qp's mu^2 |u - u_prev|^2 pulls toward the command of the step before; resetModes()
  // forgets it, so that the next step is a new controller's.
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters p;
  p.command_smoothing = 0.5;
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  const Eigen::Vector3d first(0.05, 0.0, 0.30), second(-0.05, 0.02, 0.31);
  AvoidanceController fresh(kinematics, p);
  const Eigen::VectorXd u_fresh = fresh.step(q, 0.0, second, {});
  AvoidanceController controller(kinematics, p);
  const Eigen::VectorXd u_first = controller.step(q, 0.0, first, {});
  const Eigen::VectorXd u_smoothed = controller.step(q, 0.0, second, {});
  EXPECT_GT((u_smoothed - u_fresh).norm(), 1e-3 * u_fresh.norm());
  EXPECT_LT((u_smoothed - u_first).norm(), (u_fresh - u_first).norm());  // it lies nearer
  controller.step(q, 0.0, first, {});
  controller.resetModes();
  EXPECT_NEAR((controller.step(q, 0.0, second, {}) - u_fresh).norm(), 0.0, 1e-12);
}

namespace {
/// The largest speed |J_a u| of the PSPs of the body at q [m/s].
double fastestPsp(const Kinematics& kinematics, const Eigen::VectorXd& q,
                  const Eigen::VectorXd& u) {
  ChainState chain(kinematics, q);
  double fastest = 0.0;
  for (const BackbonePoint& p : kinematics.psps()) {
    fastest = std::max(fastest, (chain.jacobian(p) * u).norm());
  }
  return fastest;
}
}  // namespace

TEST(AvoidanceController, BodySpeedMaxScalesTheCommandAsAWhole) {
  // A far target: the attraction saturates the tendon velocity limit, and the fastest PSP
  // moves at 0.34 m/s. With body_speed_max the command keeps its direction and no PSP moves
  // faster.
  const Kinematics kinematics{ManipulatorParameters{}};
  Eigen::VectorXd q(9);
  q << 0.004, -0.002, -0.002, -0.003, 0.001, 0.002, 0.002, 0.001, -0.003;
  const Eigen::Vector3d target(0.12, -0.05, 0.22);
  AvoidanceParameters free_parameters;
  AvoidanceController free_controller(kinematics, free_parameters);
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd u_free = free_controller.step(q, 0.0, target, {}, &diag);
  EXPECT_EQ(diag.limits.body_speed_scale, 1.0);
  const double free_speed = fastestPsp(kinematics, q, u_free);
  ASSERT_GT(free_speed, 0.3);

  AvoidanceParameters capped_parameters;
  capped_parameters.body_speed_max = 0.1;
  // The default scope limits only escapes: this command, the combination's, is left alone.
  ASSERT_EQ(capped_parameters.body_speed_scope, AvoidanceParameters::BodySpeedScope::Escape);
  AvoidanceController escapes_only(kinematics, capped_parameters);
  EXPECT_EQ(escapes_only.step(q, 0.0, target, {}, &diag), u_free);
  EXPECT_EQ(diag.limits.body_speed_scale, 1.0);

  capped_parameters.body_speed_scope = AvoidanceParameters::BodySpeedScope::All;
  AvoidanceController capped_controller(kinematics, capped_parameters);
  const Eigen::VectorXd u = capped_controller.step(q, 0.0, target, {}, &diag);
  EXPECT_NEAR(fastestPsp(kinematics, q, u), 0.1, 1e-12);
  EXPECT_NEAR(diag.limits.body_speed_scale, 0.1 / free_speed, 1e-12);
  EXPECT_NEAR((u - diag.limits.body_speed_scale * u_free).norm(), 0.0, 1e-15);

  // A cap above what the command gives changes nothing.
  capped_parameters.body_speed_max = 2.0 * free_speed;
  AvoidanceController loose(kinematics, capped_parameters);
  EXPECT_EQ(loose.step(q, 0.0, target, {}, &diag), u_free);
  EXPECT_EQ(diag.limits.body_speed_scale, 1.0);
}

TEST(AvoidanceController, EscapesAPinnedPose) {
  // PinnedCase: without the escape the command stays at ~0 and the second sphere hits.
  const Kinematics kinematics{ManipulatorParameters{}};
  const PinnedCase pinned_case;
  const Eigen::VectorXd& q = pinned_case.q;
  const Eigen::Vector3d& target = pinned_case.target;
  const std::vector<Obstacle>& obstacles = pinned_case.obstacles;
  AvoidanceParameters off;
  off.escape_horizon = 0.0;
  AvoidanceController pinned(kinematics, off);
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd blocked = pinned.step(q, 0.027, target, obstacles, &diag);
  EXPECT_FALSE(diag.escaping);
  ASSERT_TRUE(diag.obstacles[1].active);
  EXPECT_LT(diag.obstacles[1].rho, 0.5 * off.rho0);
  EXPECT_LT(blocked.cwiseAbs().maxCoeff(), 1e-3);  // < 1 mm/s: the limits block the push

  const AvoidanceParameters on;  // the default: escape_horizon 2 s
  ASSERT_EQ(on.escape_horizon, 2.0);
  AvoidanceController escaping(kinematics, on);
  const Eigen::VectorXd u = escaping.step(q, 0.027, target, obstacles, &diag);
  EXPECT_TRUE(diag.escaping);
  // One tendon at full speed on top of the blocked command, within every limit.
  EXPECT_NEAR(u.cwiseAbs().maxCoeff(), on.tendon_velocity_max, 1e-12);
  int changed = 0;
  for (Eigen::Index j = 0; j < 9; ++j) {
    if (std::abs(u[j] - blocked[j]) > 1e-12) ++changed;
  }
  EXPECT_EQ(changed, 1);
  const Eigen::VectorXd limited = potential_field::limitCommand(q, u, on);
  EXPECT_TRUE(limited.isApprox(u, 1e-12));
  // Judged on a finer grid than the controller's 8 instants: it keeps more clearance ahead.
  EXPECT_GT(clearanceAhead(kinematics, on, q, u, obstacles, on.escape_horizon),
            clearanceAhead(kinematics, on, q, blocked, obstacles, on.escape_horizon) + 1e-3);
}

TEST(AvoidanceController, BodySpeedMaxSlowsAnEscapeInItsDirection) {
  // PinnedCase's escape (one tendon at full speed), with the cap at half its fastest PSP.
  const Kinematics kinematics{ManipulatorParameters{}};
  const PinnedCase pinned_case;
  AvoidanceParameters p;
  AvoidanceController free_controller(kinematics, p);
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd u_free = free_controller.step(pinned_case.q, 0.027, pinned_case.target,
                                                      pinned_case.obstacles, &diag);
  ASSERT_TRUE(diag.escaping);
  const double free_speed = fastestPsp(kinematics, pinned_case.q, u_free);
  p.body_speed_max = 0.5 * free_speed;
  AvoidanceController capped(kinematics, p);
  const Eigen::VectorXd u =
      capped.step(pinned_case.q, 0.027, pinned_case.target, pinned_case.obstacles, &diag);
  ASSERT_TRUE(diag.escaping);
  EXPECT_NEAR(diag.limits.body_speed_scale, 0.5, 1e-12);
  EXPECT_NEAR(fastestPsp(kinematics, pinned_case.q, u), p.body_speed_max, 1e-12);
  EXPECT_NEAR((u - 0.5 * u_free).norm(), 0.0, 1e-15);
}

TEST(AvoidanceController, TheEscapeWaitsWhileAFixedObstacleIsInRange) {
  // PinnedCase with a fixed box 1 cm beside the bottom segment, inside avoidance.rho0: the
  // pinned pose is not escaped from while the box is felt; the pin test ignores the box itself.
  const Kinematics kinematics{ManipulatorParameters{}};
  const PinnedCase pinned_case;
  std::vector<Obstacle> obstacles = pinned_case.obstacles;
  const ChainState chain(kinematics, pinned_case.q);
  Obstacle box;
  box.id = "box";
  box.shape = ObstacleShape::BOX;
  box.dimensions = {0.02, 0.02, 0.02};
  box.pose.translation() = chain.position({0, 0.3}) + Eigen::Vector3d(0.0, 0.035, 0.0);
  obstacles.push_back(box);
  AvoidanceController controller(kinematics, AvoidanceParameters{});
  AvoidanceDiagnostics diag;
  controller.step(pinned_case.q, 0.027, pinned_case.target, obstacles, &diag);
  ASSERT_TRUE(diag.obstacles[3].active);
  EXPECT_NEAR(diag.obstacles[3].rho, 0.01, 1e-3);
  EXPECT_FALSE(diag.obstacles[3].moves);
  EXPECT_FALSE(diag.escape_searched);
  EXPECT_FALSE(diag.escaping);
  // Out of its range of influence the box no longer holds the escape back.
  obstacles[3].range_of_influence = 0.5 * diag.obstacles[3].rho;
  AvoidanceController again(kinematics, AvoidanceParameters{});
  again.step(pinned_case.q, 0.027, pinned_case.target, obstacles, &diag);
  EXPECT_FALSE(diag.obstacles[3].active);
  EXPECT_TRUE(diag.escape_searched);
}

TEST(AvoidanceController, AnEscapeIsSearchedAgainWhileItsObstacleIsNear) {
  // The pinned state above, one step later: the escape moved a tendon off its limit, so the
  // ordinary command is no longer pinned and would send it back; a controller that escaped the
  // step before searches again, a fresh one does not.
  const Kinematics kinematics{ManipulatorParameters{}};
  const AvoidanceParameters p;
  const PinnedCase pinned_case;
  Eigen::VectorXd q = pinned_case.q;
  const Eigen::Vector3d& target = pinned_case.target;
  std::vector<Obstacle> obstacles = pinned_case.obstacles;
  AvoidanceController escaping(kinematics, p);
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd u = escaping.step(q, 0.027, target, obstacles, &diag);
  ASSERT_TRUE(diag.escaping);
  q += p.dt * u;
  for (Obstacle& o : obstacles) o = o.at(o.reference_time + p.dt);
  AvoidanceController fresh(kinematics, p);
  fresh.step(q, 0.027, target, obstacles, &diag);
  EXPECT_FALSE(diag.escape_searched);
  escaping.step(q, 0.027, target, obstacles, &diag);
  EXPECT_TRUE(diag.escape_searched);
}

TEST(AvoidanceController, VelocityLimitAloneIsNoPin) {
  // A sphere 4 mm from the middle segment of a relaxed arm: Eq. 13 asks for a push ~50 times
  // what the velocity limit allows, so the command realises a small fraction of it, but nothing
  // blocks its direction: no escape search (bench_avoidance's BM_ControlStepOneSphere state).
  const Kinematics kinematics{ManipulatorParameters{}};
  Eigen::VectorXd q(9);
  q << 0.004, -0.003, -0.001, -0.002, 0.004, -0.002, 0.001, 0.002, -0.003;
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d target = chain.position(tipOf(2)) + Eigen::Vector3d(0.01, 0.0, 0.0);
  const std::vector<Obstacle> obstacles = {Obstacle::sphere(
      "s", 0.01, chain.position({1, 0.5}) + Eigen::Vector3d(0.04, 0.0, 0.0), {-0.02, 0.0, 0.0})};
  AvoidanceParameters off;
  off.escape_horizon = 0.0;
  AvoidanceController with(kinematics, AvoidanceParameters{}), without(kinematics, off);
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd u = with.step(q, 0.0, target, obstacles, &diag);
  ASSERT_TRUE(diag.obstacles[0].active);
  const double wanted = diag.obstacles[0].gradient.dot(diag.obstacles[0].repulsive_velocity);
  EXPECT_GT(wanted, 10.0 * off.tendon_velocity_max);
  EXPECT_NEAR(u.cwiseAbs().maxCoeff(), off.tendon_velocity_max, 1e-12);  // at the limit
  EXPECT_FALSE(diag.escape_searched);
  EXPECT_EQ(u, without.step(q, 0.0, target, obstacles));
}

TEST(AvoidanceController, EscapeLeavesOrdinaryDodgesAlone) {
  // A relaxed arm and a sphere coming at its middle segment: the repulsion is realised, so the
  // escape never runs and the command is the same with or without it.
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters off;
  off.escape_horizon = 0.0;
  AvoidanceController with(kinematics, AvoidanceParameters{}), without(kinematics, off);
  const Eigen::Vector3d target = ChainState(kinematics, state()).position(tipOf(2));
  for (double x = 0.08; x > 0.025; x -= 0.005) {
    const std::vector<Obstacle> obstacles = {
        Obstacle::sphere("s", 0.01, {x, 0.0, 0.18}, {-0.02, 0.0, 0.0})};
    AvoidanceDiagnostics diag;
    const Eigen::VectorXd a = with.step(state(), 0.0, target, obstacles, &diag);
    EXPECT_FALSE(diag.escape_searched) << x;
    EXPECT_FALSE(diag.escaping) << x;
    EXPECT_EQ(a, without.step(state(), 0.0, target, obstacles)) << x;
  }
}

TEST(AvoidanceController, RejectsBadInputs) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters bad;
  bad.rho0 = -1.0;
  EXPECT_THROW(AvoidanceController(kinematics, bad), std::invalid_argument);
  AvoidanceController controller(kinematics, AvoidanceParameters{});
  const Eigen::Vector3d target(0.0, 0.0, 0.3);
  const std::vector<Obstacle> none;
  Eigen::VectorXd q = state();
  EXPECT_THROW(controller.step(Eigen::VectorXd::Zero(8), 0.0, target, none), std::invalid_argument);
  EXPECT_THROW(controller.step(Eigen::VectorXd::Zero(12), 0.0, target, none),
               std::invalid_argument);
  EXPECT_THROW(controller.step(Eigen::VectorXd(), 0.0, target, none), std::invalid_argument);
  q[4] = std::nan("");
  EXPECT_THROW(controller.step(q, 0.0, target, none), std::invalid_argument);
  q = state();
  EXPECT_THROW(controller.step(q, std::nan(""), target, none), std::invalid_argument);
  EXPECT_THROW(controller.step(q, -0.1, target, none), std::invalid_argument);
  EXPECT_THROW(controller.step(q, 0.0, Eigen::Vector3d(0, std::nan(""), 0), none),
               std::invalid_argument);
  Obstacle o = Obstacle::sphere("s", 0.01, {0.03, 0.0, 0.1});
  o.dimensions = {0.01, 0.02};
  EXPECT_THROW(controller.step(q, 0.0, target, {o}), std::invalid_argument);
  o = Obstacle::sphere("s", -0.01, {0.03, 0.0, 0.1});
  EXPECT_THROW(controller.step(q, 0.0, target, {o}), std::invalid_argument);
  o = Obstacle::sphere("s", 0.01, {std::nan(""), 0.0, 0.1});
  EXPECT_THROW(controller.step(q, 0.0, target, {o}), std::invalid_argument);
  o = Obstacle::sphere("s", 0.01, {0.03, 0.0, 0.1});
  o.range_of_influence = 0.5e-3;  // within avoidance.min_distance: Eq. 13 would pull
  try {
    controller.step(q, 0.0, target, {o});
    ADD_FAILURE() << "a range of influence below min_distance was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("obstacle 's'.range_of_influence = 0.0005 m is out of "
                                         "range: expected 0 or > avoidance.min_distance"),
              std::string::npos)
        << e.what();
  }
  try {
    controller.step(Eigen::VectorXd::Zero(8), 0.0, target, none);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("estimated state has 8 entries"), std::string::npos);
  }
}

TEST(AvoidanceController, AMovingTargetsVelocityIsFedForward) {
  // With the tip on the target, the tip task is the target's velocity alone: J u = v up to the
  // damping, in every combination; a closed gate stops it; a static target is step() without it.
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::VectorXd q = state();
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d tip = chain.position(tipOf(2));
  const Eigen::Matrix3Xd jacobian = chain.jacobian(tipOf(2));
  const Eigen::Vector3d v(0.01, -0.004, 0.002);
  for (const auto combination :
       {AvoidanceParameters::Combination::PaperSum, AvoidanceParameters::Combination::Priority,
        AvoidanceParameters::Combination::Qp}) {
    AvoidanceParameters p = unlimited();
    p.combination = combination;
    AvoidanceController controller(kinematics, p);
    AvoidanceDiagnostics diag;
    const Eigen::VectorXd u = controller.step(q, 0.0, tip, v, {}, &diag);
    EXPECT_NEAR((jacobian * u - v).norm(), 0.0, 0.02 * v.norm());
    EXPECT_NEAR((diag.attractive_velocity - v).norm(), 0.0, 1e-15);
    EXPECT_EQ(controller.step(q, 0.06, tip, v, {}).norm(), 0.0);  // gate closed (Eq. 15)
    const Eigen::Vector3d target(0.05, 0.05, 0.3);
    EXPECT_EQ(controller.step(q, 0.0, target, Eigen::Vector3d::Zero(), {}),
              controller.step(q, 0.0, target, {}));
  }
  AvoidanceController controller(kinematics, unlimited());
  EXPECT_THROW(controller.step(q, 0.0, tip, Eigen::Vector3d(NAN, 0.0, 0.0), {}),
               std::invalid_argument);
}

TEST(AvoidanceController, AHeldCommonModeLeavesOnlyThePretensionHold) {
  // An arm whose backbone cannot extend: the command's common part per segment only brings the
  // actuators' mean deviation to the pretension; the rest of it sums to zero per segment.
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters p = unlimited();
  p.centering_gain = 1.0;
  p.common_mode = AvoidanceParameters::CommonMode::Held;
  p.pretension = -0.002;
  p.pretension_gain = 2.0;
  AvoidanceController held(kinematics, p);
  const Eigen::Vector3d target(0.04, -0.03, 0.33);
  const std::vector<Obstacle> obstacles = {Obstacle::sphere("s", 0.01, {0.03, 0.0, 0.1})};
  Eigen::VectorXd actuators = state();
  actuators.segment<3>(3).array() += 0.005;  // segment 2's tendons paid out: slack
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd u = held.step(state(), Eigen::MatrixXd(), actuators, 0.0, target,
                                      Eigen::Vector3d::Zero(), obstacles, &diag);
  ASSERT_EQ(u.size(), 9);
  ASSERT_EQ(diag.limits.velocity_scale, 1.0);  // nothing scaled: u is the held command
  for (int s = 0; s < 3; ++s) {
    const double mean = actuators.segment<3>(3 * s).mean();
    EXPECT_NEAR(u.segment<3>(3 * s).mean(), 2.0 * (-0.002 - mean), 1e-12) << "segment " << s;
  }
  EXPECT_LT(u.segment<3>(3).mean(), -0.01);  // the slack segment is pulled taut
  // The differential part still moves the tip toward the target, as the free command does.
  AvoidanceParameters free_parameters = p;
  free_parameters.common_mode = AvoidanceParameters::CommonMode::Free;
  AvoidanceController free(kinematics, free_parameters);
  const Eigen::VectorXd u_free = free.step(state(), Eigen::MatrixXd(), actuators, 0.0, target,
                                           Eigen::Vector3d::Zero(), obstacles, nullptr);
  const ChainState at = kinematics.evaluate(state());
  const Eigen::Matrix3Xd j_tip = at.jacobian(tipOf(2));
  Eigen::VectorXd differential = u;
  for (int s = 0; s < 3; ++s) differential.segment<3>(3 * s).array() -= u.segment<3>(3 * s).mean();
  const Eigen::Vector3d toward = target - at.position(tipOf(2));
  EXPECT_GT((j_tip * differential).dot(toward), 0.0);
  EXPECT_GT((j_tip * u_free).dot(toward), 0.0);
  EXPECT_GT((u - u_free).norm(), 1e-6);
  // Without the actuators' state there is no pretension to hold (the estimate of such an arm
  // does not see it): refused.
  EXPECT_THROW(held.step(state(), 0.0, target, obstacles), std::invalid_argument);
}
