// Potential field (Eq. 12, 13, 15), damped pseudo-inverse, command limits and parameters.
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/simulation/parameter_table.hpp"
#include "continuum_navigation/potential_field.hpp"
#include "continuum_navigation/validation.hpp"

#include <gtest/gtest.h>
#include <Eigen/SVD>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include <unistd.h>

using namespace continuum_navigation;
using namespace continuum_navigation::potential_field;


namespace {
/// A file name in the temporary directory of this process alone: another user's run leaves
/// files of the same name there that this one could not overwrite.
std::string scratchFile(const std::string& name) {
  return testing::TempDir() + "continuum_navigation_" + std::to_string(::getpid()) + "_" + name;
}
}  // namespace

TEST(PotentialField, AttractionIsEquationTwelve) {
  const Eigen::Vector3d p(0.1, 0.0, 0.3), pd(0.05, 0.02, 0.28);
  const Eigen::Vector3d v = attractiveVelocity(p, pd, 2.0);
  EXPECT_LT((v - 2.0 * (pd - p)).norm(), 1e-15);
  EXPECT_NEAR(v.norm(), 2.0 * (pd - p).norm(), 1e-15);
  EXPECT_EQ(attractiveVelocity(p, pd, 2.0, 0.0).norm(), 0.0);
}

TEST(PotentialField, RepulsionIsEquationThirteen) {
  const double eta = 2e-7, rho0 = 0.07;
  for (double rho : {0.005, 0.01, 0.02, 0.05, 0.069}) {
    EXPECT_NEAR(repulsiveMagnitude(rho, eta, rho0, 1e-3),
                eta * (1.0 / rho - 1.0 / rho0) / (rho * rho), 1e-12);
  }
  // e.g. rho = 1 cm: 2e-7 (100 - 14.2857) / 1e-4 = 0.1714 m/s.
  EXPECT_NEAR(repulsiveMagnitude(0.01, eta, rho0, 1e-3), 0.17142857142857, 1e-12);
  const Eigen::Vector3d g = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  const Eigen::Vector3d v = repulsiveVelocity(0.02, g, eta, rho0, 1e-3);
  EXPECT_NEAR(v.normalized().dot(g), 1.0, 1e-15);  // along d rho / d p: away from the obstacle
  // Decreasing in rho, zero at and beyond rho0.
  EXPECT_GT(repulsiveMagnitude(0.01, eta, rho0, 1e-3), repulsiveMagnitude(0.011, eta, rho0, 1e-3));
  EXPECT_EQ(repulsiveMagnitude(rho0, eta, rho0, 1e-3), 0.0);
  EXPECT_EQ(repulsiveMagnitude(0.1, eta, rho0, 1e-3), 0.0);
  EXPECT_EQ(repulsiveVelocity(0.5, g, eta, rho0, 1e-3).norm(), 0.0);
  EXPECT_EQ(repulsiveVelocity(0.02, g, eta, rho0, 1e-3, 0.0).norm(), 0.0);
}

TEST(PotentialField, OverlapGivesTheStrongestFinitePush) {
  const double strongest = repulsiveMagnitude(1e-3, 2e-7, 0.07, 1e-3);
  for (double rho : {0.0, -1e-3, -0.02, -1.0}) {
    const double m = repulsiveMagnitude(rho, 2e-7, 0.07, 1e-3);
    EXPECT_TRUE(std::isfinite(m));
    EXPECT_DOUBLE_EQ(m, strongest);
  }
}

TEST(PotentialField, GateIsEquationFifteen) {
  EXPECT_EQ(gate(0.0, 0.06), 1.0);
  EXPECT_EQ(gate(0.0599, 0.06), 1.0);
  EXPECT_EQ(gate(0.06, 0.06), 0.0);
  EXPECT_EQ(gate(1.0, 0.06), 0.0);
  EXPECT_EQ(gate(std::nan(""), 0.06), 0.0);
}

TEST(PotentialField, DampedInverseApproachesPseudoInverse) {
  const Kinematics kinematics{ManipulatorParameters{}};
  Eigen::VectorXd q(9);
  q << 0.004, -0.003, 0.001, 0.002, 0.003, -0.006, -0.002, 0.001, 0.004;
  const Eigen::Matrix3Xd j = ChainState(kinematics, q).jacobian(tipOf(2));
  const Eigen::MatrixXd exact = j.transpose() * (j * j.transpose()).inverse();
  EXPECT_LT((dampedPseudoInverse(j, 1e-6) - exact).norm(), 1e-6 * exact.norm());
  const Eigen::Vector3d v(0.01, -0.02, 0.005);
  EXPECT_LT((dampedInverseTimes(j, v, 0.02) - dampedPseudoInverse(j, 0.02) * v).norm(), 1e-14);
  // Undamped it solves J u = v exactly; damped it still moves toward v.
  EXPECT_LT((j * dampedInverseTimes(j, v, 1e-9) - v).norm(), 1e-9);
  EXPECT_GT((j * dampedInverseTimes(j, v, 0.02)).dot(v), 0.0);
}

