// Kinematics against closed forms and central finite differences.
#include "continuum_navigation/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace continuum_navigation;

namespace {

constexpr double kL = 0.12;
constexpr double kD = 0.0134;

ManipulatorParameters params(int n) {
  ManipulatorParameters p;
  p.num_segments = n;
  return p;
}

/// Tendon deviations of a planar bend of curvature kappa in direction phi.
Eigen::Vector3d bend(double kappa, double phi, double s) {
  return segment::configurationToTendon(SegmentConfiguration{kappa, phi, s}, kL, kD);
}

}  // namespace

TEST(SegmentKinematics, CurvatureMatchesPaperFormula) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> dist(-0.02, 0.02);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d q(dist(rng), dist(rng), dist(rng));
    const double l1 = q[0], l2 = q[1], l3 = q[2];
    const double paper = 2.0 *
                         std::sqrt(l1 * l1 + l2 * l2 + l3 * l3 - l1 * l2 - l2 * l3 - l1 * l3) /
                         (kD * (3.0 * kL + l1 + l2 + l3));
    const SegmentConfiguration c = segment::tendonToConfiguration(q, kL, kD);
    EXPECT_NEAR(c.kappa, paper, 1e-9 * paper + 1e-12);
    EXPECT_NEAR(c.length, kL + (l1 + l2 + l3) / 3.0, 1e-15);
  }
}

TEST(SegmentKinematics, ShortenedTendonIsOnConcaveSide) {
  // Shorten tendon 1 (at +x): the segment must bend toward +x.
  Kinematics kin(params(1));
  const ChainState state = kin.evaluate(Eigen::Vector3d(-0.01, 0.005, 0.005));
  EXPECT_GT(state.position(tipOf(0)).x(), 0.0);
  EXPECT_NEAR(state.position(tipOf(0)).y(), 0.0, 1e-15);
  EXPECT_NEAR(state.configuration(0).phi, 0.0, 1e-12);
}

TEST(SegmentKinematics, RoundTripTendonConfigurationTendon) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> dist(-0.03, 0.03);
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::Vector3d q(dist(rng), dist(rng), dist(rng));
    const Eigen::Vector3d back =
        segment::configurationToTendon(segment::tendonToConfiguration(q, kL, kD), kL, kD);
    EXPECT_LT((back - q).cwiseAbs().maxCoeff(), 1e-14);
  }
  // Straight: kappa = 0 maps back to equal deviations.
  const Eigen::Vector3d straight(0.004, 0.004, 0.004);
  const SegmentConfiguration c = segment::tendonToConfiguration(straight, kL, kD);
  EXPECT_EQ(c.kappa, 0.0);
  EXPECT_LT((segment::configurationToTendon(c, kL, kD) - straight).norm(), 1e-16);
}

TEST(SegmentKinematics, TranslationAloneIsTheTransformsTranslationToTheBit) {
  // Both sides of the series threshold (theta^2 = 0.25), straight, and near a full circle.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> curvature(-30.0, 30.0), length(0.05, 0.3);
  std::vector<Eigen::Vector3d> cases = {{0.0, 0.0, 0.12}, {1e-9, -2e-9, 0.12}, {2.5, 0.0, 0.2},
                                        {0.0, 25.0, 0.25}};
  for (int i = 0; i < 200; ++i) cases.emplace_back(curvature(rng), curvature(rng), length(rng));
  for (const Eigen::Vector3d& c : cases) {
    const Eigen::Vector3d full = segment::transform(c[0], c[1], c[2], false).translation;
    EXPECT_EQ(segment::translation(c[0], c[1], c[2]), full) << c.transpose();
  }
}

