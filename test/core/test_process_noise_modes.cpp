// Interacting multiple model over the process noise (Ekf::setProcessNoiseModes): identical modes
// are the plain EKF, a still arm is believed still, a walking arm keeps the large mode, a chain
// that rarely leaves the nominal mode believes it where the data cannot tell, and bad mode
// settings are refused by name.
#include "continuum_navigation/ekf.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/simulation/em_tracker.hpp"
#include "random_arm.hpp"
#include "zero_input_batch.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <random>
#include <string>

using namespace continuum_navigation;

namespace {
using test::segments;
using test::uniformState;

/// Final largest tendon error [m] and final probability of the first (nominal) mode of a filter
/// with Q = q tracking a truth that walks by truth_walk per step, 5 mm tracker noise.
struct StaticRun {
  double error;
  double nominal_probability;
};
StaticRun trackStaticArm(int seed, double q, double truth_walk, const std::vector<double>& scales,
                         int steps, double nominal_switch = 0.0) {
  const Kinematics kin(segments(3));
  Ekf ekf(kin, q, 2.5e-5, 0.1);
  ekf.setProcessNoiseModes(scales, 0.01, nominal_switch);
  std::mt19937_64 rng(static_cast<unsigned>(seed));
  Eigen::VectorXd truth = uniformState(9, 0.02, &rng);
  ekf.reset(truth + uniformState(9, 0.002, &rng), 4e-6 * Eigen::MatrixXd::Identity(9, 9));
  TrackerParameters tp;
  tp.seed = static_cast<unsigned>(seed) + 100;
  EmTracker tracker(kin, tp);
  std::normal_distribution<double> walk(0.0, std::sqrt(truth_walk));
  for (int k = 0; k < steps; ++k) {
    for (int i = 0; i < 9 && truth_walk > 0.0; ++i) truth[i] += walk(rng);
    ekf.predict(Eigen::VectorXd::Zero(9), 0.025);
    ekf.update(tracker.measure(truth).positions, {true, true, true});
  }
  return {(ekf.state() - truth).cwiseAbs().maxCoeff(), ekf.modeProbabilities()[0]};
}
}  // namespace

