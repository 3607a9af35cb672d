// EKF of Eqs. 8-11: convergence, closed-form update, covariance health, sensor masks.
#include "continuum_navigation/ekf.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/simulation/em_tracker.hpp"

#include "random_arm.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <random>
#include <string>

using namespace continuum_navigation;

namespace {
using test::segments;
using test::uniformState;
}  // namespace

TEST(Ekf, ConvergesOnOneSegmentWithoutNoise) {
  const Kinematics kin(segments(1));
  Ekf ekf(kin, 1e-10, 2.5e-5, 0.1);
  std::mt19937_64 rng(1);
  const Eigen::VectorXd truth = uniformState(3, 0.02, &rng);
  ekf.reset(Eigen::VectorXd::Zero(3), 1.3e-4 * Eigen::MatrixXd::Identity(3, 3));
  const Eigen::VectorXd y = kin.evaluate(truth).tipPositions();
  double error_at_20 = 0.0;
  for (int k = 1; k <= 400; ++k) {
    ekf.predict(Eigen::VectorXd::Zero(3), 0.025);
    ASSERT_EQ(ekf.update(y, {true}), 1);
    if (k == 20) error_at_20 = (ekf.state() - truth).cwiseAbs().maxCoeff();
  }
  // P shrinks like R / k, so the linearisation error of the first steps decays about like 1 / k.
  const double error = (ekf.state() - truth).cwiseAbs().maxCoeff();
  EXPECT_LT(error, 1e-5);
  EXPECT_LT(error, 0.1 * error_at_20);
  EXPECT_LT((ekf.tipPositions() - y).norm(), 2e-5);
}

TEST(Ekf, ConvergesOnThreeSegmentsWithNoiseFromANearbyStart) {
  const Kinematics kin(segments(3));
  Ekf ekf(kin, 1e-10, 2.5e-5, 0.1);
  std::mt19937_64 rng(2);
  const Eigen::VectorXd truth = uniformState(9, 0.02, &rng);
  ekf.reset(truth + uniformState(9, 0.003, &rng), 1e-5 * Eigen::MatrixXd::Identity(9, 9));
  TrackerParameters tp;
  tp.seed = 3;
  EmTracker tracker(kin, tp);
  for (int k = 0; k < 400; ++k) {
    ekf.predict(Eigen::VectorXd::Zero(9), 0.025);
    ekf.update(tracker.measure(truth).positions, {true, true, true});
  }
  EXPECT_LT((ekf.state() - truth).cwiseAbs().maxCoeff(), 2e-3);
  // Filtered tips are far better than one 5 mm sample.
  EXPECT_LT((ekf.tipPositions() - kin.evaluate(truth).tipPositions()).norm(), 1.5e-3);
}

TEST(Ekf, UpdateMatchesInformationFormClosedForm) {
  // One update: P+^-1 = P-^-1 + C^T R^-1 C (exact for the linearised model, any K form).
  const Kinematics kin(segments(2));
  Ekf ekf(kin, 0.0, 4e-6, 0.1);
  std::mt19937_64 rng(4);
  const Eigen::VectorXd x0 = uniformState(6, 0.01, &rng);
  Eigen::MatrixXd a = Eigen::MatrixXd::Random(6, 6);
  const Eigen::MatrixXd p0 = 1e-5 * (a * a.transpose() + Eigen::MatrixXd::Identity(6, 6));
  ekf.reset(x0, p0);
  const ChainState chain = kin.evaluate(x0);
  const Eigen::MatrixXd c = chain.tipJacobian();
  const Eigen::VectorXd y = chain.tipPositions() + Eigen::VectorXd::Constant(6, 1e-3);
  ekf.predict(Eigen::VectorXd::Zero(6), 0.025);
  ekf.update(y, {true, true});
  const Eigen::MatrixXd info = p0.inverse() + c.transpose() * c / 4e-6;
  const Eigen::MatrixXd expected = info.inverse();
  EXPECT_LT((ekf.covariance() - expected).norm(), 1e-9 * expected.norm());
  // x+ = x- + P+ C^T R^-1 nu.
  const Eigen::VectorXd dx = expected * c.transpose() * (y - chain.tipPositions()) / 4e-6;
  EXPECT_LT((ekf.state() - (x0 + dx)).norm(), 1e-9);
}

