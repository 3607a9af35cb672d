// The combinations of the attraction and the repulsions (Eq. 14 and its variants) on hand-built
// Jacobians: the choice from the parameters, closed forms, held tendons and the qp bounds.
#include "continuum_navigation/combination_paper_sum.hpp"
#include "continuum_navigation/combination_priority.hpp"
#include "continuum_navigation/combination_qp.hpp"
#include "continuum_navigation/potential_field.hpp"
#include "continuum_navigation/task_combination.hpp"

#include <gtest/gtest.h>

using namespace continuum_navigation;
using Combination = AvoidanceParameters::Combination;

namespace {
/// Limits far beyond what the tests command (the centering is off: commandOf passes none).
AvoidanceParameters wide(Combination combination) {
  AvoidanceParameters p;
  p.combination = combination;
  p.tendon_min = -1.0;
  p.tendon_max = 1.0;
  p.tendon_velocity_max = 10.0;
  return p;
}

/// One tip task: J_e = [1 1 0; 0 0 1; 0 0 0], v_e = +x.
TaskTerms tipTask() {
  TaskTerms terms;
  Eigen::Matrix3Xd j_e = Eigen::Matrix3Xd::Zero(3, 3);
  j_e << 1, 1, 0, 0, 0, 1, 0, 0, 0;
  terms.jacobians = {j_e};
  terms.velocities = {Eigen::Vector3d::UnitX()};
  return terms;
}

/// The tip and one obstacle both moving with the tendons as identity: v_e = -x, v_a = +x / 2.
TaskTerms opposedTasks(AvoidanceDiagnostics* diag) {
  TaskTerms terms;
  terms.jacobians = {Eigen::Matrix3Xd::Identity(3, 3), Eigen::Matrix3Xd::Identity(3, 3)};
  terms.velocities = {-Eigen::Vector3d::UnitX(), 0.5 * Eigen::Vector3d::UnitX()};
  ObstacleInfluence inf;
  inf.active = true;
  inf.gradient = Eigen::Vector3d::UnitX();
  diag->obstacles = {inf};
  return terms;
}

Eigen::VectorXd commandOf(const AvoidanceParameters& p, const Eigen::VectorXd& q,
                          const TaskTerms& terms, AvoidanceDiagnostics* diag) {
  return makeTaskCombination(p)->command(q, 1.0, terms, Eigen::VectorXd::Zero(q.size()), diag);
}
}  // namespace

TEST(TaskCombination, TheParametersChooseTheImplementation) {
  const auto paper_sum = makeTaskCombination(wide(Combination::PaperSum));
  const auto priority = makeTaskCombination(wide(Combination::Priority));
  const auto qp = makeTaskCombination(wide(Combination::Qp));
  EXPECT_NE(dynamic_cast<PaperSumCombination*>(paper_sum.get()), nullptr);
  EXPECT_NE(dynamic_cast<PriorityCombination*>(priority.get()), nullptr);
  EXPECT_NE(dynamic_cast<QpCombination*>(qp.get()), nullptr);
  EXPECT_EQ(dynamic_cast<QpCombination*>(priority.get()), nullptr);
}

TEST(TaskCombination, HeldTendonIsHeldAtItsLimitAndTheOthersSolveAgain) {
  // Free: u = J^T (J J^T + lambda^2 I)^-1 x = (1, 1, 0) / (2 + lambda^2). Tendon 0 one tenth of
  // a step short of its limit travels up to it; tendon 1 alone then realises x: 1 / (1 + l^2).
  for (const Combination combination : {Combination::PaperSum, Combination::Priority}) {
    const AvoidanceParameters p = wide(combination);
    const double l2 = p.damping * p.damping;
    AvoidanceDiagnostics free_diag, held_diag;
    const Eigen::VectorXd q_free = Eigen::VectorXd::Zero(3);
    const Eigen::VectorXd u_free = commandOf(p, q_free, tipTask(), &free_diag);
    EXPECT_LT((u_free - Eigen::Vector3d(1.0, 1.0, 0.0) / (2.0 + l2)).norm(), 1e-12);
    EXPECT_EQ(free_diag.limits.saturated, 0);
    Eigen::VectorXd q_held = q_free;
    q_held[0] = p.tendon_max - 0.1 * p.dt;
    const Eigen::VectorXd u_held = commandOf(p, q_held, tipTask(), &held_diag);
    EXPECT_EQ(u_held[0], (p.tendon_max - q_held[0]) / p.dt);
    EXPECT_NEAR(u_held[1], 1.0 / (1.0 + l2), 1e-12);
    EXPECT_EQ(u_held[2], 0.0);
    EXPECT_EQ(held_diag.limits.saturated, 1);
  }
}

