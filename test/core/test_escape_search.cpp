// Escape from a pinned pose: the pin test against closed forms, and the escape search, which
// takes a candidate only when it beats the command's predicted clearance by the margin.
#include "continuum_navigation/escape_search.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace continuum_navigation;

namespace {
constexpr double kVmax = 0.05;  // [m/s]

/// Push of a PSP that moves with the first three tendons, gradient +x, Eq. 13 push 1 m/s.
bool pinnedAt(double u_x, double velocity_scale = 1.0,
              const Eigen::Vector3d& repulsion = Eigen::Vector3d::UnitX()) {
  Eigen::Matrix3Xd j = Eigen::Matrix3Xd::Zero(3, 4);
  j.leftCols(3).setIdentity();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(4);
  u[0] = u_x;
  u[3] = 1.0;  // not seen by the PSP
  return pushPinned(Eigen::Vector3d::UnitX(), j, repulsion, velocity_scale, kVmax, u);
}

ObstacleInfluence influenceAt(double rho, bool active, bool moves = true,
                              double range_of_influence = 0.07) {
  ObstacleInfluence inf;
  inf.rho = rho;
  inf.active = active;
  inf.moves = moves;
  inf.range_of_influence = range_of_influence;
  inf.gradient = Eigen::Vector3d::UnitX();
  inf.repulsive_velocity = Eigen::Vector3d::UnitX();
  return inf;
}

/// The straight arm and a static sphere 4 cm beside its tip, or far below its base.
struct Case {
  explicit Case(bool beside_tip) : q(Eigen::VectorXd::Zero(9)), u(Eigen::VectorXd::Zero(9)) {
    const Eigen::Vector3d tip = ChainState(kinematics, q).position(tipOf(2));
    const Eigen::Vector3d centre =
        beside_tip ? Eigen::Vector3d(tip + Eigen::Vector3d(0.04, 0.0, 0.0))
                   : Eigen::Vector3d(0.0, 0.0, -0.5);
    // Slowly approaching: a fixed obstacle is a constraint of the search, not its subject.
    obstacles = {Obstacle::sphere("s", 0.01, centre, Eigen::Vector3d(-1e-4, 0.0, 0.0))};
    u.head(3) << 0.001, -0.002, 0.001;
  }
  Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters p;  // escape_horizon 2 s
  Eigen::VectorXd q, u;
  std::vector<Obstacle> obstacles;
};
}  // namespace

TEST(EscapeSearch, PushBelowAQuarterOfTheVelocityLimitedPushIsPinned) {
  // Wanted: min(1 m/s, v_max |n^T J|_1 = 0.05 m/s) = 0.05 m/s; pinned below 0.0125 m/s.
  EXPECT_TRUE(pinnedAt(-0.01));
  EXPECT_TRUE(pinnedAt(0.0124));
  EXPECT_FALSE(pinnedAt(0.0126));
  // After a uniform scaling to 1 %: wanted 0.01 m/s, pinned below 0.0025 m/s.
  EXPECT_TRUE(pinnedAt(0.0024, 0.01));
  EXPECT_FALSE(pinnedAt(0.0026, 0.01));
  // Nothing wanted along the gradient: never pinned.
  EXPECT_FALSE(pinnedAt(-0.01, 1.0, Eigen::Vector3d::UnitY()));
}

TEST(EscapeSearch, PinTestSeesOnlyActiveObstaclesWithinHalfOfRho0) {
  const AvoidanceParameters p;  // rho0 = 0.07 m
  const std::vector<Eigen::Matrix3Xd> jacobians(4, Eigen::Matrix3Xd::Identity(3, 3));
  const Eigen::VectorXd u = Eigen::Vector3d(-0.01, 0.0, 0.0);  // every push pinned
  const PinTest beyond = pinTest({influenceAt(0.036, true), influenceAt(0.01, false)}, jacobians,
                                 1, 1.0, p, u);
  EXPECT_FALSE(beyond.near);
  EXPECT_FALSE(beyond.pinned);
  const PinTest within = pinTest({influenceAt(0.036, true), influenceAt(0.034, true)}, jacobians,
                                 1, 1.0, p, u);
  EXPECT_TRUE(within.near);
  EXPECT_TRUE(within.pinned);
  const PinTest free = pinTest({influenceAt(0.034, true)}, jacobians, 1, 1.0, p,
                               Eigen::Vector3d(0.02, 0.0, 0.0));
  EXPECT_TRUE(free.near);
  EXPECT_FALSE(free.pinned);
}