TEST(Ekf, CovarianceStaysSymmetricPositiveDefiniteOverLongRuns) {
  const Kinematics kin(segments(3));
  Ekf ekf(kin, 1e-10, 2.5e-5, 0.1);
  std::mt19937_64 rng(5);
  const Eigen::VectorXd truth = uniformState(9, 0.02, &rng);
  ekf.reset(Eigen::VectorXd::Zero(9), 1.3e-4 * Eigen::MatrixXd::Identity(9, 9));
  TrackerParameters tp;
  tp.seed = 6;
  tp.dropout_probability = 0.1;
  EmTracker tracker(kin, tp);
  std::uniform_real_distribution<double> speed(-0.004, 0.004);
  Eigen::VectorXd x = truth;
  for (int k = 0; k < 20000; ++k) {
    // A slowly wandering true state keeps the linearisation changing.
    Eigen::VectorXd u(9);
    for (int i = 0; i < 9; ++i) u[i] = speed(rng) - 2.0 * x[i];
    x += 0.025 * u;
    const TrackerFrame frame = tracker.measure(x);
    ekf.predict(u, 0.025);
    ekf.update(frame.positions.unaryExpr([](double v) { return std::isfinite(v) ? v : 0.0; }),
               frame.valid);
    if (k % 500 == 0 || k == 19999) {
      const Eigen::MatrixXd& p = ekf.covariance();
      ASSERT_TRUE(p.allFinite());
      ASSERT_EQ((p - p.transpose()).cwiseAbs().maxCoeff(), 0.0) << "step " << k;
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(p);
      ASSERT_GT(eig.eigenvalues().minCoeff(), 0.0) << "step " << k;
    }
  }
  EXPECT_LT((ekf.state() - x).cwiseAbs().maxCoeff(), 2e-3);
}

TEST(Ekf, UnusedTipsDoNotEnterTheUpdate) {
  const Kinematics kin(segments(2));
  std::mt19937_64 rng(7);
  const Eigen::VectorXd truth = uniformState(6, 0.02, &rng);
  Eigen::VectorXd y = kin.evaluate(truth).tipPositions();
  const Eigen::MatrixXd p0 = 1e-4 * Eigen::MatrixXd::Identity(6, 6);

  Ekf with_nan(kin, 1e-10, 2.5e-5, 0.1);
  with_nan.reset(Eigen::VectorXd::Zero(6), p0);
  Eigen::VectorXd y_nan = y;
  y_nan.segment<3>(3).setConstant(std::nan(""));
  with_nan.predict(Eigen::VectorXd::Zero(6), 0.025);
  EXPECT_EQ(with_nan.update(y_nan, {true, false}), 1);
  EXPECT_TRUE(with_nan.state().allFinite());
  EXPECT_TRUE(with_nan.covariance().allFinite());
  EXPECT_EQ(with_nan.priorInnovation().segment<3>(3), Eigen::Vector3d::Zero());

  Ekf none(kin, 1e-10, 2.5e-5, 0.1);
  none.reset(Eigen::VectorXd::Zero(6), p0);
  none.predict(Eigen::VectorXd::Zero(6), 0.025);
  const Eigen::MatrixXd p_pred = none.covariance();
  EXPECT_EQ(none.update(y, {false, false}), 0);
  EXPECT_EQ(none.state(), Eigen::VectorXd::Zero(6));
  EXPECT_EQ(none.covariance(), p_pred);
}

TEST(Ekf, AddSegmentKeepsTheConvergedBlock) {
  const Kinematics kin(segments(3));
  Ekf ekf(kin, 1e-10, 2.5e-5, 0.1);
  Eigen::Vector3d q(0.001, -0.002, 0.003);
  ekf.reset(q, 1e-6 * Eigen::MatrixXd::Identity(3, 3));
  const Eigen::MatrixXd before = ekf.covariance();
  ekf.addSegment(Eigen::Vector3d::Zero(), 1e-4 * Eigen::Matrix3d::Identity());
  EXPECT_EQ(ekf.numSegments(), 2);
  EXPECT_EQ(ekf.covariance().topLeftCorner(3, 3), before);
  EXPECT_EQ(ekf.covariance().topRightCorner(3, 3), Eigen::Matrix3d::Zero());
  EXPECT_EQ(ekf.covariance().bottomRightCorner(3, 3), 1e-4 * Eigen::Matrix3d::Identity());
  EXPECT_EQ(ekf.state().head(3), q);
  ekf.addSegment(Eigen::Vector3d::Zero(), 1e-4 * Eigen::Matrix3d::Identity());
  EXPECT_THROW(ekf.addSegment(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity()),
               std::invalid_argument);
}

