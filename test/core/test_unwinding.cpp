// Unwinding out of a constrained local minimum: the blocked-step count, the trigger after
// unwind_delay / dt blocked steps, the exit within a quarter of the range of the middle, the
// blocked test itself, and the stall where unwinding cannot help (a target out of reach, or the
// same blocked distance again after an unwinding).
#include "continuum_navigation/unwinding.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace continuum_navigation;

namespace {
constexpr double kFar = 0.1;  // a blocked tip's distance to its target [m]

/// unwind_delay in control steps.
int delaySteps(const AvoidanceParameters& p) {
  return static_cast<int>(std::lround(p.unwind_delay / p.dt));
}

/// An Unwinding that has just started (delaySteps blocked steps).
Unwinding started(const AvoidanceParameters& p) {
  Unwinding unwinding(p);
  for (int k = 0; k < delaySteps(p); ++k) unwinding.countStep(true, kFar, true);
  return unwinding;
}
}  // namespace

TEST(Unwinding, StartsAfterUnwindDelayOfBlockedSteps) {
  const AvoidanceParameters p;  // unwind_delay 1 s, dt 25 ms: 40 steps
  ASSERT_EQ(delaySteps(p), 40);
  Unwinding unwinding(p);
  for (int k = 1; k < delaySteps(p); ++k) {
    unwinding.countStep(true, kFar, true);
    EXPECT_FALSE(unwinding.active()) << k;
    EXPECT_EQ(unwinding.blockedSteps(), k);
  }
  unwinding.countStep(true, kFar, true);
  EXPECT_TRUE(unwinding.active());
  EXPECT_EQ(unwinding.blockedSteps(), 0);  // the count starts again
}

TEST(Unwinding, AFreeStepRestartsTheCount) {
  const AvoidanceParameters p;
  Unwinding unwinding(p);
  for (int k = 1; k < delaySteps(p); ++k) unwinding.countStep(true, kFar, true);
  unwinding.countStep(false, kFar, true);
  EXPECT_EQ(unwinding.blockedSteps(), 0);
  for (int k = 1; k < delaySteps(p); ++k) unwinding.countStep(true, kFar, true);
  EXPECT_FALSE(unwinding.active());
  unwinding.countStep(true, kFar, true);
  EXPECT_TRUE(unwinding.active());
}

