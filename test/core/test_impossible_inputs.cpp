// The avoidance controller on inputs it cannot act on, closed loop on the exact model (the
// estimate is the state): an obstacle inside the estimated body or containing the arm holds it
// (u = 0, flagged) and the arm recovers once the obstacle is gone; a shallow overlap, and a
// sphere that came in through it, are pushed out within the velocity limit; an unreachable
// target leaves the tip at the closest point it reached, still and flagged with the remaining
// distance, where a reachable one is still reached; the length-limit count with every
// combination.
#include "continuum_navigation/avoidance_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace continuum_navigation;

namespace {
using Combination = AvoidanceParameters::Combination;
const Combination kCombinations[] = {Combination::PaperSum, Combination::Priority,
                                     Combination::Qp};

AvoidanceParameters withCombination(Combination combination) {
  AvoidanceParameters p;
  p.combination = combination;
  return p;
}

std::string nameOf(Combination combination) {
  return AvoidanceParameters::combinationName(combination);
}

Eigen::VectorXd bentState() {
  Eigen::VectorXd q(9);
  q << 0.004, -0.003, -0.001, -0.002, 0.004, -0.002, 0.001, 0.002, -0.003;
  return q;
}

Obstacle box(const std::string& id, double edge, const Eigen::Vector3d& centre) {
  Obstacle o;
  o.id = id;
  o.shape = ObstacleShape::BOX;
  o.dimensions = {edge, edge, edge};
  o.pose.translation() = centre;
  return o;
}

/// The closed loop on the exact model: q += dt u, the estimate is q, epsilon = 0.
struct Loop {
  Loop(const Kinematics& kinematics, const AvoidanceParameters& p, const Eigen::VectorXd& q0)
      : kinematics(&kinematics), controller(kinematics, p), q(q0) {}
  Eigen::VectorXd step(const Eigen::Vector3d& target, const std::vector<Obstacle>& obstacles) {
    u = controller.step(q, 0.0, target, obstacles, &diag);
    q += controller.parameters().dt * u;
    return u;
  }
  Eigen::Vector3d tip() const { return ChainState(*kinematics, q).position(tipOf(2)); }
  const Kinematics* kinematics;
  AvoidanceController controller;
  Eigen::VectorXd q, u;
  AvoidanceDiagnostics diag;
};
}  // namespace

TEST(ImpossibleInputs, AnObstacleInsideTheBodyHoldsTheArm) {
  const Kinematics kinematics{ManipulatorParameters{}};
  const ChainState chain(kinematics, bentState());
  const Eigen::Vector3d target = chain.position(tipOf(2)) + Eigen::Vector3d(0.03, 0.0, 0.0);
  const std::vector<Obstacle> inside = {
      Obstacle::sphere("near the base", 0.01, chain.position({0, 0.5})),
      Obstacle::sphere("middle", 0.01, chain.position({1, 0.5})),
      Obstacle::sphere("small", 0.005, chain.position({2, 0.5})),
      Obstacle::sphere("moving", 0.01, chain.position({1, 0.2}), {0.0, 0.0, 0.01}),
      box("box", 0.01, chain.position({1, 0.8}))};
  for (const Combination combination : kCombinations) {
    for (const Obstacle& o : inside) {
      Loop loop(kinematics, withCombination(combination), bentState());
      // A far obstacle too: only the one inside decides.
      const std::vector<Obstacle> obstacles = {Obstacle::sphere("far", 0.01, {1.0, 1.0, 1.0}), o};
      for (int k = 0; k < 40; ++k) {
        ASSERT_EQ(loop.step(target, obstacles), Eigen::VectorXd::Zero(9))
            << nameOf(combination) << " " << o.id << " step " << k;
        ASSERT_TRUE(loop.diag.obstacle_inside);
        ASSERT_FALSE(loop.diag.obstacles[0].inside);
        ASSERT_TRUE(loop.diag.obstacles[1].inside);
        ASSERT_EQ(loop.diag.obstacles[1].id, o.id);
        ASSERT_EQ(loop.diag.unlimited_command, Eigen::VectorXd::Zero(9));
      }
      EXPECT_EQ(loop.q, bentState());
    }
  }
}