TEST(Kinematics, StraightSegmentClosedForm) {
  Kinematics kin(params(1));
  for (double l : {0.0, 0.01, -0.02}) {
    const ChainState state = kin.evaluate(Eigen::Vector3d::Constant(l));
    const Eigen::Isometry3d tip = state.pose(tipOf(0));
    EXPECT_LT((tip.translation() - Eigen::Vector3d(0, 0, kL + l)).norm(), 1e-16);
    EXPECT_LT((tip.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-16);
    const Eigen::Vector3d mid = state.position(BackbonePoint{0, 0.25});
    EXPECT_LT((mid - Eigen::Vector3d(0, 0, 0.25 * (kL + l))).norm(), 1e-16);
  }
}

TEST(Kinematics, PlanarBendOfKnownRadius) {
  Kinematics kin(params(1));
  for (double phi : {0.0, 0.7, 2.0, -2.5}) {
    for (double kappa : {1e-6, 0.5, 5.0, 20.0}) {
      const double s = 0.11;
      const ChainState state = kin.evaluate(bend(kappa, phi, s));
      const double r = 1.0 / kappa, theta = kappa * s;
      // r (1 - cos theta) written as 2 r sin^2(theta / 2): no cancellation at small kappa.
      const double sagitta = 2.0 * r * std::pow(std::sin(0.5 * theta), 2);
      const Eigen::Vector3d expected(sagitta * std::cos(phi), sagitta * std::sin(phi),
                                     r * std::sin(theta));
      EXPECT_LT((state.position(tipOf(0)) - expected).norm(), 1e-13) << kappa << " " << phi;
      // Tangent at the tip is rotated by theta toward phi.
      const Eigen::Vector3d tangent = state.pose(tipOf(0)).linear().col(2);
      const Eigen::Vector3d expected_tangent(std::sin(theta) * std::cos(phi),
                                             std::sin(theta) * std::sin(phi), std::cos(theta));
      EXPECT_LT((tangent - expected_tangent).norm(), 1e-12);
      // Every point lies on the circle of radius r around the centre.
      const Eigen::Vector3d centre(r * std::cos(phi), r * std::sin(phi), 0.0);
      for (double xi : {0.1, 0.5, 0.9}) {
        EXPECT_NEAR((state.position(BackbonePoint{0, xi}) - centre).norm(), r, 1e-12 * r);
      }
    }
  }
}

TEST(Kinematics, ThreeSegmentChainClosedForm) {
  // Three coplanar bends: the chain is one planar curve; compose 2D rigid motions by hand.
  Kinematics kin(params(3));
  const double k[3] = {4.0, -6.0, 8.0};
  const double s[3] = {0.12, 0.115, 0.125};
  Eigen::VectorXd q(9);
  for (int i = 0; i < 3; ++i) {
    // A negative curvature in the x-z plane is a bend toward phi = pi.
    q.segment<3>(3 * i) = bend(std::abs(k[i]), k[i] > 0 ? 0.0 : M_PI, s[i]);
  }
  const ChainState state = kin.evaluate(q);
  double x = 0, z = 0, heading = 0;  // heading measured from +z toward +x
  for (int i = 0; i < 3; ++i) {
    const double theta = k[i] * s[i];
    const double dx = (1 - std::cos(theta)) / k[i], dz = std::sin(theta) / k[i];
    x += std::cos(heading) * dx + std::sin(heading) * dz;
    z += -std::sin(heading) * dx + std::cos(heading) * dz;
    heading += theta;
    const Eigen::Vector3d p = state.position(tipOf(i));
    EXPECT_NEAR(p.x(), x, 1e-13);
    EXPECT_NEAR(p.y(), 0.0, 1e-13);
    EXPECT_NEAR(p.z(), z, 1e-13);
  }
  const Eigen::VectorXd y = state.tipPositions();
  ASSERT_EQ(y.size(), 9);
  EXPECT_LT((y.segment<3>(6) - state.position(tipOf(2))).norm(), 1e-16);
}

namespace {
/// Central-difference Jacobian of the position of one point.
Eigen::Matrix3Xd numericJacobian(const Kinematics& kin, const Eigen::VectorXd& q,
                                 const BackbonePoint& point, double h) {
  Eigen::Matrix3Xd jac(3, q.size());
  for (int c = 0; c < q.size(); ++c) {
    Eigen::VectorXd qp = q, qm = q;
    qp[c] += h;
    qm[c] -= h;
    jac.col(c) = (kin.evaluate(qp).position(point) - kin.evaluate(qm).position(point)) / (2 * h);
  }
  return jac;
}
}  // namespace

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  Kinematics kin(params(3));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> dist(-0.02, 0.02);
  std::uniform_int_distribution<int> segment_dist(0, 2);
  std::uniform_real_distribution<double> fraction_dist(0.0, 1.0);
  double worst = 0.0;
  for (int trial = 0; trial < 1200; ++trial) {
    Eigen::VectorXd q(9);
    for (int c = 0; c < 9; ++c) q[c] = dist(rng);
    // Every fourth trial makes some segments exactly straight, and some nearly straight.
    if (trial % 4 == 0) q.segment<3>(3 * segment_dist(rng)).setConstant(dist(rng));
    if (trial % 4 == 1) {
      const int i = segment_dist(rng);
      q.segment<3>(3 * i) = Eigen::Vector3d::Constant(dist(rng)) +
                            1e-7 * Eigen::Vector3d(dist(rng), dist(rng), dist(rng));
    }
    if (trial % 8 == 2) q.setZero();
    const BackbonePoint point{segment_dist(rng), trial % 3 == 0 ? 1.0 : fraction_dist(rng)};
    const Eigen::Matrix3Xd analytic = kin.evaluate(q).jacobian(point);
    const Eigen::Matrix3Xd numeric = numericJacobian(kin, q, point, 1e-6);
    ASSERT_TRUE(analytic.allFinite());
    const double rel = (analytic - numeric).norm() / std::max(numeric.norm(), 1e-12);
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 1e-6) << "trial " << trial << " q = " << q.transpose();
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST(Kinematics, AttachedPointRidesOnTheTipFrame) {
  Kinematics kin(params(3));
  const Eigen::Vector3d offset(0.003, 0.004, -0.002);
  // Straight: the tip frame is the base frame moved up by 3 L.
  const ChainState straight = kin.evaluate(Eigen::VectorXd::Zero(9));
  EXPECT_LT((straight.attachedPosition(2, offset) - Eigen::Vector3d(0.003, 0.004, 3 * kL - 0.002))
                .norm(),
            1e-12);
  // Bent: tip + R_tip offset, with R_tip the tip pose of Eq. 2; zero offset is the tip itself.
  Eigen::VectorXd q(9);
  q << bend(8.0, 0.3, kL), bend(5.0, 2.0, kL), bend(10.0, -1.0, kL);
  const ChainState chain = kin.evaluate(q);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Isometry3d tip = chain.pose(tipOf(i));
    EXPECT_LT((chain.attachedPosition(i, offset) - tip * offset).norm(), 1e-12);
    EXPECT_LT((chain.attachedPosition(i, Eigen::Vector3d::Zero()) - tip.translation()).norm(),
              1e-15);
  }
}

