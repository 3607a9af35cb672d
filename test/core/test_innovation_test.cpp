// The scale-free activation test (innovation_test.hpp) on constructed innovation sequences, the
// chi-square quantile against its tabulated values, the Ekf's innovation covariance, and the
// multi-stage EKF with the normalised_innovation criterion on arms where an absolute threshold
// stalls.
#include "continuum_navigation/chi_square.hpp"
#include "continuum_navigation/innovation_test.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/simulation/evaluator.hpp"
#include "zero_input_batch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace continuum_navigation;

TEST(InnovationTest, ChiSquareQuantileMatchesTheTables) {
  // chi^2(3): 0.95 -> 7.8147, 0.99 -> 11.3449, 0.5 -> 2.3660 (standard tables).
  EXPECT_NEAR(chiSquareQuantile(3.0, 0.95), 7.8147, 1e-4);
  EXPECT_NEAR(chiSquareQuantile(3.0, 0.99), 11.3449, 1e-4);
  EXPECT_NEAR(chiSquareQuantile(3.0, 0.5), 2.3660, 1e-4);
  // Other degrees of freedom, both tails: chi^2(1) 0.95 -> 3.8415, chi^2(10) 0.95 -> 18.307,
  // chi^2(60) 0.99 -> 88.379, chi^2(100) 0.025 -> 74.222.
  EXPECT_NEAR(chiSquareQuantile(1.0, 0.95), 3.8415, 1e-4);
  EXPECT_NEAR(chiSquareQuantile(10.0, 0.95), 18.307, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(60.0, 0.99), 88.379, 1e-3);
  EXPECT_NEAR(chiSquareQuantile(100.0, 0.025), 74.222, 1e-3);
  // Large dof (the evaluator's NEES bands over 1000 trials): mean k, standard deviation
  // sqrt(2 k), nearly normal.
  const double k = 9000.0;
  EXPECT_NEAR(chiSquareQuantile(k, 0.975), k + 1.96 * std::sqrt(2.0 * k), 2.0);
  EXPECT_NEAR(chiSquareCdf(k, chiSquareQuantile(k, 0.025)), 0.025, 1e-9);
  EXPECT_THROW(chiSquareQuantile(3.0, 1.0), std::invalid_argument);
  EXPECT_THROW(chiSquareQuantile(3.0, 0.0), std::invalid_argument);
  EXPECT_THROW(chiSquareQuantile(0.0, 0.5), std::invalid_argument);
}

TEST(InnovationTest, PassesWhiteNoiseAndRejectsABias) {
  // Innovations of a consistent filter: N(0, S). The same with a bias of 1 sigma per axis.
  const double sigma = 0.005;
  const Eigen::Matrix3d s = sigma * sigma * Eigen::Matrix3d::Identity();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, sigma);
  int white_passes = 0, biased_passes = 0;
  const int trials = 400;
  for (int trial = 0; trial < trials; ++trial) {
    InnovationTest white(20, 0.99), biased(20, 0.99);
    white.reset(1);
    biased.reset(1);
    for (int k = 0; k < 20; ++k) {
      const Eigen::Vector3d nu(noise(rng), noise(rng), noise(rng));
      white.add(0, nu, s);
      biased.add(0, nu + Eigen::Vector3d::Constant(sigma), s);
    }
    white_passes += white.passes(0) ? 1 : 0;
    biased_passes += biased.passes(0) ? 1 : 0;
  }
  // White noise: T ~ chi^2(3) and 20 U ~ chi^2(60), each below its 0.99 quantile in 99 % of
  // trials, both in about 98 %. The bias makes T noncentral with lambda = 20 * 3 = 60: below
  // 11.34 in about 0.05 % of the trials.
  EXPECT_NEAR(white_passes / double(trials), 0.98, 0.02);
  EXPECT_LT(biased_passes, trials / 100);
}

TEST(InnovationTest, RejectsReadingsNoisierThanPredicted) {
  // Zero-mean innovations twice as wide as S says (a sensor noisier than R): the mean alone
  // often looks unbiased, the spread (mean nu^T S^-1 nu about 12, threshold 4.42) never passes.
  const double sigma = 0.005;
  const Eigen::Matrix3d s = sigma * sigma * Eigen::Matrix3d::Identity();
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0.0, 2.0 * sigma);
  int unbiased = 0, passes = 0;
  const int trials = 400;
  for (int trial = 0; trial < trials; ++trial) {
    InnovationTest test(20, 0.99);
    test.reset(1);
    for (int k = 0; k < 20; ++k) {
      test.add(0, Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), s);
    }
    unbiased += test.statistic(0) < test.threshold() ? 1 : 0;
    passes += test.passes(0) ? 1 : 0;
  }
  EXPECT_GT(unbiased, trials / 3);  // 4 T ~ chi^2(3): T below 11.34 in 58 %
  EXPECT_EQ(passes, 0);
  EXPECT_NEAR(InnovationTest(20, 0.99).spreadThreshold(), 88.379 / 20.0, 1e-3);
}

