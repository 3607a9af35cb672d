// Multi-stage EKF (Algorithm 1): staging order, criteria, rejected and missing measurements.
#include "continuum_navigation/simulation/em_tracker.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace continuum_navigation;

namespace {
Eigen::VectorXd uniformState(int size, double half_range, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> dist(-half_range, half_range);
  Eigen::VectorXd x(size);
  for (int i = 0; i < size; ++i) x[i] = dist(rng);
  return x;
}

EstimatorParameters withCriterion(ActivationCriterion c) {
  EstimatorParameters p;
  p.activation = c;
  return p;
}
}  // namespace

TEST(MultiStageEkf, StagingAddsSegmentsInOrderAndConverges) {
  const Kinematics kin{ManipulatorParameters{}};
  MultiStageEkf est(kin, EstimatorParameters{});
  EXPECT_EQ(est.activeSegments(), 1);
  EXPECT_EQ(est.state().size(), 3);
  EXPECT_EQ(est.fullState().size(), 9);
  EXPECT_EQ(est.activationStep(0), 0);
  EXPECT_EQ(est.activationStep(1), -1);
  const Eigen::VectorXd truth = uniformState(9, 0.02, 11);
  TrackerParameters tp;
  tp.seed = 12;
  EmTracker tracker(kin, tp);
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(9);
  int previous = 1;
  for (int k = 0; k < 400; ++k) {
    est.step(u, tracker.measure(truth));
    const int n = est.activeSegments();
    ASSERT_TRUE(n == previous || n == previous + 1) << "step " << k;
    ASSERT_EQ(est.state().size(), 3 * n);
    ASSERT_EQ(est.covariance().rows(), 3 * n);
    previous = n;
  }
  ASSERT_TRUE(est.fullyActive());
  EXPECT_GT(est.activationStep(1), est.activationStep(0));
  EXPECT_GT(est.activationStep(2), est.activationStep(1));
  // The filtered criterion waits at least activation_window samples per stage.
  EXPECT_GE(est.activationStep(1), EstimatorParameters{}.activation_window);
  EXPECT_LT((est.fullState() - truth).cwiseAbs().maxCoeff(), 2e-3);
  const Eigen::VectorXd true_tips = kin.evaluate(truth).tipPositions();
  EXPECT_LT((est.tipPositions() - true_tips).norm(), 1.5e-3);
  EXPECT_EQ(est.steps(), 400u);
  EXPECT_EQ(est.rejectedMeasurements(), 0u);
}

TEST(MultiStageEkf, ASensorBesideTheTipIsModelledWhenItsOffsetIsGiven) {
  // Sensors 4 mm beside the backbone on each end disk. Told where they sit, the filter puts
  // the tips within the noise; not told, it bends the arm to put its tips at the sensors.
  const Kinematics kin{ManipulatorParameters{}};
  const Eigen::Vector3d offset(0.0, 0.004, 0.0);
  const Eigen::VectorXd truth = uniformState(9, 0.02, 21);
  const ChainState true_chain = kin.evaluate(truth);
  Eigen::VectorXd sensors(9);
  for (int i = 0; i < 3; ++i) sensors.segment<3>(3 * i) = true_chain.attachedPosition(i, offset);
  const Eigen::VectorXd true_tips = true_chain.tipPositions();
  auto final_tip_error = [&](const EstimatorParameters& p, double noise) {
    MultiStageEkf est(kin, p);
    TrackerParameters tp;
    tp.seed = 22;
    tp.noise_stddev = noise;
    EmTracker tracker(kin, tp);
    for (int k = 0; k < 600; ++k) est.step(Eigen::VectorXd::Zero(9), tracker.measureAt(sensors));
    EXPECT_TRUE(est.fullyActive());
    double worst = 0.0;
    for (int i = 0; i < 3; ++i) {
      worst = std::max(worst, (est.tipPositions() - true_tips).segment<3>(3 * i).norm());
    }
    return std::make_pair(worst, est.estimationError());
  };
  EstimatorParameters modelled;
  modelled.sensor_offset_y = offset.y();
  const double with_offset = final_tip_error(modelled, 5e-3).first;
  const double without_offset = final_tip_error(EstimatorParameters{}, 5e-3).first;
  EXPECT_LT(with_offset, 1.5e-3);
  EXPECT_GT(without_offset, 3e-3);
  // Eq. 15's epsilon compares the readings with the predicted sensors, not with the tips
  // (3 x 4 mm): with exact readings it vanishes.
  EXPECT_LT(final_tip_error(modelled, 0.0).second, 1e-4);
  RecordProperty("tip_error_with_offset_mm", std::to_string(1e3 * with_offset));
  RecordProperty("tip_error_without_offset_mm", std::to_string(1e3 * without_offset));
}

