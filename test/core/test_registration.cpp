// Registration of the tracker's frame to the base (calibration): exact on exact points, within a
// stated tolerance on noisy readings of the default configurations, refused when degenerate.
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/registration.hpp"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

using namespace continuum_navigation;

namespace {

/// A field generator 0.4 m from the base, rotated 110 deg about an oblique axis.
Eigen::Isometry3d trackerFromBase() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(110.0 * M_PI / 180.0, Eigen::Vector3d(1.0, -2.0, 0.5).normalized()));
  t.pretranslate(Eigen::Vector3d(0.25, -0.3, 0.1));
  return t;
}

/// The tips of the default calibration configurations in the base frame [m], 3 x 4 N.
Eigen::Matrix3Xd calibrationTips(const Kinematics& kinematics, double deviation) {
  return configurationTips(kinematics,
                           calibrationConfigurations(kinematics.numSegments(), deviation));
}

double rotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle();
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

}  // namespace

TEST(Registration, ExactPointsGiveTheTransform) {
  const Kinematics kinematics{ManipulatorParameters{}};
  const Eigen::Matrix3Xd base = calibrationTips(kinematics, 0.005);
  const Eigen::Matrix3Xd tracker = trackerFromBase() * base;
  const Registration r = registerPoints(tracker, base);
  EXPECT_LT(rotationError(r.base_from_tracker, trackerFromBase().inverse()), 1e-9);
  EXPECT_LT((r.base_from_tracker.translation() - trackerFromBase().inverse().translation()).norm(),
            1e-9);
  EXPECT_LT(r.rms_residual, 1e-9);
  EXPECT_LT(r.max_residual, 1e-9);
}

// The default configurations and an EM tracker's noise (sigma 5 mm per axis and frame, the
// paper's; 40 frames averaged per configuration), 1000 seeds for each N: in 95 % of them the
// rotation is within 1 deg and a reading anywhere in the workspace lands within 2.5 mm of where
// it should; the residual estimates the point noise.
TEST(Registration, NoisyReadingsOfTheDefaultConfigurations) {
  for (const int num_segments : {2, 3, 6}) {
    ManipulatorParameters mp;
    mp.num_segments = num_segments;
    const Kinematics kinematics{mp};
    const Eigen::Matrix3Xd base = calibrationTips(kinematics, 0.005);
    const double point_sigma = 5e-3 / std::sqrt(40.0);
    std::vector<double> rotation, position, rms;
    for (int seed = 1; seed <= 1000; ++seed) {
      std::mt19937_64 random(seed);
      std::normal_distribution<double> noise(0.0, point_sigma);
      Eigen::Matrix3Xd tracker = trackerFromBase() * base;
      for (Eigen::Index k = 0; k < tracker.size(); ++k) tracker.data()[k] += noise(random);
      const Registration r = registerPoints(tracker, base);
      const Eigen::Isometry3d truth = trackerFromBase().inverse();
      rotation.push_back(rotationError(r.base_from_tracker, truth) * 180.0 / M_PI);
      // The error where it matters: a reading moved into the base frame, anywhere in the
      // workspace (the largest over the calibration tips and the base).
      double largest = (r.base_from_tracker * trackerFromBase().translation()).norm();
      for (Eigen::Index k = 0; k < base.cols(); ++k) {
        const Eigen::Vector3d reading = trackerFromBase() * base.col(k).eval();
        largest = std::max(largest, (r.base_from_tracker * reading - base.col(k)).norm());
      }
      position.push_back(largest);
      rms.push_back(r.rms_residual);
    }
    RecordProperty("N" + std::to_string(num_segments) + "_rotation_p95_deg",
                   std::to_string(quantile(rotation, 0.95)));
    RecordProperty("N" + std::to_string(num_segments) + "_position_p95_mm",
                   std::to_string(1e3 * quantile(position, 0.95)));
    std::printf("N = %d: rotation error p50 %.3f p95 %.3f deg, workspace position error p50 "
                "%.3f p95 %.3f mm\n", num_segments, quantile(rotation, 0.5),
                quantile(rotation, 0.95), 1e3 * quantile(position, 0.5),
                1e3 * quantile(position, 0.95));
    EXPECT_LT(quantile(rotation, 0.95), 1.0) << "N = " << num_segments;
    EXPECT_LT(quantile(position, 0.95), 2.5e-3) << "N = " << num_segments;
    // The residual tells the point noise: E[sum r^2] = sigma^2 (3 P - 6) for P points and the
    // 6 fitted parameters, so rms ~ sigma sqrt(3 - 6 / P).
    const double points = static_cast<double>(base.cols());
    EXPECT_NEAR(quantile(rms, 0.5), point_sigma * std::sqrt(3.0 - 6.0 / points),
                0.15 * point_sigma)
        << "N = " << num_segments;
  }
}

TEST(Registration, RefusesDegeneratePoints) {
  const Kinematics kinematics{ManipulatorParameters{}};
  // The straight arm alone: every tip on the z axis, the rotation about it undetermined.
  const Eigen::VectorXd tips = kinematics.evaluate(Eigen::VectorXd::Zero(9)).tipPositions();
  Eigen::Matrix3Xd line(3, 3);
  for (int i = 0; i < 3; ++i) line.col(i) = tips.segment<3>(3 * i);
  EXPECT_THROW(registerPoints(line, line), std::invalid_argument);
  EXPECT_THROW(registerPoints(line.leftCols(2), line.leftCols(2), 0.0), std::invalid_argument);
  const Eigen::Matrix3Xd base = calibrationTips(kinematics, 0.005);
  EXPECT_THROW(registerPoints(base.leftCols(5), base), std::invalid_argument);
  Eigen::Matrix3Xd bad = base;
  bad(1, 4) = std::nan("");
  EXPECT_THROW(registerPoints(bad, base), std::invalid_argument);
  try {
    registerPoints(line, line);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("on a line"), std::string::npos) << e.what();
  }
}

TEST(Registration, DefaultConfigurationsKeepTheSegmentLength) {
  const std::vector<Eigen::VectorXd> c = calibrationConfigurations(3, 0.005);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0].norm(), 0.0);
  for (std::size_t k = 1; k < c.size(); ++k) {
    EXPECT_NEAR(c[k].lpNorm<Eigen::Infinity>(), 0.005, 1e-12);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(c[k].segment<3>(3 * i).sum(), 0.0, 1e-12);
  }
}