TEST(Kinematics, AttachedPointJacobianMatchesFiniteDifferences) {
  Kinematics kin(params(3));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> dist(-0.02, 0.02);
  const Eigen::Vector3d offset(0.002, 0.004, -0.003);
  double worst = 0.0;
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::VectorXd q(9);
    for (int c = 0; c < 9; ++c) q[c] = dist(rng);
    if (trial % 5 == 0) q.segment<3>(3 * (trial % 3)).setConstant(dist(rng));  // straight
    const int segment = trial % 3;
    Eigen::Vector3d p;
    Eigen::Matrix3Xd analytic;
    kin.evaluate(q).attachedPositionAndJacobian(segment, offset, &p, &analytic);
    Eigen::Matrix3Xd numeric(3, 9);
    for (int c = 0; c < 9; ++c) {
      Eigen::VectorXd qp = q, qm = q;
      qp[c] += 1e-6;
      qm[c] -= 1e-6;
      numeric.col(c) = (kin.evaluate(qp).attachedPosition(segment, offset) -
                        kin.evaluate(qm).attachedPosition(segment, offset)) /
                       2e-6;
    }
    const double rel = (analytic - numeric).norm() / numeric.norm();
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 1e-6) << "trial " << trial;
    EXPECT_LT((p - kin.evaluate(q).attachedPosition(segment, offset)).norm(), 1e-15);
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST(Kinematics, SteppedSamplesAreTheBackboneSamples) {
  Kinematics kin(params(3));
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> dist(-0.03, 0.03);
  const std::vector<BackbonePoint> points = kin.backboneSamples();
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::VectorXd q(9);
    for (int c = 0; c < 9; ++c) q[c] = dist(rng);
    if (trial % 4 == 0) q.segment<3>(3 * (trial % 3)).setConstant(dist(rng));  // straight
    if (trial == 1) q.setZero();
    ChainState pose_only(kin);
    pose_only.updatePose(q);
    const ChainState full = kin.evaluate(q);
    std::vector<Eigen::Vector3d> stepped;
    pose_only.evenSamplePositions(kin.parameters().samples_per_segment, &stepped);
    ASSERT_EQ(stepped.size(), points.size());
    for (std::size_t k = 0; k < points.size(); ++k) {
      EXPECT_EQ(pose_only.position(points[k]), full.position(points[k]));
      worst = std::max(worst, (stepped[k] - full.position(points[k])).norm());
    }
  }
  EXPECT_LT(worst, 1e-14);
  RecordProperty("worst_difference_m", std::to_string(worst));
  ChainState pose_only(kin);
  pose_only.updatePose(Eigen::VectorXd::Zero(9));
  EXPECT_THROW(pose_only.jacobian(tipOf(2)), std::logic_error);
  std::vector<Eigen::Vector3d> samples;
  EXPECT_THROW(pose_only.evenSamplePositions(0, &samples), std::invalid_argument);
}