TEST(ImpossibleInputs, ASphereOrBoxContainingTheArmHoldsIt) {
  // Larger than the workspace: every direction stays inside, so there is no way out to push.
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::Vector3d target(0.05, 0.0, 0.33);
  for (const Combination combination : kCombinations) {
    for (const Obstacle& o :
         {Obstacle::sphere("huge", 10.0, {0.1, 0.2, 0.3}), box("room", 20.0, {0.0, 0.0, 0.0})}) {
      Loop loop(kinematics, withCombination(combination), bentState());
      for (int k = 0; k < 200; ++k) {
        ASSERT_EQ(loop.step(target, {o}), Eigen::VectorXd::Zero(9))
            << nameOf(combination) << " " << o.id << " step " << k;
      }
      EXPECT_TRUE(loop.diag.obstacle_inside);
      EXPECT_TRUE(loop.diag.obstacles[0].inside);
      EXPECT_TRUE(loop.diag.obstacles[0].overlapping);
      EXPECT_LT(loop.diag.obstacles[0].rho, 0.0);
      EXPECT_EQ(loop.diag.limits.length_limited, 0);  // held where it was, off its limits
    }
  }
}

TEST(ImpossibleInputs, TheArmRecoversWhenTheObstacleLeaves) {
  const Kinematics kinematics{ManipulatorParameters{}};
  const ChainState chain(kinematics, bentState());
  const Eigen::Vector3d target(0.05, 0.0, 0.33);
  const Obstacle far = Obstacle::sphere("far", 0.01, {1.0, 1.0, 1.0});
  for (const Combination combination : kCombinations) {
    const AvoidanceParameters p = withCombination(combination);
    for (const bool removed : {true, false}) {
      Loop loop(kinematics, p, bentState());
      Obstacle inner = Obstacle::sphere("inner", 0.01, chain.position({1, 0.5}));
      for (int k = 0; k < 40; ++k) loop.step(target, {far, inner});
      ASSERT_TRUE(loop.diag.obstacle_inside);
      // Removed, or moved 0.5 m away: the next command is that of a controller that never saw
      // it.
      inner.pose.translation() += Eigen::Vector3d(0.5, 0.0, 0.0);
      const std::vector<Obstacle> after =
          removed ? std::vector<Obstacle>{far} : std::vector<Obstacle>{far, inner};
      AvoidanceController fresh(kinematics, p);
      const Eigen::VectorXd expected = fresh.step(loop.q, 0.0, target, after);
      const Eigen::VectorXd u = loop.step(target, after);
      EXPECT_FALSE(loop.diag.obstacle_inside) << nameOf(combination);
      EXPECT_GT(u.norm(), 1e-3) << nameOf(combination);
      EXPECT_LT((u - expected).norm(), 1e-15) << nameOf(combination);
      // And it goes on to the target.
      for (int k = 0; k < 400; ++k) loop.step(target, after);
      EXPECT_LT((loop.tip() - target).norm(), 1e-3) << nameOf(combination);
    }
  }
}

TEST(ImpossibleInputs, AShallowOverlapBacksOffWithinTheVelocityLimit) {
  // The obstacle reaches 5 mm into the body, not the backbone (an estimate a few millimetres off
  // beside a close obstacle looks like this): Eq. 13 pushes the body out, at most at the velocity
  // limit, it is out within a fraction of a second, and no tendon is driven to a limit.
  const Kinematics kinematics{ManipulatorParameters{}};
  const ChainState chain(kinematics, bentState());
  const Eigen::Vector3d side = chain.pose({1, 0.5}).linear().col(0);
  const Obstacle shallow =
      Obstacle::sphere("shallow", 0.01, chain.position({1, 0.5}) + 0.02 * side);
  const Eigen::Vector3d target = chain.position(tipOf(2));
  for (const Combination combination : kCombinations) {
    const AvoidanceParameters p = withCombination(combination);
    Loop loop(kinematics, p, bentState());
    loop.step(target, {shallow});
    EXPECT_TRUE(loop.diag.obstacles[0].overlapping) << nameOf(combination);
    EXPECT_FALSE(loop.diag.obstacles[0].inside);
    EXPECT_FALSE(loop.diag.obstacle_inside);
    EXPECT_NEAR(loop.u.cwiseAbs().maxCoeff(), p.tendon_velocity_max, 1e-12);
    int overlapping_steps = 1;
    for (int k = 0; k < 200; ++k) {
      loop.step(target, {shallow});
      ASSERT_LE(loop.u.cwiseAbs().maxCoeff(), p.tendon_velocity_max);
      ASSERT_EQ(loop.diag.limits.length_limited, 0) << nameOf(combination) << " step " << k;
      if (loop.diag.obstacles[0].overlapping) ++overlapping_steps;
    }
    EXPECT_LE(overlapping_steps * p.dt, 0.25) << nameOf(combination);
    EXPECT_GT(loop.diag.obstacles[0].rho, 0.0) << nameOf(combination);
  }
}