TEST(PotentialField, DampedInverseIsBoundedAtStraightArmAndSingularities) {
  const Kinematics kinematics{ManipulatorParameters{}};
  const ChainState straight(kinematics, Eigen::VectorXd::Zero(9));
  const double lambda = 0.02;
  std::vector<Eigen::Matrix3Xd> jacobians;
  for (const BackbonePoint& p : kinematics.psps()) jacobians.push_back(straight.jacobian(p));
  jacobians.push_back(straight.jacobian({0, 1e-4}));  // almost at the base: J ~ 0
  jacobians.push_back(Eigen::Matrix3Xd::Zero(3, 9));
  Eigen::Matrix3Xd rank_one = Eigen::Matrix3Xd::Zero(3, 9);
  rank_one.row(0).setOnes();
  jacobians.push_back(rank_one);
  for (const Eigen::Matrix3Xd& j : jacobians) {
    const Eigen::MatrixXd inv = dampedPseudoInverse(j, lambda);
    ASSERT_TRUE(inv.allFinite());
    const double gain = Eigen::JacobiSVD<Eigen::MatrixXd>(inv).singularValues()(0);
    EXPECT_LE(gain, 1.0 / (2.0 * lambda) * (1.0 + 1e-12));
  }
}

TEST(PotentialField, LimitsKeepDirectionAndNeverExceedBounds) {
  AvoidanceParameters p;
  p.tendon_min = -0.02;
  p.tendon_max = 0.025;
  p.tendon_velocity_max = 0.04;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> state(-0.02, 0.025), speed(-1.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    Eigen::VectorXd q(9), u(9);
    for (int i = 0; i < 9; ++i) {
      q[i] = state(rng);
      u[i] = speed(rng) * (trial % 2 ? 0.03 : 3.0);
    }
    if (trial % 7 == 0) q[trial % 9] = p.tendon_max;  // exactly at a limit
    LimitReport report;
    const Eigen::VectorXd v = limitCommand(q, u, p, &report);
    EXPECT_LE(v.cwiseAbs().maxCoeff(), p.tendon_velocity_max);
    const Eigen::VectorXd next = q + p.dt * v;
    EXPECT_LE(next.maxCoeff(), p.tendon_max);
    EXPECT_GE(next.minCoeff(), p.tendon_min);
    for (int i = 0; i < 9; ++i) {
      EXPECT_GE(v[i] * u[i], 0.0);  // never reverses a tendon
      EXPECT_LE(std::abs(v[i]), std::abs(u[i]) + 1e-18);
    }
    if (report.length_limited == 0) {
      EXPECT_LT((v - report.velocity_scale * u).norm(), 1e-15);  // same direction
    }
  }
  // A tendon already beyond its limit may only move back.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9), u = Eigen::VectorXd::Zero(9);
  q[0] = 0.03;
  u[0] = 0.01;
  u[1] = -0.01;
  EXPECT_EQ(limitCommand(q, u, p)[0], 0.0);
  u[0] = -0.01;
  EXPECT_EQ(limitCommand(q, u, p)[0], -0.01);
  EXPECT_THROW(limitCommand(q, Eigen::VectorXd::Zero(6), p), std::invalid_argument);
}

TEST(PotentialField, LimitsCountTheTendonsAtALengthLimitAfterTheStep) {
  const AvoidanceParameters p;  // limits +-30 mm, v_max 50 mm/s, dt 25 ms
  Eigen::VectorXd q(6), u(6);
  q << 0.0299, 0.03, 0.03, 0.031, -0.03, 0.0;
  u << 0.01, 0.0, -0.01, 0.0, -0.02, 0.01;
  // 0: cut at the limit; 1: at the limit, staying; 2: at the limit, moving back in; 3: beyond
  // the limit, staying; 4: at the lower limit, pushed further; 5: mid-range.
  LimitReport report;
  const Eigen::VectorXd v = limitCommand(q, u, p, &report);
  EXPECT_EQ(report.length_limited, 4);
  EXPECT_NEAR(q[0] + p.dt * v[0], p.tendon_max, 1e-15);
  EXPECT_EQ(v[2], -0.01);
  // Every tendon exactly where a combination's bound leaves it (q + dt u at the limit, up to
  // rounding): all counted.
  Eigen::VectorXd at = Eigen::VectorXd::LinSpaced(6, -0.02, 0.02);
  Eigen::VectorXd to_limit = (Eigen::VectorXd::Constant(6, p.tendon_max) - at) / p.dt;
  to_limit = to_limit.cwiseMin(p.tendon_velocity_max);
  at = Eigen::VectorXd::Constant(6, p.tendon_max) - p.dt * to_limit;
  limitCommand(at, to_limit, p, &report);
  EXPECT_EQ(report.length_limited, 6);
  limitCommand(Eigen::VectorXd::Zero(6), Eigen::VectorXd::Zero(6), p, &report);
  EXPECT_EQ(report.length_limited, 0);
}