TEST(Kinematics, APoseUpdateKeepsTheSegmentsBelowTheFirstChangedTendon) {
  Kinematics kin(params(4));
  const int m = kin.parameters().samples_per_segment;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> dist(-0.03, 0.03);
  Eigen::VectorXd q(12);
  for (int c = 0; c < 12; ++c) q[c] = dist(rng);
  ChainState chain(kin);
  std::vector<Eigen::Vector3d> samples;
  chain.updatePose(q);
  EXPECT_EQ(chain.keptSegments(), 0);
  chain.evenSamplePositions(m, &samples, chain.keptSegments());
  for (int trial = 0; trial < 100; ++trial) {
    const int j = trial % 12;  // one tendon moves, as in the escape search's candidates
    q[j] = dist(rng);
    chain.updatePose(q);
    EXPECT_EQ(chain.keptSegments(), j / 3);
    chain.evenSamplePositions(m, &samples, chain.keptSegments());
    ChainState fresh(kin);
    fresh.updatePose(q);
    std::vector<Eigen::Vector3d> fresh_samples;
    fresh.evenSamplePositions(m, &fresh_samples);
    ASSERT_EQ(samples.size(), fresh_samples.size());
    for (std::size_t k = 0; k < samples.size(); ++k) {
      ASSERT_EQ(samples[k], fresh_samples[k]) << "trial " << trial << ", sample " << k;
    }
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ(chain.pose(tipOf(i)).matrix(), fresh.pose(tipOf(i)).matrix());
    }
  }
  // The same state keeps every segment; a full update() and a throwing one keep none.
  chain.updatePose(q);
  EXPECT_EQ(chain.keptSegments(), 4);
  chain.update(q);
  EXPECT_EQ(chain.keptSegments(), 0);
  Eigen::VectorXd collapsed = q;
  collapsed.segment<3>(6).setConstant(-2.0 * kin.parameters().segment_length);
  EXPECT_THROW(chain.updatePose(collapsed), std::domain_error);
  chain.updatePose(q);
  EXPECT_EQ(chain.keptSegments(), 0);
  // Samples from a segment on need the earlier ones already there.
  std::vector<Eigen::Vector3d> empty;
  EXPECT_THROW(chain.evenSamplePositions(m, &empty, 1), std::invalid_argument);
  EXPECT_THROW(chain.evenSamplePositions(m, &samples, 5), std::invalid_argument);
  EXPECT_THROW(chain.evenSamplePositions(m, &samples, -1), std::invalid_argument);
}
TEST(Kinematics, TipJacobianStacksTipRows) {
  Kinematics kin(params(3));
  Eigen::VectorXd q(9);
  q << 0.01, -0.005, 0.002, 0.0, 0.0, 0.0, -0.01, 0.012, 0.003;
  const ChainState state = kin.evaluate(q);
  const Eigen::MatrixXd c = state.tipJacobian();
  ASSERT_EQ(c.rows(), 9);
  ASSERT_EQ(c.cols(), 9);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT((c.middleRows<3>(3 * i) - state.jacobian(tipOf(i))).norm(), 1e-15);
    // A tip does not depend on the tendons of later segments.
    EXPECT_EQ(c.block(3 * i, 3 * (i + 1), 3, 9 - 3 * (i + 1)).norm(), 0.0);
  }
}