TEST(ImpossibleInputs, ASphereThatComesInThroughTheSurfaceIsPushedNotHeld) {
  // A collision under way (the sphere moved through the body's surface to its backbone, step by
  // step) is pushed out at the velocity limit; the same sphere first seen there is held.
  const Kinematics kinematics{ManipulatorParameters{}};
  const ChainState chain(kinematics, bentState());
  const Eigen::Vector3d side = chain.pose({1, 0.5}).linear().col(0);
  const Eigen::Vector3d target = chain.position(tipOf(2));
  for (const Combination combination : kCombinations) {
    const AvoidanceParameters p = withCombination(combination);
    AvoidanceController controller(kinematics, p);
    AvoidanceDiagnostics diag;
    Eigen::VectorXd u;
    for (const double offset : {0.03, 0.02, 0.01, 0.0}) {
      const Obstacle o = Obstacle::sphere("s", 0.01, chain.position({1, 0.5}) + offset * side);
      u = controller.step(bentState(), 0.0, target, {o}, &diag);
      EXPECT_FALSE(diag.obstacle_inside) << nameOf(combination) << " " << offset;
      EXPECT_NEAR(u.cwiseAbs().maxCoeff(), p.tendon_velocity_max, 1e-12) << offset;
    }
    EXPECT_LE(diag.obstacles[0].rho, -p.body_radius);  // it reaches the backbone
    AvoidanceController fresh(kinematics, p);
    const Obstacle o = Obstacle::sphere("s", 0.01, chain.position({1, 0.5}));
    EXPECT_EQ(fresh.step(bentState(), 0.0, target, {o}, &diag), Eigen::VectorXd::Zero(9));
    EXPECT_TRUE(diag.obstacle_inside);
  }
}

namespace {
/// How the tip behaves toward `target` over 20 s from the straight arm: its distance to the
/// target [m], the largest movement from `settled` [s] on [m], the steps that unwound, and the
/// diagnostics of the last step.
struct Settled {
  double distance = 0.0;
  double swing = 0.0;
  int unwinding_steps = 0;
  int unwindings = 0;         // unwinding episodes
  int unflagged_steps = 0;    // steps from `settled` on not flagged unreachable
  int length_limited = 0;     // of the last step
  int tendons_at_limits = 0;  // after the last step
  AvoidanceDiagnostics diag;
};

Settled settle(const Kinematics& kinematics, const AvoidanceParameters& p,
               const Eigen::Vector3d& target, double settled = 5.0) {
  Loop loop(kinematics, p, Eigen::VectorXd::Zero(9));
  Settled s;
  Eigen::Vector3d low = Eigen::Vector3d::Constant(INFINITY), high = -low;
  bool was_unwinding = false;
  const long settled_steps = std::lround(settled / p.dt);
  for (long k = 0; k < 800; ++k) {
    loop.step(target, {});
    if (loop.diag.unwinding) ++s.unwinding_steps;
    if (loop.diag.unwinding && !was_unwinding) ++s.unwindings;
    was_unwinding = loop.diag.unwinding;
    if (k >= settled_steps) {
      low = low.cwiseMin(loop.tip());
      high = high.cwiseMax(loop.tip());
      if (!loop.diag.target_unreachable) ++s.unflagged_steps;
    }
  }
  s.distance = (loop.tip() - target).norm();
  s.swing = (high - low).norm();
  s.diag = loop.diag;
  s.length_limited = loop.diag.limits.length_limited;
  for (Eigen::Index j = 0; j < loop.q.size(); ++j) {
    const bool at = loop.q[j] >= p.tendon_max - 1e-12 || loop.q[j] <= p.tendon_min + 1e-12;
    s.tendons_at_limits += at ? 1 : 0;
  }
  return s;
}
}  // namespace