TEST(InnovationTest, IsScaleFree) {
  // The same sequence in millimetres or metres, with S scaled alike: the same statistic.
  InnovationTest metres(5, 0.99), millimetres(5, 0.99);
  metres.reset(1);
  millimetres.reset(1);
  for (int k = 0; k < 5; ++k) {
    const Eigen::Vector3d nu(0.001 * k, -0.002, 0.0005 * k * k);
    const Eigen::Matrix3d s = Eigen::Vector3d(1e-5, 2e-5, 3e-5).asDiagonal();
    metres.add(0, nu, s);
    millimetres.add(0, 1e3 * nu, 1e6 * s);
  }
  EXPECT_NEAR(metres.statistic(0), millimetres.statistic(0), 1e-9 * metres.statistic(0));
  // Closed form: T = W nu_bar^T S_bar^-1 nu_bar.
  const Eigen::Vector3d mean(0.002, -0.002, 0.0005 * 6.0);
  const double t = 5.0 * (mean.array().square() / Eigen::Array3d(1e-5, 2e-5, 3e-5)).sum();
  EXPECT_NEAR(metres.statistic(0), t, 1e-9 * t);
  // U = (1/W) sum nu_k^T S^-1 nu_k.
  double u = 0.0;
  for (int k = 0; k < 5; ++k) {
    const Eigen::Array3d nu(0.001 * k, -0.002, 0.0005 * k * k);
    u += (nu.square() / Eigen::Array3d(1e-5, 2e-5, 3e-5)).sum() / 5.0;
  }
  EXPECT_NEAR(metres.spread(0), u, 1e-9 * u);
  EXPECT_NEAR(millimetres.spread(0), u, 1e-9 * u);
}

TEST(InnovationTest, NeedsAFullWindowAndForgetsOldReadings) {
  InnovationTest test(3, 0.99);
  test.reset(2);
  const Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  test.add(0, Eigen::Vector3d::Constant(10.0), s);  // a large early innovation
  test.add(0, Eigen::Vector3d::Zero(), s);
  EXPECT_TRUE(std::isnan(test.statistic(0)));
  EXPECT_FALSE(test.passes(0));
  test.add(0, Eigen::Vector3d::Zero(), s);
  EXPECT_FALSE(test.passes(0));  // the window still holds it
  test.add(0, Eigen::Vector3d::Zero(), s);
  EXPECT_TRUE(test.passes(0));   // pushed out
  EXPECT_FALSE(test.passes(1));  // tip 1 has no readings
}

TEST(InnovationTest, EkfReportsTheInnovationCovarianceOfEachTip) {
  // S_i = C_i P_{k|k-1} C_i^T + R at the predicted state, checked against the direct product.
  const Kinematics kin{ManipulatorParameters{}};
  Ekf ekf(kin, 1e-10, 2.5e-5, 0.1);
  Eigen::VectorXd x0(9);
  x0 << 0.004, -0.003, -0.001, -0.002, 0.004, -0.002, 0.001, 0.002, -0.003;
  const Eigen::MatrixXd p0 = 1e-4 * Eigen::MatrixXd::Identity(9, 9);
  ekf.reset(x0, p0);
  ekf.predict(Eigen::VectorXd::Zero(9), 0.025);
  const ChainState prior(kin, x0);
  const Eigen::VectorXd y = prior.tipPositions() + Eigen::VectorXd::Constant(9, 1e-3);
  ekf.update(y, {true, false, true});
  const Eigen::MatrixXd p_prior = p0 + 1e-10 * Eigen::MatrixXd::Identity(9, 9);
  for (int i : {0, 2}) {
    const Eigen::Matrix3Xd c = prior.jacobian(tipOf(i));
    const Eigen::Matrix3d expected =
        c * p_prior * c.transpose() + 2.5e-5 * Eigen::Matrix3d::Identity();
    EXPECT_LT((ekf.priorInnovationCovariance(i) - expected).norm(), 1e-12 * expected.norm()) << i;
  }
  EXPECT_EQ(ekf.priorInnovationCovariance(1).norm(), 0.0);  // not used in this update
  EXPECT_THROW(ekf.priorInnovationCovariance(3), std::invalid_argument);
}