TEST(Ekf, RejectsBadInput) {
  const Kinematics kin(segments(2));
  EXPECT_THROW(Ekf(kin, -1.0, 2.5e-5, 0.1), std::invalid_argument);
  EXPECT_THROW(Ekf(kin, 1e-10, 0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(Ekf(kin, 1e-10, 2.5e-5, 0.2), std::invalid_argument);  // bound >= L
  Ekf ekf(kin, 1e-10, 2.5e-5, 0.1);
  EXPECT_THROW(ekf.reset(Eigen::VectorXd::Zero(9), Eigen::MatrixXd::Identity(9, 9)),
               std::invalid_argument);
  EXPECT_THROW(ekf.reset(Eigen::VectorXd::Zero(3), Eigen::MatrixXd::Identity(6, 6)),
               std::invalid_argument);
  ekf.reset(Eigen::VectorXd::Zero(3), Eigen::MatrixXd::Identity(3, 3) * 1e-4);
  EXPECT_THROW(ekf.predict(Eigen::VectorXd::Zero(6), 0.025), std::invalid_argument);
  EXPECT_THROW(ekf.update(Eigen::VectorXd::Zero(3), {true, true}), std::invalid_argument);
}

TEST(Ekf, KeepsTheEstimateInsideTheStateBound) {
  const Kinematics kin(segments(1));
  Ekf ekf(kin, 1e-10, 2.5e-5, 0.05);
  ekf.reset(Eigen::VectorXd::Zero(3), 1e-2 * Eigen::MatrixXd::Identity(3, 3));
  ekf.predict(Eigen::VectorXd::Constant(3, 10.0), 0.025);
  EXPECT_LE(ekf.state().maxCoeff(), 0.05);
  // A measurement far below the base would ask for negative arc lengths.
  ekf.update(Eigen::Vector3d(0.0, 0.0, -0.5), {true});
  EXPECT_GE(ekf.state().minCoeff(), -0.05);
  EXPECT_TRUE(ekf.covariance().allFinite());
}

TEST(Ekf, ActuationNoiseGrowsTheCovarianceWithTheCommandedMotion) {
  // Q + diag((a dt u)^2): P's diagonal grows by the square of a fraction of each tendon's motion,
  // the off-diagonal and a tendon that does not move are as without it.
  const Kinematics kin(segments(2));
  const double q = 1e-10, a = 0.5, dt = 0.025;
  Eigen::VectorXd u(6);
  u << 0.05, -0.02, 0.0, 0.01, 0.0, -0.05;
  const Eigen::MatrixXd p0 = 1e-6 * Eigen::MatrixXd::Identity(6, 6) +
                             1e-7 * Eigen::MatrixXd::Ones(6, 6);  // correlated
  for (const int modes : {1, 2}) {
    Ekf plain(kin, q, 2.5e-5, 0.1), noisy(kin, q, 2.5e-5, 0.1);
    noisy.setActuationNoise(a);
    EXPECT_EQ(noisy.actuationNoise(), a);
    if (modes == 2) {
      plain.setProcessNoiseModes({1.0, 0.01}, 0.01);
      noisy.setProcessNoiseModes({1.0, 0.01}, 0.01);
    }
    plain.reset(Eigen::VectorXd::Zero(6), p0);
    noisy.reset(Eigen::VectorXd::Zero(6), p0);
    plain.predict(u, dt);
    noisy.predict(u, dt);
    const Eigen::MatrixXd added = noisy.covariance() - plain.covariance();
    const Eigen::VectorXd expected = (a * dt * u).array().square().matrix();
    EXPECT_LT((added - Eigen::MatrixXd(expected.asDiagonal())).cwiseAbs().maxCoeff(), 1e-18)
        << modes << " modes";
    EXPECT_EQ(noisy.state(), plain.state());
  }
  Ekf ekf(kin, q, 2.5e-5, 0.1);
  EXPECT_THROW(ekf.setActuationNoise(-0.1), std::invalid_argument);
  EXPECT_THROW(ekf.setActuationNoise(11.0), std::invalid_argument);
  EXPECT_THROW(ekf.setActuationNoise(std::nan("")), std::invalid_argument);
  EXPECT_EQ(ekf.actuationNoise(), 0.0);
  // The estimator's parameter: checked with its name, handed to the EKF, live-tunable.
  EstimatorParameters p;
  p.actuation_noise = 12.0;
  try {
    p.validate();
    FAIL() << "estimator.actuation_noise = 12 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("estimator.actuation_noise"), std::string::npos);
  }
  p.actuation_noise = 0.3;
  MultiStageEkf estimator(kin, p);
  EXPECT_EQ(estimator.ekf().actuationNoise(), 0.3);
  p.actuation_noise = 0.6;
  estimator.retune(p);
  EXPECT_EQ(estimator.ekf().actuationNoise(), 0.6);
}
