// Multi-stage EKF: tracker readings that are finite but absurdly far (the inputs the message fuzz
// target of test/fuzz found) leave every output finite.
#include "continuum_navigation/multi_stage_ekf.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace continuum_navigation;

namespace {
Kinematics arm(int num_segments) {
  ManipulatorParameters parameters;
  parameters.num_segments = num_segments;
  return Kinematics(parameters);
}

void expectFiniteOutputs(const MultiStageEkf& est) {
  EXPECT_TRUE(est.state().allFinite());
  EXPECT_TRUE(est.covariance().allFinite());
  EXPECT_TRUE(est.tipPositions().allFinite());
  EXPECT_TRUE(std::isfinite(est.estimationError())) << est.estimationError();
}
}  // namespace

TEST(MultiStageEkfExtremeInputs, EpsilonOfAReadingTooFarToSquareIsFinite) {
  // The fuzzer's frame: x = 6.9e274 m, whose square overflows. A new segment's first readings
  // are not gated, so the update uses it and epsilon (Eq. 15) sums its residual.
  const Kinematics kin = arm(1);
  MultiStageEkf est(kin, EstimatorParameters{});
  Eigen::VectorXd y(3);
  y << 6.924462078501392e+274, 8.96831017167883e-44, 0.12;
  est.step(Eigen::VectorXd::Zero(3), y, {true});
  expectFiniteOutputs(est);
  // Far beyond any gate threshold Omega: the controller's gate closes.
  EXPECT_GT(est.estimationError(), 1e200);
}

TEST(MultiStageEkfExtremeInputs, EpsilonOfResidualsWhoseSumOverflowsIsFinite) {
  // Each residual norm is finite (1e308 m), their sum over the three tips is not.
  const Kinematics kin = arm(3);
  MultiStageEkf est(kin, EstimatorParameters{});
  const Eigen::VectorXd y = Eigen::VectorXd::Constant(9, 1e308 / 2.0);
  est.step(Eigen::VectorXd::Zero(9), y, {true, true, true});
  expectFiniteOutputs(est);
  EXPECT_GT(est.estimationError(), 1e300);
}
