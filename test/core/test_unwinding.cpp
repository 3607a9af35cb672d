// Unwinding out of a constrained local minimum: the blocked-step count, the trigger after
// unwind_delay / dt blocked steps, the exit within a quarter of the range of the middle, and the
// blocked test itself.
#include "continuum_navigation/unwinding.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace continuum_navigation;

namespace {
/// unwind_delay in control steps.
int delaySteps(const AvoidanceParameters& p) {
  return static_cast<int>(std::lround(p.unwind_delay / p.dt));
}

/// An Unwinding that has just started (delaySteps blocked steps).
Unwinding started(const AvoidanceParameters& p) {
  Unwinding unwinding(p);
  for (int k = 0; k < delaySteps(p); ++k) unwinding.countStep(true);
  return unwinding;
}
}  // namespace

TEST(Unwinding, StartsAfterUnwindDelayOfBlockedSteps) {
  const AvoidanceParameters p;  // unwind_delay 1 s, dt 25 ms: 40 steps
  ASSERT_EQ(delaySteps(p), 40);
  Unwinding unwinding(p);
  for (int k = 1; k < delaySteps(p); ++k) {
    unwinding.countStep(true);
    EXPECT_FALSE(unwinding.active()) << k;
    EXPECT_EQ(unwinding.blockedSteps(), k);
  }
  unwinding.countStep(true);
  EXPECT_TRUE(unwinding.active());
  EXPECT_EQ(unwinding.blockedSteps(), 0);  // the count starts again
}

TEST(Unwinding, AFreeStepRestartsTheCount) {
  const AvoidanceParameters p;
  Unwinding unwinding(p);
  for (int k = 1; k < delaySteps(p); ++k) unwinding.countStep(true);
  unwinding.countStep(false);
  EXPECT_EQ(unwinding.blockedSteps(), 0);
  for (int k = 1; k < delaySteps(p); ++k) unwinding.countStep(true);
  EXPECT_FALSE(unwinding.active());
  unwinding.countStep(true);
  EXPECT_TRUE(unwinding.active());
}

TEST(Unwinding, NeverStartsWithoutDelayOrCentering) {
  AvoidanceParameters no_delay;
  no_delay.unwind_delay = 0.0;
  AvoidanceParameters no_centering;
  no_centering.centering_gain = 0.0;
  for (const AvoidanceParameters& p : {no_delay, no_centering}) {
    Unwinding unwinding(p);
    for (int k = 0; k < 1000; ++k) unwinding.countStep(true);
    EXPECT_FALSE(unwinding.active());
  }
}

TEST(Unwinding, EndsOnceEveryTendonIsWithinAQuarterOfTheRangeOfTheMiddle) {
  // An asymmetric range: middle 0.01 m, a quarter of the range 0.01 m.
  AvoidanceParameters p;
  p.tendon_min = -0.01;
  p.tendon_max = 0.03;
  Unwinding unwinding = started(p);
  ASSERT_TRUE(unwinding.active());
  Eigen::VectorXd q = Eigen::VectorXd::Constant(6, 0.01);
  q[4] = 0.01 - 0.011;  // one tendon still beyond the quarter
  EXPECT_TRUE(unwinding.continues(q, false, 1.0));
  q[4] = 0.01 + 0.011;
  EXPECT_TRUE(unwinding.continues(q, false, 1.0));
  q[4] = 0.01 - 0.009;
  EXPECT_FALSE(unwinding.continues(q, false, 1.0));
  EXPECT_FALSE(unwinding.active());
  // Once ended it stays ended, wherever the tendons are.
  q[4] = 0.03;
  EXPECT_FALSE(unwinding.continues(q, false, 1.0));
}

TEST(Unwinding, EndsWhenAnObstacleIsActiveOrTheGateCloses) {
  const AvoidanceParameters p;
  const Eigen::VectorXd far_out = Eigen::VectorXd::Constant(9, p.tendon_max);
  Unwinding obstacle = started(p);
  EXPECT_TRUE(obstacle.continues(far_out, false, 1.0));
  EXPECT_FALSE(obstacle.continues(far_out, true, 1.0));
  Unwinding gate = started(p);
  EXPECT_FALSE(gate.continues(far_out, false, 0.0));
}

TEST(Unwinding, ResetForgetsTheCountAndTheUnwinding) {
  const AvoidanceParameters p;
  Unwinding unwinding = started(p);
  unwinding.countStep(true);
  unwinding.reset();
  EXPECT_FALSE(unwinding.active());
  EXPECT_EQ(unwinding.blockedSteps(), 0);
  EXPECT_FALSE(unwinding.continues(Eigen::VectorXd::Constant(9, p.tendon_max), false, 1.0));
}

TEST(Unwinding, MidRangeIsTheMiddleOfTheLimits) {
  AvoidanceParameters p;
  p.tendon_min = -0.01;
  p.tendon_max = 0.03;
  EXPECT_LT((tendonMidRange(p, 4) - Eigen::VectorXd::Constant(4, 0.01)).norm(), 1e-15);
}

TEST(Unwinding, AttractionRealisedIsTheShareOfTheWantedTipVelocity) {
  // J_e = [I 0]: the tip moves with the first three tendons.
  Eigen::Matrix3Xd j_e = Eigen::Matrix3Xd::Zero(3, 5);
  j_e.leftCols(3).setIdentity();
  Eigen::VectorXd u(5);
  u << 0.3, 5.0, 0.0, 7.0, -2.0;  // across the wanted velocity and outside J_e: no share
  EXPECT_DOUBLE_EQ(attractionRealised(j_e, Eigen::Vector3d(2.0, 0.0, 0.0), u), 0.15);
  EXPECT_DOUBLE_EQ(attractionRealised(j_e, Eigen::Vector3d(0.0, -5.0, 0.0), u), -1.0);
  EXPECT_EQ(attractionRealised(j_e, Eigen::Vector3d::Zero(), u), 1.0);  // nothing wanted
}

TEST(Unwinding, BlockedNeedsAnOpenGateNoObstacleHeldTendonsAndLittleProgress) {
  const double little = kBlockedAttractionFraction - 0.01;
  EXPECT_TRUE(attractionBlocked(1.0, false, 1, little));
  EXPECT_FALSE(attractionBlocked(0.0, false, 1, little));
  EXPECT_FALSE(attractionBlocked(1.0, true, 1, little));
  EXPECT_FALSE(attractionBlocked(1.0, false, 0, little));
  EXPECT_FALSE(attractionBlocked(1.0, false, 1, kBlockedAttractionFraction));
}
