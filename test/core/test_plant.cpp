// Plant (Eq. 6 with limits) and simulated EM tracker.
#include "continuum_navigation/simulation/em_tracker.hpp"
#include "continuum_navigation/simulation/plant.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace continuum_navigation;

TEST(Plant, IntegratesEquationSix) {
  Plant plant(PlantParameters{}, 0.12, Eigen::VectorXd::Zero(9));
  Eigen::VectorXd u(9);
  u << 0.01, -0.01, 0.0, 0.02, 0.0, 0.0, 0.0, 0.0, -0.005;
  EXPECT_FALSE(plant.step(u));
  EXPECT_LT((plant.state() - 0.025 * u).norm(), 1e-18);
}

TEST(Plant, NeverLeavesTendonLimits) {
  PlantParameters p;
  p.tendon_min = -0.01;
  p.tendon_max = 0.015;
  Plant plant(p, 0.12, Eigen::VectorXd::Zero(9));
  Eigen::VectorXd u = Eigen::VectorXd::Constant(9, 1.0);
  u[3] = -1.0;
  EXPECT_TRUE(plant.step(u));
  EXPECT_DOUBLE_EQ(plant.state()[0], 0.015);
  EXPECT_DOUBLE_EQ(plant.state()[3], -0.01);
  for (int k = 0; k < 10; ++k) plant.step(u);
  EXPECT_LE(plant.state().maxCoeff(), 0.015);
  EXPECT_GE(plant.state().minCoeff(), -0.01);
}

TEST(Plant, RejectsBadCommandWithoutTouchingState) {
  Plant plant(PlantParameters{}, 0.12, Eigen::VectorXd::Constant(9, 0.001));
  const Eigen::VectorXd before = plant.state();
  Eigen::VectorXd u = Eigen::VectorXd::Zero(9);
  u[2] = std::nan("");
  EXPECT_THROW(plant.step(u), std::invalid_argument);
  EXPECT_THROW(plant.step(Eigen::VectorXd::Zero(6)), std::invalid_argument);
  EXPECT_EQ(plant.state(), before);
}

TEST(Plant, RandomWalkHasConfiguredVariance) {
  PlantParameters p;
  p.process_noise = 1e-8;  // (0.1 mm)^2 per sample
  const int steps = 400;
  const int walks = 100;
  double sum_sq = 0.0;
  for (int w = 0; w < walks; ++w) {
    Plant plant(p, 0.12, Eigen::VectorXd::Zero(9), 1000 + w);
    for (int k = 0; k < steps; ++k) plant.step(Eigen::VectorXd::Zero(9));
    sum_sq += plant.state().squaredNorm();
  }
  // After k samples each tendon has variance k q; 900 draws give the variance within ~5 %.
  const double variance = sum_sq / (9.0 * walks);
  EXPECT_NEAR(variance, steps * p.process_noise, 0.15 * steps * p.process_noise);
  Plant exact(PlantParameters{}, 0.12, Eigen::VectorXd::Zero(9), 7);
  exact.step(Eigen::VectorXd::Zero(9));
  EXPECT_EQ(exact.state(), Eigen::VectorXd::Zero(9));
}

TEST(Plant, ParametersValidated) {
  PlantParameters p;
  p.dt = 0.0;
  try {
    Plant plant(p, 0.12, Eigen::VectorXd::Zero(9));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("plant.dt"), std::string::npos);
  }
  p = PlantParameters();
  p.tendon_min = -0.2;  // a tendon of negative length
  EXPECT_THROW(p.validate(0.12), std::invalid_argument);
  p = PlantParameters();
  p.tendon_max = p.tendon_min;
  EXPECT_THROW(p.validate(0.12), std::invalid_argument);
  p = PlantParameters();
  p.process_noise = -1e-9;
  EXPECT_THROW(p.validate(0.12), std::invalid_argument);
  EXPECT_THROW(Plant(PlantParameters{}, 0.12, Eigen::VectorXd::Constant(9, 0.5)),
               std::invalid_argument);
}

TEST(EmTracker, NoiseHasConfiguredStatistics) {
  const Kinematics kin{ManipulatorParameters{}};
  TrackerParameters tp;
  tp.seed = 42;
  EmTracker tracker(kin, tp);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(9, 0.002);
  const Eigen::VectorXd truth = kin.evaluate(q).tipPositions();
  const int frames = 4000;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(9), sum2 = Eigen::VectorXd::Zero(9);
  for (int k = 0; k < frames; ++k) {
    const TrackerFrame f = tracker.measure(q);
    const Eigen::VectorXd e = f.positions - truth;
    sum += e;
    sum2 += e.cwiseProduct(e);
  }
  const Eigen::VectorXd mean = sum / frames;
  const Eigen::VectorXd stddev = (sum2 / frames - mean.cwiseProduct(mean)).cwiseSqrt();
  EXPECT_LT(mean.cwiseAbs().maxCoeff(), 4 * 0.005 / std::sqrt(frames));
  EXPECT_LT((stddev.array() - 0.005).abs().maxCoeff(), 0.0003);
}

TEST(EmTracker, SameSeedSameFrames) {
  const Kinematics kin{ManipulatorParameters{}};
  TrackerParameters tp;
  tp.seed = 7;
  EmTracker a(kin, tp), b(kin, tp);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(a.measure(q).positions, b.measure(q).positions);
}

TEST(EmTracker, DropoutMarksSensorsInvalid) {
  const Kinematics kin{ManipulatorParameters{}};
  TrackerParameters tp;
  tp.dropout_probability = 0.3;
  EmTracker tracker(kin, tp);
  int dropped = 0;
  const int frames = 2000;
  for (int k = 0; k < frames; ++k) {
    const TrackerFrame f = tracker.measure(Eigen::VectorXd::Zero(9));
    for (int i = 0; i < 3; ++i) {
      if (!f.valid[i]) {
        ++dropped;
        EXPECT_TRUE(std::isnan(f.positions[3 * i]));
      } else {
        EXPECT_TRUE(std::isfinite(f.positions[3 * i]));
      }
    }
  }
  EXPECT_NEAR(dropped / (3.0 * frames), 0.3, 0.03);
  tp.dropout_probability = 1.5;
  EXPECT_THROW(EmTracker(kin, tp), std::invalid_argument);
}

TEST(EmTracker, EvaluatedChainGivesTheSameFrames) {
  const Kinematics kin{ManipulatorParameters{}};
  TrackerParameters tp;
  tp.seed = 11;
  tp.dropout_probability = 0.2;
  EmTracker from_state(kin, tp), from_chain(kin, tp);
  Eigen::VectorXd q(9);
  q << 0.01, -0.004, 0.002, -0.006, 0.008, 0.0, 0.003, 0.003, -0.009;
  const ChainState chain = kin.evaluate(q);
  for (int k = 0; k < 20; ++k) {
    const TrackerFrame a = from_state.measure(q);
    const TrackerFrame b = from_chain.measure(chain);
    EXPECT_EQ(a.valid, b.valid);
    for (int i = 0; i < 9; ++i) {
      if (std::isnan(a.positions[i])) {
        EXPECT_TRUE(std::isnan(b.positions[i]));
      } else {
        EXPECT_EQ(a.positions[i], b.positions[i]);
      }
    }
  }
  // A chain of fewer than N segments is not a full measurement.
  EXPECT_THROW(from_chain.measure(kin.evaluate(q.head(6))), std::invalid_argument);
}