TEST(TaskCombination, PaperSumAddsOneDampedInversePerTask) {
  const AvoidanceParameters p = wide(Combination::PaperSum);
  AvoidanceDiagnostics diag;
  const TaskTerms terms = opposedTasks(&diag);
  const Eigen::VectorXd u = commandOf(p, Eigen::VectorXd::Zero(3), terms, &diag);
  const Eigen::VectorXd repulsion =
      potential_field::dampedInverseTimes(terms.jacobians[1], terms.velocities[1], p.damping);
  EXPECT_EQ(diag.obstacles[0].tendon_velocity, repulsion);
  // The attraction cancels the repulsion: the sum moves toward the obstacle.
  const double l2 = p.damping * p.damping;
  EXPECT_NEAR(u[0], -0.5 / (1.0 + l2), 1e-12);
}

TEST(TaskCombination, PriorityRealisesTheRepulsionFirst) {
  // u_R = x / 2 / (1 + l^2); the attraction acts only in N_R = diag(l^2 / (1 + l^2), 1, 1).
  const AvoidanceParameters p = wide(Combination::Priority);
  const double l2 = p.damping * p.damping;
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd u = commandOf(p, Eigen::VectorXd::Zero(3), opposedTasks(&diag), &diag);
  EXPECT_NEAR(diag.obstacles[0].tendon_velocity[0], 0.5 / (1.0 + l2), 1e-12);
  EXPECT_NEAR(u[0], 0.5 / (1.0 + l2) - l2 / ((1.0 + l2) * (1.0 + l2)), 1e-12);
  EXPECT_GT(u[0], 0.0);
}

TEST(TaskCombination, QpCountsTheBoundsItStopsAt) {
  AvoidanceParameters p = wide(Combination::Qp);
  p.tendon_velocity_max = 0.05;
  TaskTerms terms;
  terms.jacobians = {Eigen::Matrix3Xd::Identity(3, 3)};
  terms.velocities = {Eigen::Vector3d(1.0, 0.001, 0.0)};
  // Far from the length limits: tendon 0 stops at v_max, tendon 1 realises its task.
  AvoidanceDiagnostics velocity;
  const Eigen::VectorXd u = commandOf(p, Eigen::VectorXd::Zero(3), terms, &velocity);
  EXPECT_NEAR(u[0], p.tendon_velocity_max, 1e-9);
  EXPECT_NEAR(u[1], 0.001 / (1.0 + p.damping * p.damping), 1e-9);
  EXPECT_EQ(velocity.limits.velocity_limited, 1);
  EXPECT_EQ(velocity.limits.saturated, 0);
  // A step short of the upper length limit: the length bound stops it instead.
  AvoidanceDiagnostics length;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(3);
  q[0] = p.tendon_max - 0.5 * p.tendon_velocity_max * p.dt;
  const Eigen::VectorXd u_length = commandOf(p, q, terms, &length);
  EXPECT_NEAR(u_length[0], 0.5 * p.tendon_velocity_max, 1e-9);
  EXPECT_EQ(length.limits.saturated, 1);
  EXPECT_EQ(length.limits.velocity_limited, 0);
}

TEST(TaskCombination, QpCommandSmoothingPullsTowardTheLastCommand) {
  // A tip task that leaves tendon 2 to the damping alone: without smoothing u_2 = 0; with
  // mu^2 |u - u_prev|^2 the minimiser of lambda^2 u_2^2 + mu^2 (u_2 - p_2)^2 is
  // mu^2 p_2 / (lambda^2 + mu^2), and the realised tip task barely moves.
  AvoidanceParameters p = wide(Combination::Qp);
  p.command_smoothing = 0.5;
  TaskTerms terms = tipTask();
  AvoidanceDiagnostics diag;
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(3);
  const Eigen::VectorXd cold = commandOf(p, q, terms, &diag);  // no previous command: off
  // From rest it is slower: (J^T J + (lambda^2 + mu^2) I) u = J^T v.
  terms.previous_command = Eigen::Vector3d(0.0, 0.0, 0.0);
  const double lambda2 = p.damping * p.damping, mu2 = 0.25;
  EXPECT_NEAR(cold[0], 1.0 / (2.0 + lambda2), 1e-9);
  EXPECT_NEAR(commandOf(p, q, terms, &diag)[0], 1.0 / (2.0 + lambda2 + mu2), 1e-9);
  terms.previous_command = Eigen::Vector3d(0.0, 0.0, 2.0);  // tendon 2 was moving
  terms.jacobians[0].row(1).setZero();                       // and nothing asks it to stop
  const Eigen::VectorXd u = commandOf(p, q, terms, &diag);
  EXPECT_NEAR(u[2], mu2 * 2.0 / (lambda2 + mu2), 1e-9);
  // A previous command of another size (a new arm) is ignored, never read out of range.
  terms.previous_command = Eigen::VectorXd::Ones(6);
  EXPECT_NEAR(commandOf(p, q, terms, &diag)[2], 0.0, 1e-12);
  // The smoothing is the qp's term: the other combinations do not read it.
  AvoidanceParameters priority = wide(Combination::Priority);
  priority.command_smoothing = 0.5;
  terms.previous_command = Eigen::Vector3d(0.0, 0.0, 2.0);
  EXPECT_NEAR(commandOf(priority, q, terms, &diag)[2], 0.0, 1e-12);
}