TEST(ImpossibleInputs, ATargetOutOfReachLeavesTheTipStillAndFlagged) {
  // 1 m from the base, beyond the 0.45 m any pose reaches: the tip goes as close as the limits
  // let it and stays there, no unwinding, flagged unreachable with the distance left.
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::Vector3d target(1.0, 0.0, 0.2);
  const double reach = reachRadius(kinematics, AvoidanceParameters{});
  for (const Combination combination : kCombinations) {
    const AvoidanceParameters p = withCombination(combination);
    const Settled s = settle(kinematics, p, target);
    EXPECT_LT(s.swing, 1e-3) << nameOf(combination);
    EXPECT_EQ(s.unwinding_steps, 0) << nameOf(combination);
    EXPECT_EQ(s.unflagged_steps, 0) << nameOf(combination);
    EXPECT_TRUE(s.diag.target_unreachable);
    // The remaining distance is the tip's, and no pose gets closer than |p_d| - reach.
    EXPECT_NEAR(s.diag.target_distance, s.distance, 1e-9) << nameOf(combination);
    EXPECT_GT(s.distance, target.norm() - reach);
    EXPECT_LT(s.distance, target.norm() - reach + 0.08) << nameOf(combination);
    EXPECT_EQ(s.diag.unlimited_command, Eigen::VectorXd::Zero(9));  // held
    // Stopped at its limits: counted with every combination.
    EXPECT_GT(s.tendons_at_limits, 0);
    EXPECT_EQ(s.length_limited, s.tendons_at_limits) << nameOf(combination);
  }
}

TEST(ImpossibleInputs, ATargetWithinReachThatTheArmCannotReachIsUnwoundForOnce) {
  // Below the base: within 0.45 m, but no pose within the limits gets there. One unwinding
  // tries another way; blocked again no closer, the tip stays. (paper_sum's held tendons
  // chatter between limits there, so its blocked steps never last unwind_delay.)
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::Vector3d target(0.3, 0.0, -0.3);
  for (const Combination combination : {Combination::Priority, Combination::Qp}) {
    const AvoidanceParameters p = withCombination(combination);
    ASSERT_LT(target.norm(), reachRadius(kinematics, p));
    const Settled s = settle(kinematics, p, target, 10.0);
    EXPECT_EQ(s.unwindings, 1) << nameOf(combination);
    EXPECT_LT(s.swing, 1e-3) << nameOf(combination);
    EXPECT_EQ(s.unflagged_steps, 0) << nameOf(combination);
    EXPECT_GT(s.distance, 0.05) << nameOf(combination);
    EXPECT_NEAR(s.diag.target_distance, s.distance, 1e-9);
  }
}

TEST(ImpossibleInputs, AReachableTargetIsStillReached) {
  // The evaluator's target, one that takes a tendon to its limit, and one beside the base.
  const Kinematics kinematics{ManipulatorParameters{}};
  for (const Combination combination : kCombinations) {
    const AvoidanceParameters p = withCombination(combination);
    for (const Eigen::Vector3d& target : {Eigen::Vector3d(0.0215, 0.0214, 0.352),
                                         Eigen::Vector3d(0.3, 0.2, 0.1),
                                         Eigen::Vector3d(-0.3, 0.1, 0.0)}) {
      const Settled s = settle(kinematics, p, target);
      EXPECT_LT(s.distance, 1e-4) << nameOf(combination) << " " << target.transpose();
      EXPECT_EQ(s.unwinding_steps, 0) << nameOf(combination) << " " << target.transpose();
      EXPECT_EQ(s.unflagged_steps, 600) << nameOf(combination) << " " << target.transpose();
      EXPECT_FALSE(s.diag.target_unreachable);
      EXPECT_LT(s.swing, 1e-3);
    }
  }
}

TEST(ImpossibleInputs, TendonsAtALengthLimitAreCountedWithEveryCombination) {
  // Every tendon of segment 1 at a limit, the target pulling them further: the combinations
  // stop them there (qp by its bounds, the others by holding them) and each counts them.
  const Kinematics kinematics{ManipulatorParameters{}};
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  q.head(3) << 0.03, -0.03, -0.03;
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d target =
      chain.position(tipOf(2)) + 0.05 * (chain.position(tipOf(2)) - chain.position(tipOf(0)));
  for (const Combination combination : kCombinations) {
    AvoidanceController controller(kinematics, withCombination(combination));
    AvoidanceDiagnostics diag;
    const Eigen::VectorXd u = controller.step(q, 0.0, target, {}, &diag);
    EXPECT_GT(diag.limits.length_limited, 0) << nameOf(combination);
    EXPECT_GT(diag.limits.saturated, 0) << nameOf(combination);
    for (Eigen::Index j = 0; j < 3; ++j) {
      EXPECT_LE(std::abs(q[j] + controller.parameters().dt * u[j]), 0.03 + 1e-15);
    }
  }
}