TEST(MultiStageEkf, InactiveSegmentsSitAtInitStateWithPriorCovariance) {
  const Kinematics kin{ManipulatorParameters{}};
  EstimatorParameters p;
  p.init_state = 0.002;
  MultiStageEkf est(kin, p);
  const Eigen::VectorXd x = est.fullState();
  EXPECT_EQ(x, Eigen::VectorXd::Constant(9, 0.002));
  // Tip 3 depends on all 9 tendons, tip 1 on 3: its prior uncertainty is larger.
  EXPECT_GT(est.tipCovariance(2).trace(), est.tipCovariance(0).trace());
  const Eigen::Matrix3d c0 = est.tipCovariance(0);
  EXPECT_LT((c0 - c0.transpose()).norm(), 1e-18);
  EXPECT_THROW(est.tipCovariance(3), std::invalid_argument);
  // Dead reckoning of the inactive placeholders with the input (Eq. 6).
  Eigen::VectorXd u = Eigen::VectorXd::Zero(9);
  u[8] = 0.04;
  Eigen::VectorXd y = kin.evaluate(x).tipPositions();
  est.step(u, y, {true, true, true});
  EXPECT_NEAR(est.fullState()[8], 0.002 + 0.025 * 0.04, 1e-15);

  // InitState() per tendon.
  const Eigen::VectorXd init = uniformState(9, 0.02, 19);
  est.reset(init);
  EXPECT_EQ(est.fullState(), init);
  EXPECT_EQ(est.steps(), 0u);
  Eigen::VectorXd too_far = init;
  too_far[5] = 0.2;
  EXPECT_THROW(est.reset(too_far), std::invalid_argument);
  EXPECT_THROW(est.reset(Eigen::VectorXd::Zero(6)), std::invalid_argument);
  EXPECT_EQ(est.fullState(), init);
}

TEST(MultiStageEkf, StandardEkfStartsWithAllSegments) {
  const Kinematics kin{ManipulatorParameters{}};
  MultiStageEkf est(kin, withCriterion(ActivationCriterion::kAllSegments));
  EXPECT_EQ(est.activeSegments(), 3);
  EXPECT_EQ(est.activationStep(2), 0);
  EXPECT_EQ(est.covariance().rows(), 9);
}

TEST(MultiStageEkf, PaperCriterionFiresBeforeTheFirstSegmentConverged) {
  // Algorithm 1 tests one posterior residual y_hat_{k|k} - y_k, which the update itself has just
  // pulled toward the measurement: even without noise it passes within a few samples, while the
  // first segment's tendons are still millimetres off.
  const Kinematics kin{ManipulatorParameters{}};
  MultiStageEkf est(kin, withCriterion(ActivationCriterion::kSingleSample));
  const Eigen::VectorXd truth = uniformState(9, 0.02, 13);
  const Eigen::VectorXd y = kin.evaluate(truth).tipPositions();
  int k = 0;
  while (est.activeSegments() == 1 && k < 10) {
    est.step(Eigen::VectorXd::Zero(9), y, {true, true, true});
    ++k;
  }
  ASSERT_EQ(est.activeSegments(), 2);
  EXPECT_EQ(est.activationStep(1), k);
  EXPECT_LT((est.tipPositions().head<3>() - y.head<3>()).norm(), 5e-3);
  EXPECT_GT((est.state().head<3>() - truth.head<3>()).cwiseAbs().maxCoeff(), 2e-3);
}