namespace {
void expectRejected(const std::string& field, double value, const std::string& fragment) {
  AvoidanceParameters p;
  ParameterTable table;
  table.bindFields(&p);
  table.set("avoidance." + field, validation::formatValue(value));
  try {
    p.validate();
    FAIL() << "accepted avoidance." << field << " = " << value;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(AvoidanceParameters, DefaultsAreTableOneAndValid) {
  const AvoidanceParameters p;
  EXPECT_EQ(p.c, 2.0);
  EXPECT_EQ(p.eta, 2e-7);
  EXPECT_EQ(p.rho0, 0.07);
  EXPECT_EQ(p.omega, 0.06);
  EXPECT_NO_THROW(p.validate());
  AvoidanceParameters off = p;
  off.eta = 0.0;  // avoidance disabled, for comparisons
  EXPECT_NO_THROW(off.validate());
}

TEST(AvoidanceParameters, RejectsBadValuesNamingTheField) {
  expectRejected("c", -1.0, "parameter 'avoidance.c' = -1 is out of range");
  expectRejected("eta", std::nan(""), "'avoidance.eta' = nan");
  expectRejected("rho0", 0.0, "'avoidance.rho0' = 0");
  expectRejected("omega", -0.06, "'avoidance.omega'");
  expectRejected("body_radius", 0.0, "'avoidance.body_radius'");
  expectRejected("min_distance", 0.08, "'avoidance.min_distance' = 0.08");
  expectRejected("damping", 0.0, "'avoidance.damping'");
  expectRejected("tendon_max", -0.04, "'avoidance.tendon_max' = -0.04");
  expectRejected("tendon_velocity_max", 0.0, "'avoidance.tendon_velocity_max'");
  expectRejected("dt", 0.0, "'avoidance.dt'");
  expectRejected("approach_gain", -1.0, "'avoidance.approach_gain' = -1");
  expectRejected("prediction_horizon", -0.5, "'avoidance.prediction_horizon' = -0.5");
  expectRejected("unwind_delay", -1.0, "'avoidance.unwind_delay' = -1");
  expectRejected("repulsion_weight", 0.0, "'avoidance.repulsion_weight' = 0");
  expectRejected("lateral_escape", 1.5, "'avoidance.lateral_escape' = 1.5");
  expectRejected("escape_horizon", -1.0, "'avoidance.escape_horizon' = -1");
  expectRejected("uncertainty_margin", -1.0, "'avoidance.uncertainty_margin' = -1");
  expectRejected("model_error_margin", 2.0, "'avoidance.model_error_margin' = 2");
  expectRejected("pretension", 0.001, "'avoidance.pretension' = 0.001 is out of range");
  expectRejected("pretension", -0.05, "'avoidance.pretension' = -0.05");  // below tendon_min
  expectRejected("pretension_gain", 0.0, "'avoidance.pretension_gain' = 0");
  expectRejected("command_smoothing", 101.0, "'avoidance.command_smoothing' = 101");
  expectRejected("command_smoothing", -0.1, "'avoidance.command_smoothing' = -0.1");
  expectRejected("body_speed_max", -0.2, "'avoidance.body_speed_max' = -0.2");
  expectRejected("body_speed_max", std::nan(""), "'avoidance.body_speed_max' = nan");
  AvoidanceParameters p;
  ParameterTable table;
  table.bindFields(&p);
  EXPECT_THROW(table.set("avoidance.rho_0", "1"), std::invalid_argument);
  EXPECT_THROW(table.set("avoidance.rho0", "near"), std::invalid_argument);
  EXPECT_THROW(table.set("avoidance.combination", "sum"), std::invalid_argument);
  EXPECT_THROW(table.set("avoidance.tendon_limits", "encoders"), std::invalid_argument);
  EXPECT_THROW(table.set("avoidance.common_mode", "fixed"), std::invalid_argument);
  try {
    table.set("avoidance.body_speed_scope", "tip");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'avoidance.body_speed_scope' = 'tip'"),
              std::string::npos);
    EXPECT_NE(std::string(e.what()).find("escape, all"), std::string::npos);
  }
  // 24 numbers, the combination, the tendon limits, the common mode and the speed scope
  EXPECT_EQ(table.keys().size(), 28u);
  table.set("avoidance.rho0", "0.05");
  table.set("avoidance.combination", "paper_sum");
  EXPECT_EQ(p.rho0, 0.05);
  EXPECT_EQ(p.combination, AvoidanceParameters::Combination::PaperSum);
  EXPECT_EQ(table.get("avoidance.combination"), "paper_sum");
  table.set("avoidance.combination", "qp");
  EXPECT_EQ(p.combination, AvoidanceParameters::Combination::Qp);
  table.set("avoidance.tendon_limits", "actuators");
  EXPECT_EQ(p.tendon_limits, AvoidanceParameters::TendonLimits::Actuators);
  table.set("avoidance.common_mode", "held");
  EXPECT_EQ(p.common_mode, AvoidanceParameters::CommonMode::Held);
  EXPECT_EQ(table.get("avoidance.body_speed_scope"), "escape");
  table.set("avoidance.body_speed_scope", "all");
  EXPECT_EQ(p.body_speed_scope, AvoidanceParameters::BodySpeedScope::All);
  EXPECT_EQ(table.get("avoidance.common_mode"), "held");
}

TEST(AvoidanceParameters, ReadsTheConfigFile) {
  AvoidanceParameters p = readParameterFile<AvoidanceParameters>("config/avoidance.yaml");
  AvoidanceParameters defaults;
  ParameterTable read, built_in;
  read.bindFields(&p);
  built_in.bindFields(&defaults);
  for (const std::string& key : built_in.keys()) EXPECT_EQ(read.get(key), built_in.get(key)) << key;
  const std::string bad = scratchFile("avoidance_bad.yaml");
  std::ofstream(bad) << "avoidance:\n  rho_zero: 0.1\n";
  EXPECT_THROW(readParameterFile<AvoidanceParameters>(bad), std::invalid_argument);
  std::ofstream(bad) << "avoidance:\n  rho0: abc\n";
  EXPECT_THROW(readParameterFile<AvoidanceParameters>(bad), std::invalid_argument);
  std::ofstream(bad) << "avoidance:\n  rho0: -1\n";
  EXPECT_THROW(readParameterFile<AvoidanceParameters>(bad), std::invalid_argument);
  EXPECT_THROW(readParameterFile<AvoidanceParameters>("/nonexistent.yaml"), std::invalid_argument);
  EXPECT_EQ(p.combination, defaults.combination);
  std::remove(bad.c_str());
}

TEST(AvoidanceParameters, CombinationIsANamedOption) {
  using C = AvoidanceParameters::Combination;
  EXPECT_EQ(AvoidanceParameters{}.combination, C::Qp);
  EXPECT_EQ(AvoidanceParameters::parseCombination("paper_sum"), C::PaperSum);
  EXPECT_EQ(AvoidanceParameters::parseCombination("priority"), C::Priority);
  EXPECT_EQ(AvoidanceParameters::parseCombination("qp"), C::Qp);
  EXPECT_EQ(AvoidanceParameters::combinationName(C::Qp), "qp");
  EXPECT_EQ(AvoidanceParameters::combinationName(C::PaperSum), "paper_sum");
  try {
    AvoidanceParameters::parseCombination("sum");
    FAIL() << "accepted 'sum'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "'avoidance.combination' = 'sum' is not valid: expected one of paper_sum, "
                  "priority, qp"),
              std::string::npos)
        << e.what();
  }
  AvoidanceParameters p;
  p.combination = static_cast<C>(7);
  EXPECT_THROW(p.validate(), std::invalid_argument);
  const std::string file = scratchFile("avoidance_combination.yaml");
  std::ofstream(file) << "avoidance:\n  combination: paper_sum\n";
  EXPECT_EQ(readParameterFile<AvoidanceParameters>(file).combination, C::PaperSum);
  std::ofstream(file) << "avoidance:\n  combination: priorty\n";
  EXPECT_THROW(readParameterFile<AvoidanceParameters>(file), std::invalid_argument);
  std::remove(file.c_str());
}

TEST(AvoidanceParameters, TendonLimitsIsANamedOption) {
  using L = AvoidanceParameters::TendonLimits;
  EXPECT_EQ(AvoidanceParameters{}.tendon_limits, L::Estimate);
  EXPECT_EQ(AvoidanceParameters::parseTendonLimits("actuators"), L::Actuators);
  EXPECT_EQ(AvoidanceParameters::tendonLimitsName(L::Estimate), "estimate");
  try {
    AvoidanceParameters::parseTendonLimits("encoders");
    FAIL() << "accepted 'encoders'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'avoidance.tendon_limits' = 'encoders' is not valid: "
                                         "expected one of estimate, actuators"),
              std::string::npos)
        << e.what();
  }
}