namespace {
EvaluationResult zeroInput(int segments, double process_noise, double range, double duration,
                           ActivationCriterion criterion, int trials, int modes = 0) {
  return test::zeroInputBatch(trials, [&](EvaluationConfig* config, ParameterTable* table) {
    table->set("manipulator.num_segments", std::to_string(segments));
    table->set("scenario.initial_state_range", std::to_string(range));
    table->set("scenario.initial_estimate_range", std::to_string(range));
    config->estimator.process_noise = process_noise;
    config->estimator.activation = criterion;
    if (modes > 0) config->estimator.process_noise_modes = modes;
    config->duration = duration;
  });
}
}  // namespace

TEST(InnovationTest, ActivatesEverySegmentWhereAnAbsoluteThresholdStalls) {
  // Q 100 x Table I, and a long nearly straight arm: with one process-noise mode (the posterior
  // Q keeps up) the 1 mm tip-stddev threshold of filtered_residual never lets the later
  // segments in; the relative test does.
  const auto normalised = ActivationCriterion::kNormalisedInnovation;
  const EvaluationResult noisy = zeroInput(3, 1e-8, 0.02, 10.0, normalised, 40);
  EXPECT_EQ(noisy.summary.get("fully_active_fraction"), 1.0);
  EXPECT_GE(noisy.summary.get("converged_fraction"), 0.9);
  const EvaluationResult stalled =
      zeroInput(3, 1e-8, 0.02, 10.0, ActivationCriterion::kFilteredResidual, 10, 1);
  EXPECT_EQ(stalled.summary.get("fully_active_fraction"), 0.0);
  for (const int n : {1, 4, 6}) {
    const EvaluationResult r = zeroInput(n, 1e-10, 0.005, 5.0 * n, normalised, 20);
    EXPECT_EQ(r.summary.get("fully_active_fraction"), 1.0) << n;
    EXPECT_EQ(r.summary.get("converged_fraction"), 1.0) << n;
  }
}

TEST(InnovationTest, ASettledCovarianceLetsTheNextSegmentIn) {
  // sigma = 2 mm (R matched) and Q = 1e-8 with one process-noise mode: the last tip's
  // posterior stays above 0.25 R, so the ratio alone never adds the next segment; once the
  // covariance has settled, it does.
  const auto run = [](double settled) {
    return test::zeroInputBatch(20, [&](EvaluationConfig* config, ParameterTable*) {
      config->estimator.process_noise_modes = 1;
      config->tracker.noise_stddev = 0.002;
      config->estimator.measurement_noise = 0.002 * 0.002;
      config->estimator.process_noise = 1e-8;
      config->estimator.activation = ActivationCriterion::kNormalisedInnovation;
      config->estimator.activation_covariance_settled = settled;
    });
  };
  EXPECT_LT(run(0.0).summary.get("fully_active_fraction"), 0.5);  // 0.15 measured
  EXPECT_EQ(run(0.1).summary.get("fully_active_fraction"), 1.0);
}

namespace {
/// Active segments after `steps` samples of a two-segment arm at rest, bent, whose tracker
/// reads with noise sigma and adds `bias` to the first sensor; R = (5 mm)^2 (Table I).
int activeAfter(int steps, double sigma, const Eigen::Vector3d& bias) {
  ManipulatorParameters mp;
  mp.num_segments = 2;
  const Kinematics kin{mp};
  EstimatorParameters p;
  p.activation = ActivationCriterion::kNormalisedInnovation;
  MultiStageEkf estimator(kin, p);
  Eigen::VectorXd truth(6);
  truth << 0.008, -0.005, -0.003, -0.004, 0.006, -0.002;
  const Eigen::VectorXd tips = kin.evaluate(truth).tipPositions();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, sigma);
  TrackerFrame frame;
  frame.valid = {true, true};
  for (int k = 0; k < steps; ++k) {
    frame.positions = tips;
    for (Eigen::Index i = 0; i < tips.size(); ++i) frame.positions[i] += noise(rng);
    frame.positions.head<3>() += bias;
    estimator.step(Eigen::VectorXd::Zero(6), frame);
  }
  return estimator.activeSegments();
}
}  // namespace

TEST(InnovationTest, AFirstStageThatCannotExplainItsSensorKeepsTheNextOut) {
  // Honest readings: the second segment comes in within 5 s. A first tip 150 mm further out
  // along the base axis (a misregistered sensor; beyond the longest extension the estimate's
  // bound allows), or readings 4x noisier than R says: the innovations stay outside the
  // chi-square band, and the stage never ends.
  EXPECT_EQ(activeAfter(200, 0.005, Eigen::Vector3d::Zero()), 2);
  EXPECT_EQ(activeAfter(800, 0.005, Eigen::Vector3d(0.0, 0.0, 0.15)), 1);
  EXPECT_EQ(activeAfter(800, 0.02, Eigen::Vector3d::Zero()), 1);
}