TEST(Kinematics, PartialStateUsesFirstSegmentsOnly) {
  Kinematics kin(params(3));
  Eigen::VectorXd q(9);
  q << 0.01, -0.005, 0.002, 0.004, 0.001, -0.003, -0.01, 0.012, 0.003;
  const ChainState full = kin.evaluate(q);
  const ChainState partial = kin.evaluate(q.head(6));
  EXPECT_EQ(partial.numSegments(), 2);
  EXPECT_LT((partial.tipPositions() - full.tipPositions().head(6)).norm(), 1e-16);
  EXPECT_THROW(partial.position(tipOf(2)), std::invalid_argument);
}

TEST(Kinematics, SamplesAndPsps) {
  Kinematics kin(params(3));
  const auto samples = kin.backboneSamples();
  ASSERT_EQ(samples.size(), 1u + 3u * 10u);
  EXPECT_EQ(samples.front().fraction, 0.0);
  EXPECT_EQ(samples.back().segment, 2);
  EXPECT_EQ(samples.back().fraction, 1.0);
  const auto psps = kin.psps();
  ASSERT_EQ(psps.size(), 15u);
  EXPECT_EQ(psps[0].fraction, 1.0);         // from the tip...
  EXPECT_DOUBLE_EQ(psps[4].fraction, 0.2);  // ...to near the base
  EXPECT_EQ(psps[5].segment, 1);
  // Straight arm: samples evenly spaced along z.
  const ChainState state = kin.evaluate(Eigen::VectorXd::Zero(9));
  for (size_t k = 0; k < samples.size(); ++k) {
    EXPECT_NEAR(state.position(samples[k]).z(), 0.012 * k, 1e-15);
  }
}

TEST(Kinematics, RejectsBadInput) {
  Kinematics kin(params(3));
  try {
    kin.evaluate(Eigen::VectorXd::Zero(4));
    FAIL() << "wrong size accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("4 entries"), std::string::npos) << e.what();
  }
  EXPECT_THROW(kin.evaluate(Eigen::VectorXd::Zero(12)), std::invalid_argument);
  EXPECT_THROW(kin.evaluate(Eigen::VectorXd::Zero(0)), std::invalid_argument);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  q[4] = std::numeric_limits<double>::quiet_NaN();
  try {
    kin.evaluate(q);
    FAIL() << "NaN accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("[4]"), std::string::npos) << e.what();
  }
  q[4] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(kin.evaluate(q), std::invalid_argument);
  // Tendons shorter than the segment can be.
  EXPECT_THROW(kin.evaluate(Eigen::VectorXd::Constant(9, -0.2)), std::domain_error);
  const ChainState state = kin.evaluate(Eigen::VectorXd::Zero(9));
  EXPECT_THROW(state.position(BackbonePoint{0, 1.5}), std::invalid_argument);
  EXPECT_THROW(state.position(BackbonePoint{-1, 0.5}), std::invalid_argument);
  EXPECT_THROW(state.position(BackbonePoint{0, std::nan("")}), std::invalid_argument);
}

TEST(ManipulatorParameters, ValidationNamesFieldValueAndRange) {
  ManipulatorParameters p;
  EXPECT_NO_THROW(p.validate());
  p.segment_length = -0.1;
  try {
    p.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("manipulator.segment_length"), std::string::npos) << what;
    EXPECT_NE(what.find("-0.1"), std::string::npos) << what;
    EXPECT_NE(what.find("(0, inf)"), std::string::npos) << what;
  }
  p = ManipulatorParameters();
  p.num_segments = 0;
  EXPECT_THROW(Kinematics{p}, std::invalid_argument);
  p = ManipulatorParameters();
  p.tendon_radius = std::nan("");
  EXPECT_THROW(p.validate(), std::invalid_argument);
}