TEST(ProcessNoiseModes, IdenticalModesAreThePlainFilter) {
  // Two modes with the same Q mix and weigh to the one filter they both are.
  const Kinematics kin(segments(2));
  Ekf plain(kin, 1e-8, 2.5e-5, 0.1);
  Ekf twins(kin, 1e-8, 2.5e-5, 0.1);
  twins.setProcessNoiseModes({1.0, 1.0}, 0.05);
  std::mt19937_64 rng(4);
  const Eigen::VectorXd truth = uniformState(6, 0.02, &rng);
  const Eigen::MatrixXd p0 = 1.3e-4 * Eigen::MatrixXd::Identity(3, 3);
  plain.reset(Eigen::VectorXd::Zero(3), p0);
  twins.reset(Eigen::VectorXd::Zero(3), p0);
  TrackerParameters tp;
  tp.seed = 5;
  EmTracker tracker(kin, tp);
  for (int k = 0; k < 300; ++k) {
    if (k == 100) {
      plain.addSegment(Eigen::Vector3d::Zero(), p0);
      twins.addSegment(Eigen::Vector3d::Zero(), p0);
    }
    const int n = plain.numSegments();
    const Eigen::VectorXd u = 1e-3 * Eigen::VectorXd::Ones(3 * n);
    const Eigen::VectorXd y = tracker.measure(truth).positions.head(3 * n);
    plain.predict(u, 0.025);
    twins.predict(u, 0.025);
    plain.update(y, std::vector<bool>(n, true));
    twins.update(y, std::vector<bool>(n, true));
  }
  EXPECT_LT((plain.state() - twins.state()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((plain.covariance() - twins.covariance()).cwiseAbs().maxCoeff(),
            1e-9 * plain.covariance().cwiseAbs().maxCoeff());
  EXPECT_NEAR(twins.modeProbabilities()[0], 0.5, 1e-12);
}

TEST(ProcessNoiseModes, AStillArmIsBelievedStill) {
  // Q = 1e-8 lets the tendons walk 0.1 mm per sample; the arm does not move. The small mode
  // (Q / 100) wins, and the estimate averages more readings than the plain filter's steady state.
  double plain_error = 0.0, modes_error = 0.0, nominal = 0.0;
  const int runs = 12;
  for (int seed = 1; seed <= runs; ++seed) {
    plain_error += trackStaticArm(seed, 1e-8, 0.0, {1.0}, 800).error / runs;
    const StaticRun imm = trackStaticArm(seed, 1e-8, 0.0, {1.0, 0.01}, 800);
    modes_error += imm.error / runs;
    nominal += imm.nominal_probability / runs;
  }
  EXPECT_LT(nominal, 0.2);
  EXPECT_LT(modes_error, 0.7 * plain_error);
}

TEST(ProcessNoiseModes, AWalkingArmKeepsTheLargeMode) {
  // The truth walks with the Q of the nominal mode: that mode carries the estimate.
  double nominal = 0.0, plain_error = 0.0, modes_error = 0.0;
  const int runs = 8;
  for (int seed = 1; seed <= runs; ++seed) {
    plain_error += trackStaticArm(seed, 1e-7, 1e-7, {1.0}, 400).error / runs;
    const StaticRun imm = trackStaticArm(seed, 1e-7, 1e-7, {1.0, 0.01}, 400);
    nominal += imm.nominal_probability / runs;
    modes_error += imm.error / runs;
  }
  EXPECT_GT(nominal, 0.8);
  EXPECT_LT(modes_error, 1.2 * plain_error);
}

TEST(ProcessNoiseModes, AChainThatRarelyLeavesTheNominalModeStartsAtItsStationaryProbabilities) {
  const Kinematics kin(segments(1));
  Ekf ekf(kin, 1e-8, 2.5e-5, 0.1);
  ekf.reset(Eigen::Vector3d::Zero(), 1e-4 * Eigen::Matrix3d::Identity());
  ekf.setProcessNoiseModes({1.0, 0.01, 1e-4}, 0.01, 0.001);
  // p_0 s_0 = (1 - p_0) s / (M - 1): p_0 = 0.01 / (0.01 + 2 x 0.001).
  EXPECT_NEAR(ekf.modeProbabilities()[0], 0.01 / 0.012, 1e-15);
  EXPECT_NEAR(ekf.modeProbabilities()[1], 0.001 / 0.012, 1e-15);
  EXPECT_NEAR(ekf.modeProbabilities()[2], 0.001 / 0.012, 1e-15);
  // Without readings the chain stays where it is.
  for (int k = 0; k < 50; ++k) ekf.predict(Eigen::Vector3d::Zero(), 0.025);
  EXPECT_NEAR(ekf.modeProbabilities()[0], 0.01 / 0.012, 1e-12);
  ekf.setProcessNoiseModes({1.0, 0.01}, 0.01);  // 0: as often as the others
  EXPECT_EQ(ekf.modeProbabilities()[0], 0.5);
}

TEST(ProcessNoiseModes, AWalkTooSmallToSeeKeepsTheNominalModeWhenItIsRarelyLeft) {
  // Q = 1e-10 walks 10 um per sample, invisible under 5 mm noise in 10 s: the likelihoods cannot
  // tell the modes apart, and the mixture follows the chain's prior. The symmetric chain gives
  // the small mode half the weight (a covariance too small for the walk); one that leaves the
  // nominal mode 30 times less often keeps it.
  double symmetric = 0.0, rare = 0.0;
  const int runs = 6;
  for (int seed = 1; seed <= runs; ++seed) {
    symmetric += trackStaticArm(seed, 1e-10, 1e-10, {1.0, 0.01}, 400).nominal_probability / runs;
    rare += trackStaticArm(seed, 1e-10, 1e-10, {1.0, 0.01}, 400, 3e-4).nominal_probability / runs;
  }
  EXPECT_LT(symmetric, 0.7);
  EXPECT_GT(rare, 0.9);
}

TEST(ProcessNoiseModes, AStillArmIsBelievedStillEvenWhenTheNominalModeIsRarelyLeft) {
  // The data that show a still arm outweigh the prior: the small mode still wins at Q = 1e-8.
  double nominal = 0.0;
  const int runs = 6;
  for (int seed = 1; seed <= runs; ++seed) {
    nominal += trackStaticArm(seed, 1e-8, 0.0, {1.0, 0.01}, 800, 3e-4).nominal_probability / runs;
  }
  EXPECT_LT(nominal, 0.2);
}

TEST(ProcessNoiseModes, TheMixtureCovarianceStaysSymmetricPositiveDefinite) {
  const Kinematics kin(segments(3));
  Ekf ekf(kin, 1e-8, 2.5e-5, 0.1);
  ekf.setProcessNoiseModes({1.0, 0.1, 0.01}, 0.02);
  std::mt19937_64 rng(6);
  const Eigen::VectorXd truth = uniformState(9, 0.02, &rng);
  ekf.reset(Eigen::VectorXd::Zero(9), 1.3e-4 * Eigen::MatrixXd::Identity(9, 9));
  TrackerParameters tp;
  tp.seed = 7;
  EmTracker tracker(kin, tp);
  for (int k = 0; k < 2000; ++k) {
    ekf.predict(Eigen::VectorXd::Zero(9), 0.025);
    ekf.update(tracker.measure(truth).positions, {k % 3 != 0, true, k % 7 != 0});
    ASSERT_NEAR(ekf.modeProbabilities().sum(), 1.0, 1e-12);
  }
  EXPECT_LT((ekf.covariance() - ekf.covariance().transpose()).cwiseAbs().maxCoeff(), 1e-20);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(ekf.covariance());
  EXPECT_GT(eigen.eigenvalues().minCoeff(), 0.0);
  EXPECT_LT((ekf.state() - truth).cwiseAbs().maxCoeff(), 2e-3);
}

TEST(ProcessNoiseModes, BadModesAreRefusedByName) {
  const Kinematics kin(segments(1));
  Ekf ekf(kin, 1e-8, 2.5e-5, 0.1);
  const auto message = [&](const std::vector<double>& scales, double switching) {
    try {
      ekf.setProcessNoiseModes(scales, switching);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({}, 0.01).find("estimator.process_noise_modes"), std::string::npos);
  EXPECT_NE(message(std::vector<double>(9, 1.0), 0.01).find("process_noise_modes"),
            std::string::npos);
  EXPECT_NE(message({1.0, 0.0}, 0.01), "");
  EXPECT_NE(message({1.0, 0.01}, 0.0).find("estimator.process_noise_mode_switch"),
            std::string::npos);
  try {
    ekf.setProcessNoiseModes({1.0, 0.01}, 0.01, 0.7);
    ADD_FAILURE() << "a nominal switch of 0.7 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("estimator.process_noise_mode_nominal_switch"),
              std::string::npos);
  }
  EXPECT_EQ(ekf.numModes(), 1);  // nothing changed

  EstimatorParameters p;
  const auto invalid = [](EstimatorParameters q) {
    try {
      q.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  p.process_noise_modes = 0;
  EXPECT_NE(invalid(p).find("estimator.process_noise_modes"), std::string::npos);
  p = EstimatorParameters();
  p.process_noise_mode_ratio = 1.0;
  EXPECT_NE(invalid(p).find("estimator.process_noise_mode_ratio"), std::string::npos);
  p = EstimatorParameters();
  p.process_noise_mode_switch = 0.6;
  EXPECT_NE(invalid(p).find("estimator.process_noise_mode_switch"), std::string::npos);
  p = EstimatorParameters();
  p.process_noise_mode_nominal_switch = -1e-3;
  EXPECT_NE(invalid(p).find("estimator.process_noise_mode_nominal_switch"), std::string::npos);
}

TEST(ProcessNoiseModes, StagedOnFourSegmentsWithALargeQ) {
  // Q = 1e-8 with sigma = 8 mm on N = 4 is the filter's steady-state limit (docs/estimation.md):
  // the modes let the data say that the arm is still.
  const auto run = [](int modes) {
    return test::zeroInputBatch(40, [&](EvaluationConfig* config, ParameterTable*) {
      config->manipulator.num_segments = 4;
      config->estimator.process_noise = 1e-8;
      config->estimator.measurement_noise = 6.4e-5;
      config->tracker.noise_stddev = 0.008;
      config->estimator.process_noise_modes = modes;
      config->duration = 25.0;
    });
  };
  const EvaluationResult plain = run(1);
  const EvaluationResult modes = run(2);
  EXPECT_EQ(modes.summary.get("fully_active_fraction"), 1.0);
  EXPECT_GE(modes.summary.get("converged_fraction"), 0.97);
  EXPECT_LT(modes.summary.get("tip_rmse"), 0.7 * plain.summary.get("tip_rmse"));
}