TEST(MultiStageEkf, NonFiniteMeasurementIsRejectedWithoutTouchingTheState) {
  const Kinematics kin{ManipulatorParameters{}};
  MultiStageEkf a(kin, withCriterion(ActivationCriterion::kAllSegments));
  MultiStageEkf b(kin, withCriterion(ActivationCriterion::kAllSegments));
  const Eigen::VectorXd truth = uniformState(9, 0.02, 14);
  TrackerParameters tp;
  tp.seed = 15;
  EmTracker tracker(kin, tp);
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(9);
  for (int k = 0; k < 30; ++k) {
    const TrackerFrame f = tracker.measure(truth);
    a.step(u, f);
    b.step(u, f);
  }
  const double eps_before = a.estimationError();

  // Every sensor flagged valid but not finite: nothing but the prediction happens, as in a step
  // with every reading flagged missing.
  Eigen::VectorXd bad = Eigen::VectorXd::Constant(9, std::nan(""));
  bad[4] = std::numeric_limits<double>::infinity();
  a.step(u, bad, {true, true, true});
  b.step(u, bad, {false, false, false});
  EXPECT_EQ(a.state(), b.state());
  EXPECT_EQ(a.covariance(), b.covariance());
  EXPECT_EQ(a.estimationError(), eps_before);
  EXPECT_EQ(a.rejectedMeasurements(), 3u);
  EXPECT_TRUE(a.tipPositions().allFinite());

  // One bad tip among good ones: same result as that tip flagged missing.
  TrackerFrame f = tracker.measure(truth);
  TrackerFrame g = f;
  f.positions[7] = std::nan("");
  g.valid[2] = false;
  a.step(u, f);
  b.step(u, g);
  EXPECT_EQ(a.state(), b.state());
  EXPECT_EQ(a.covariance(), b.covariance());
  EXPECT_EQ(a.rejectedMeasurements(), 4u);
  EXPECT_EQ(b.rejectedMeasurements(), 0u);
  EXPECT_EQ(b.missingMeasurements(), 4u);
}

TEST(MultiStageEkf, BadInputThrowsAndChangesNothing) {
  const Kinematics kin{ManipulatorParameters{}};
  MultiStageEkf est(kin, EstimatorParameters{});
  const Eigen::VectorXd y = kin.evaluate(Eigen::VectorXd::Zero(9)).tipPositions();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(9);
  u[0] = std::nan("");
  EXPECT_THROW(est.step(u, y, {true, true, true}), std::invalid_argument);
  EXPECT_THROW(est.step(Eigen::VectorXd::Zero(6), y, {true, true, true}), std::invalid_argument);
  EXPECT_THROW(est.step(Eigen::VectorXd::Zero(9), y, {true, true}), std::invalid_argument);
  EXPECT_THROW(est.step(Eigen::VectorXd::Zero(9), Eigen::VectorXd::Zero(6), {true, true, true}),
               std::invalid_argument);
  EXPECT_EQ(est.steps(), 0u);
  EXPECT_EQ(est.state(), Eigen::VectorXd::Zero(3));
}

TEST(MultiStageEkf, HandlesSensorDropout) {
  const Kinematics kin{ManipulatorParameters{}};
  MultiStageEkf est(kin, EstimatorParameters{});
  const Eigen::VectorXd truth = uniformState(9, 0.02, 16);
  TrackerParameters tp;
  tp.seed = 17;
  tp.dropout_probability = 0.3;
  EmTracker tracker(kin, tp);
  for (int k = 0; k < 600; ++k) {
    est.step(Eigen::VectorXd::Zero(9), tracker.measure(truth));
    ASSERT_TRUE(est.state().allFinite());
    ASSERT_TRUE(std::isfinite(est.estimationError()));
  }
  EXPECT_TRUE(est.fullyActive());
  EXPECT_GT(est.missingMeasurements(), 300u);
  EXPECT_EQ(est.rejectedMeasurements(), 0u);
  EXPECT_LT((est.fullState() - truth).cwiseAbs().maxCoeff(), 2e-3);
}

TEST(MultiStageEkf, EstimationErrorIsEquationFifteenOverTheLatestReadings) {
  const Kinematics kin{ManipulatorParameters{}};
  MultiStageEkf est(kin, EstimatorParameters{});
  const Eigen::VectorXd truth = uniformState(9, 0.02, 18);
  const Eigen::VectorXd y = kin.evaluate(truth).tipPositions();
  est.step(Eigen::VectorXd::Zero(9), y, {true, true, true});
  double expected = 0.0;
  for (int i = 0; i < 3; ++i) {
    expected += (est.tipPositions().segment<3>(3 * i) - y.segment<3>(3 * i)).norm();
  }
  EXPECT_NEAR(est.estimationError(), expected, 1e-15);
  EXPECT_GT(est.estimationError(), 0.0);
  est.reset();
  EXPECT_EQ(est.estimationError(), 0.0);
  EXPECT_EQ(est.steps(), 0u);
}

