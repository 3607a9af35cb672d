// Avoidance controller: estimates that are finite but no pose of the arm (the inputs the message
// fuzz target of test/fuzz found) are refused as bad inputs.
#include "continuum_navigation/avoidance_controller.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

using namespace continuum_navigation;

namespace {
/// The fuzzer's obstacles: FCL's GJK (capsule-box) asserted on the giant body of its estimate.
std::vector<Obstacle> sphereAndBox() {
  Obstacle box;
  box.id = "box";
  box.shape = ObstacleShape::BOX;
  box.dimensions = {0.03, 0.03, 0.03};
  box.pose.translation() = Eigen::Vector3d(0.06, 0.06, 0.3);
  return {Obstacle::sphere("sphere", 0.02, Eigen::Vector3d(0.06, 0.0, 0.2)), box};
}

const Eigen::Vector3d kTarget(0.02, -0.01, 0.35);
}  // namespace

TEST(AvoidanceControllerExtremeInputs, GiantTendonDeviationIsRefused) {
  // Before: Debian's libfcl (built with assertions) aborted the process in doSimplex2.
  const Kinematics kin{ManipulatorParameters{}};
  AvoidanceController controller(kin, AvoidanceParameters{});
  Eigen::VectorXd q = Eigen::VectorXd::Constant(9, 0.005);
  q[2] = 1.2591953274875071e+253;
  EXPECT_THROW(controller.step(q, 0.0, kTarget, sphereAndBox()), std::invalid_argument);
}

TEST(AvoidanceControllerExtremeInputs, SegmentWithoutLengthIsABadInput) {
  // Before: std::domain_error from the kinematics (arc length L + mean(l) <= 0), which the
  // documented contract of step() does not name.
  const Kinematics kin{ManipulatorParameters{}};
  AvoidanceController controller(kin, AvoidanceParameters{});
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  q.segment<3>(3).setConstant(-0.3);
  EXPECT_THROW(controller.step(q, 0.0, kTarget, sphereAndBox()), std::invalid_argument);
  // The same while only part of the arm is estimated (u = 0 path).
  EXPECT_THROW(controller.step(q.head(6), 0.0, kTarget, sphereAndBox()), std::invalid_argument);
}

TEST(AvoidanceControllerExtremeInputs, DeviationsUpToTheEstimatorBoundAreAccepted) {
  // The estimator confines its estimate to 0.9 L: the controller must take all of it.
  const Kinematics kin{ManipulatorParameters{}};
  const AvoidanceParameters p;
  AvoidanceController controller(kin, p);
  const double bound = 0.9 * kin.parameters().segment_length;
  for (const double l : {-bound, bound}) {
    const Eigen::VectorXd q = Eigen::VectorXd::Constant(9, l);
    const Eigen::VectorXd u = controller.step(q, 0.0, kTarget, sphereAndBox());
    ASSERT_EQ(u.size(), 9);
    EXPECT_TRUE(u.allFinite());
    EXPECT_LE(u.cwiseAbs().maxCoeff(), p.tendon_velocity_max);
  }
}
