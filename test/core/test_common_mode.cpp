// The common part of a segment's tendon deviations: removed from Jacobians and commands, held.
#include "continuum_navigation/common_mode.hpp"

#include <gtest/gtest.h>

using namespace continuum_navigation;

TEST(CommonMode, RemovingItLeavesEachSegmentSummingToZero) {
  Eigen::Matrix3Xd jacobian = Eigen::Matrix3Xd::Random(3, 9);
  const Eigen::Matrix3Xd before = jacobian;
  common_mode::remove(jacobian);
  for (int s = 0; s < 3; ++s) {
    EXPECT_LT(jacobian.middleCols<3>(3 * s).rowwise().sum().norm(), 1e-15);
    // Only the mean went: the differences between a segment's tendons are kept.
    const Eigen::Vector3d d_before = before.col(3 * s) - before.col(3 * s + 1);
    EXPECT_LT((jacobian.col(3 * s) - jacobian.col(3 * s + 1) - d_before).norm(), 1e-15);
  }
  // A common motion of one segment moves nothing through the projected Jacobian.
  Eigen::VectorXd common = Eigen::VectorXd::Zero(9);
  common.segment<3>(3).setConstant(0.01);
  EXPECT_LT((jacobian * common).norm(), 1e-15);
  Eigen::VectorXd u(6);
  u << 1.0, 2.0, 3.0, -1.0, 0.0, 4.0;
  common_mode::remove(&u);
  Eigen::VectorXd expected(6);
  expected << -1.0, 0.0, 1.0, -2.0, -1.0, 3.0;
  EXPECT_LT((u - expected).norm(), 1e-15);
}

TEST(CommonMode, TheHoldBringsEachSegmentsMeanToThePretension) {
  Eigen::VectorXd l(6);
  l << 0.004, 0.001, 0.001, -0.01, -0.002, -0.003;  // means 2 mm and -5 mm
  const Eigen::VectorXd u = common_mode::holdVelocity(l, -0.002, 2.0);
  ASSERT_EQ(u.size(), 6);
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(u[j], 2.0 * (-0.002 - 0.002), 1e-15);
    EXPECT_NEAR(u[3 + j], 2.0 * (-0.002 + 0.005), 1e-15);
  }
}