TEST(EstimatorParameters, ValidateNamesTheParameter) {
  EstimatorParameters p;
  EXPECT_NO_THROW(p.validate(0.12));
  p.measurement_noise = -1.0;
  try {
    p.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("estimator.measurement_noise"), std::string::npos);
  }
  p = EstimatorParameters{};
  p.init_state = 0.115;  // beyond 0.9 L
  EXPECT_THROW(p.validate(0.12), std::invalid_argument);
  p = EstimatorParameters{};
  p.activation_window = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = EstimatorParameters{};
  p.sensor_offset_z = 0.2;
  try {
    p.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("estimator.sensor_offset_z"), std::string::npos);
  }
  const Kinematics kin{ManipulatorParameters{}};
  p = EstimatorParameters{};
  p.activation_threshold = 0.0;
  EXPECT_THROW(MultiStageEkf(kin, p), std::invalid_argument);
}

TEST(EstimatorParameters, CriterionNamesRoundTrip) {
  for (ActivationCriterion c :
       {ActivationCriterion::kSingleSample, ActivationCriterion::kFilteredResidual,
        ActivationCriterion::kNormalisedInnovation, ActivationCriterion::kAllSegments}) {
    EXPECT_EQ(activationCriterionFromString(toString(c)), c);
  }
  EXPECT_EQ(activationCriterionFromString("paper"), ActivationCriterion::kSingleSample);
  EXPECT_EQ(activationCriterionFromString("standard"), ActivationCriterion::kAllSegments);
  EXPECT_THROW(activationCriterionFromString("bogus"), std::invalid_argument);
}

TEST(MultiStageEkf, PositionCovarianceAlongTheWholeBody) {
  // The fixed base has no uncertainty; a tip's is tipCovariance(); an inactive segment's points
  // carry the prior P0 (here 2 of 3 segments inactive at the start).
  const Kinematics kin{ManipulatorParameters{}};
  MultiStageEkf est(kin, EstimatorParameters{});
  EXPECT_LT(est.positionCovariance({0, 0.0}).norm(), 1e-18);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT((est.positionCovariance(tipOf(i)) - est.tipCovariance(i)).norm(),
              1e-15 * est.tipCovariance(i).norm());
  }
  // Uncertainty grows from the base outwards along the arm.
  double previous = 0.0;
  for (const BackbonePoint& p : kin.backboneSamples()) {
    const double trace = est.positionCovariance(p).trace();
    EXPECT_GE(trace, previous - 1e-18);
    previous = trace;
  }
}


// The real interval between frames: the commanded motion counted once per second of time, not
// once per frame, and Q growing with the interval (a random walk).
TEST(MultiStageEkf, PredictsOverTheIntervalBetweenFrames) {
  const Kinematics kin{ManipulatorParameters{}};
  EstimatorParameters p;
  p.activation = ActivationCriterion::kAllSegments;
  p.process_noise = 1e-8;
  p.process_noise_modes = 1;  // the plain filter: P grows by exactly Q per nominal period
  MultiStageEkf nominal(kin, p), fast(kin, p), slow(kin, p);
  TrackerFrame dark;  // no reading: the step is the prediction alone
  dark.positions = Eigen::VectorXd::Constant(9, std::nan(""));
  dark.valid.assign(3, false);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(9, 0.004);  // [m/s]
  for (int k = 0; k < 5; ++k) fast.step(u, dark, p.dt / 5.0);
  nominal.step(u, dark);
  slow.step(u, dark, 3.0 * p.dt);
  EXPECT_NEAR((fast.state() - nominal.state()).cwiseAbs().maxCoeff(), 0.0, 1e-15);
  EXPECT_NEAR(fast.state()[0], p.dt * u[0], 1e-15);
  EXPECT_NEAR(slow.state()[0], 3.0 * p.dt * u[0], 1e-15);
  const double p0 = p.initial_covariance;
  EXPECT_NEAR(fast.covariance()(0, 0) - p0, p.process_noise, 1e-18);
  EXPECT_NEAR(nominal.covariance()(0, 0) - p0, p.process_noise, 1e-18);
  EXPECT_NEAR(slow.covariance()(0, 0) - p0, 3.0 * p.process_noise, 1e-18);
  EXPECT_THROW(fast.step(u, dark, 0.0), std::invalid_argument);
  EXPECT_THROW(fast.step(u, dark, -p.dt), std::invalid_argument);
  EXPECT_THROW(fast.step(u, dark, std::nan("")), std::invalid_argument);
  EXPECT_EQ(fast.steps(), 5u);
}