TEST(EscapeSearch, PinTestCountsMovingObstaclesWithinHalfOfTheirOwnRange) {
  const AvoidanceParameters p;  // rho0 = 0.07 m
  const std::vector<Eigen::Matrix3Xd> jacobians(4, Eigen::Matrix3Xd::Identity(3, 3));
  const Eigen::VectorXd u = Eigen::Vector3d(-0.01, 0.0, 0.0);  // every push pinned
  // A fixed obstacle (a plate) pinning the push does not trigger the search.
  const PinTest fixed = pinTest({influenceAt(0.036, true), influenceAt(0.005, true, false)},
                                jacobians, 1, 1.0, p, u);
  EXPECT_FALSE(fixed.near);
  EXPECT_FALSE(fixed.pinned);
  // A range of influence of 2 cm: near within 1 cm, whatever avoidance.rho0 says.
  EXPECT_FALSE(pinTest({influenceAt(0.011, true, true, 0.02)}, jacobians, 1, 1.0, p, u).near);
  const PinTest short_range =
      pinTest({influenceAt(0.009, true, true, 0.02)}, jacobians, 1, 1.0, p, u);
  EXPECT_TRUE(short_range.near);
  EXPECT_TRUE(short_range.pinned);
}

TEST(EscapeSearch, InstantsSpanTheHorizonEvenly) {
  const Kinematics kinematics{ManipulatorParameters{}};
  const AvoidanceParameters p;
  const EscapeSearch search(kinematics, p);
  EXPECT_DOUBLE_EQ(search.instant(0), p.escape_horizon / kEscapeInstants);
  EXPECT_DOUBLE_EQ(search.instant(kEscapeInstants - 1), p.escape_horizon);
}

TEST(EscapeSearch, TakesOneTendonAtFullSpeedWhenItClearsByMoreThanTheMargin) {
  Case c(true);
  EscapeSearch search(c.kinematics, c.p);
  const Eigen::VectorXd escape = search.command(c.q, c.u, c.obstacles);
  ASSERT_NE(escape, c.u);
  // u with exactly one entry replaced by +-v_max.
  int changed = 0;
  for (Eigen::Index j = 0; j < escape.size(); ++j) {
    if (escape[j] == c.u[j]) continue;
    ++changed;
    EXPECT_EQ(std::abs(escape[j]), c.p.tendon_velocity_max);
  }
  EXPECT_EQ(changed, 1);
  search.moveAhead(c.obstacles);
  const double no_limit = -std::numeric_limits<double>::infinity();
  EXPECT_GT(search.predictedClearance(c.q, escape, no_limit),
            search.predictedClearance(c.q, c.u, no_limit) + kEscapeMargin);
}

TEST(EscapeSearch, KeepsTheCommandWhenNoCandidateClearsByTheMargin) {
  // Below the base the nearest body point is the fixed base: no move changes the clearance.
  Case c(false);
  EscapeSearch search(c.kinematics, c.p);
  EXPECT_EQ(search.command(c.q, c.u, c.obstacles), c.u);
}

TEST(EscapeSearch, PredictedClearanceIsTheWorstOverTheInstantsUnlessItGivesUp) {
  // The arm held still, the sphere beside the tip coming at 5 mm/s: 1.5 cm from the body now,
  // 5 mm less per second.
  Case c(true);
  c.u.setZero();
  c.obstacles[0].linear_velocity = Eigen::Vector3d(-0.005, 0.0, 0.0);
  EscapeSearch search(c.kinematics, c.p);
  search.moveAhead(c.obstacles);
  const double now = 0.04 - 0.01 - c.p.body_radius;
  EXPECT_NEAR(search.predictedClearance(c.q, c.u, -std::numeric_limits<double>::infinity()),
              now - 0.005 * c.p.escape_horizon, 1e-9);
  // Giving up above every clearance: the first instant is already at or below it.
  EXPECT_NEAR(search.predictedClearance(c.q, c.u, 1.0), now - 0.005 * search.instant(0), 1e-9);
}

TEST(EscapeSearch, AFixedObstacleIsAConstraintNotAClearanceToGain) {
  // The moving sphere beside the tip sets the clearance; a fixed plate far below the base does
  // not lower it, and one the body comes within min_distance of rules the candidate out.
  Case c(true);
  c.u.setZero();
  EscapeSearch search(c.kinematics, c.p);
  const double no_limit = -std::numeric_limits<double>::infinity();
  c.obstacles[0].linear_velocity = Eigen::Vector3d(-0.005, 0.0, 0.0);
  search.moveAhead(c.obstacles);
  const double alone = search.predictedClearance(c.q, c.u, no_limit);
  Obstacle plate;
  plate.id = "plate";
  plate.shape = ObstacleShape::BOX;
  plate.dimensions = {0.6, 0.6, 0.02};
  plate.pose.translation() = Eigen::Vector3d(0.0, 0.0, -0.06);  // 5 cm below the base plane
  std::vector<Obstacle> with_plate = c.obstacles;
  with_plate.push_back(plate);
  search.moveAhead(with_plate);
  EXPECT_DOUBLE_EQ(search.predictedClearance(c.q, c.u, no_limit), alone);
  // Raised into the body's bottom capsules: every candidate touches it.
  with_plate[1].pose.translation().z() = 0.0;
  search.moveAhead(with_plate);
  EXPECT_EQ(search.predictedClearance(c.q, c.u, no_limit), no_limit);
}