TEST(Unwinding, NeverStartsWithoutDelayOrCentering) {
  AvoidanceParameters no_delay;
  no_delay.unwind_delay = 0.0;
  AvoidanceParameters no_centering;
  no_centering.centering_gain = 0.0;
  for (const AvoidanceParameters& p : {no_delay, no_centering}) {
    Unwinding unwinding(p);
    for (int k = 0; k < 1000; ++k) unwinding.countStep(true, kFar, true);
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
  unwinding.countStep(true, kFar, true);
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

TEST(Unwinding, BlockedNeedsAnOpenGateNoObstacleHeldTendonsLittleProgressAndAFarTip) {
  const double little = kBlockedAttractionFraction - 0.01;
  EXPECT_TRUE(attractionBlocked(1.0, false, 1, little, kFar));
  EXPECT_FALSE(attractionBlocked(0.0, false, 1, little, kFar));
  EXPECT_FALSE(attractionBlocked(1.0, true, 1, little, kFar));
  EXPECT_FALSE(attractionBlocked(1.0, false, 0, little, kFar));
  EXPECT_FALSE(attractionBlocked(1.0, false, 1, kBlockedAttractionFraction, kFar));
  // A tip at the target: the centering outweighs the small attraction there; nothing to unwind.
  EXPECT_FALSE(attractionBlocked(1.0, false, 1, little, kTargetReachedDistance));
  EXPECT_TRUE(attractionBlocked(1.0, false, 1, little, 1.01 * kTargetReachedDistance));
}

namespace {
/// Ends an unwinding under way: the tendons are back near the middle.
void endUnwinding(const AvoidanceParameters& p, Unwinding* unwinding) {
  ASSERT_TRUE(unwinding->active());
  EXPECT_FALSE(unwinding->continues(tendonMidRange(p, 9), false, 1.0));
  ASSERT_FALSE(unwinding->active());
}

/// Counts unwind_delay of blocked steps with the tip `distance` [m] from the target.
void blockFor(const AvoidanceParameters& p, double distance, bool reachable,
              Unwinding* unwinding) {
  for (int k = 0; k < delaySteps(p); ++k) unwinding->countStep(true, distance, reachable);
}
}  // namespace

TEST(Unwinding, UnwindsAgainOnlyWhenTheLastUnwindingGotTheTipCloser) {
  const AvoidanceParameters p;
  Unwinding unwinding = started(p);  // blocked kFar from the target
  EXPECT_EQ(unwinding.bestBlockedDistance(), kFar);
  EXPECT_FALSE(unwinding.stalled());
  endUnwinding(p, &unwinding);
  // Blocked again, less than kUnwindImprovement closer: the same minimum, no second unwinding.
  blockFor(p, kFar - 0.9 * kUnwindImprovement, true, &unwinding);
  EXPECT_FALSE(unwinding.active());
  EXPECT_TRUE(unwinding.stalled());
  for (int k = 0; k < 10 * delaySteps(p); ++k) unwinding.countStep(true, kFar, true);
  EXPECT_FALSE(unwinding.active());
  EXPECT_TRUE(unwinding.stalled());
  EXPECT_EQ(unwinding.blockedSteps(), 0);  // no count while stalled
  // The attraction moves the tip again (e.g. the target moved): the stall is over.
  unwinding.countStep(false, kFar, true);
  EXPECT_FALSE(unwinding.stalled());
  // Blocked more than kUnwindImprovement closer than the best blocked pose: unwinding helped.
  const double closer = unwinding.bestBlockedDistance() - 1.1 * kUnwindImprovement;
  blockFor(p, closer, true, &unwinding);
  EXPECT_TRUE(unwinding.active());
  EXPECT_FALSE(unwinding.stalled());
  EXPECT_EQ(unwinding.bestBlockedDistance(), closer);
}

TEST(Unwinding, ATargetOutOfReachStallsWithoutUnwinding) {
  const AvoidanceParameters p;
  Unwinding unwinding(p);
  for (int k = 1; k < delaySteps(p); ++k) unwinding.countStep(true, 0.6, false);
  EXPECT_FALSE(unwinding.stalled());  // only after unwind_delay
  unwinding.countStep(true, 0.6, false);
  EXPECT_FALSE(unwinding.active());
  EXPECT_TRUE(unwinding.stalled());
  EXPECT_EQ(unwinding.bestBlockedDistance(), 0.6);
}

TEST(Unwinding, ForgettingTheBlockedPosesAllowsAnotherUnwinding) {
  // After an obstacle acted the blocked pose is a dodge's, not the attraction's.
  const AvoidanceParameters p;
  Unwinding unwinding = started(p);
  endUnwinding(p, &unwinding);
  blockFor(p, kFar, true, &unwinding);
  ASSERT_TRUE(unwinding.stalled());
  unwinding.forgetBlockedPoses();
  EXPECT_FALSE(unwinding.stalled());
  EXPECT_TRUE(std::isinf(unwinding.bestBlockedDistance()));
  blockFor(p, kFar, true, &unwinding);
  EXPECT_TRUE(unwinding.active());
  // reset() forgets them too.
  unwinding.reset();
  EXPECT_TRUE(std::isinf(unwinding.bestBlockedDistance()));
  EXPECT_FALSE(unwinding.stalled());
}

TEST(Unwinding, NeverStallsWithoutDelayOrCentering) {
  AvoidanceParameters no_delay;
  no_delay.unwind_delay = 0.0;
  AvoidanceParameters no_centering;
  no_centering.centering_gain = 0.0;
  for (const AvoidanceParameters& p : {no_delay, no_centering}) {
    Unwinding unwinding(p);
    for (int k = 0; k < 1000; ++k) unwinding.countStep(true, kFar, false);
    EXPECT_FALSE(unwinding.stalled());
    EXPECT_FALSE(unwinding.active());
  }
}

TEST(Unwinding, ReachRadiusHoldsEveryBackbonePoint) {
  // N (L + tendon_max): the straight arm with every tendon at its upper limit reaches it.
  const Kinematics kinematics{ManipulatorParameters{}};
  const AvoidanceParameters p;
  const double reach = reachRadius(kinematics, p);
  EXPECT_NEAR(reach, 3 * (0.12 + 0.03), 1e-15);
  const ChainState longest(kinematics, Eigen::VectorXd::Constant(9, p.tendon_max));
  EXPECT_NEAR(longest.position(tipOf(2)).norm(), reach, 1e-12);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> tendon(p.tendon_min, p.tendon_max);
  for (int trial = 0; trial < 500; ++trial) {
    Eigen::VectorXd q(9);
    for (Eigen::Index j = 0; j < 9; ++j) q[j] = tendon(rng);
    const ChainState chain(kinematics, q);
    for (const BackbonePoint& b : kinematics.backboneSamples()) {
      ASSERT_LE(chain.position(b).norm(), reach * (1.0 + 1e-12));
    }
  }
}
