// Tendon rates and lengths <-> motor velocities and positions: closed forms, round trips, the
// uniform scaling at a motor's limit, bad drives refused.
#include "continuum_navigation/tendon_transmission.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace continuum_navigation;

namespace {
TendonDrive drive(double r, double g, double s, double limit, double zero = 0.0) {
  TendonDrive d;
  d.pulley_radius = r;
  d.gear_ratio = g;
  d.sign = s;
  d.velocity_limit = limit;
  d.zero_position = zero;
  return d;
}
}  // namespace

TEST(TendonTransmission, ClosedForms) {
  const TendonTransmission t({drive(0.01, 20.0, 1.0, 1e3, 0.5), drive(0.005, 1.0, -1.0, 1e3)});
  double scale = 0.0;
  // omega = s g v / r: 10 mm/s on a 10 mm pulley behind 20:1 is 20 rad/s.
  const Eigen::VectorXd omega = t.motorVelocities(Eigen::Vector2d(0.01, 0.01), &scale);
  EXPECT_DOUBLE_EQ(omega[0], 20.0);
  EXPECT_DOUBLE_EQ(omega[1], -2.0);
  EXPECT_EQ(scale, 1.0);
  // l = s r (theta - theta_0) / g.
  const Eigen::VectorXd l = t.tendonDeviations(Eigen::Vector2d(2.5, 1.0));
  EXPECT_DOUBLE_EQ(l[0], 0.01 * 2.0 / 20.0);
  EXPECT_DOUBLE_EQ(l[1], -0.005);
}

TEST(TendonTransmission, RoundTrips) {
  const TendonTransmission t({drive(0.012, 33.0, -1.0, 1e9, -3.0), drive(0.008, 4.5, 1.0, 1e9, 7.0),
                              drive(0.02, 1.0, 1.0, 1e9)});
  const Eigen::Vector3d l(0.004, -0.017, 0.0291);
  EXPECT_TRUE(t.tendonDeviations(t.motorPositions(l)).isApprox(l, 1e-12));
  const Eigen::Vector3d v(-0.03, 0.002, 0.05);
  EXPECT_TRUE(t.tendonRates(t.motorVelocities(v, nullptr)).isApprox(v, 1e-12));
}

TEST(TendonTransmission, ScalesEveryMotorAlikeAtALimit) {
  const TendonTransmission t({drive(0.01, 10.0, 1.0, 5.0), drive(0.01, 10.0, 1.0, 100.0)});
  double scale = 0.0;
  // Motor 0 would turn at 10 rad/s against a limit of 5: everything at half speed.
  const Eigen::VectorXd omega = t.motorVelocities(Eigen::Vector2d(0.01, -0.004), &scale);
  EXPECT_DOUBLE_EQ(scale, 0.5);
  EXPECT_DOUBLE_EQ(omega[0], 5.0);
  EXPECT_DOUBLE_EQ(omega[1], -2.0);
}

TEST(TendonTransmission, ZeroAtStart) {
  TendonTransmission t({drive(0.01, 2.0, 1.0, 1e3), drive(0.01, 2.0, -1.0, 1e3)});
  t.setZeroPositions(Eigen::Vector2d(1.5, -4.0));
  EXPECT_TRUE(t.tendonDeviations(Eigen::Vector2d(1.5, -4.0)).isZero(0.0));
}

TEST(TendonTransmission, RefusesBadDrives) {
  EXPECT_THROW(TendonTransmission({drive(0.0, 1.0, 1.0, 1.0)}), std::invalid_argument);
  EXPECT_THROW(TendonTransmission({drive(0.01, -1.0, 1.0, 1.0)}), std::invalid_argument);
  EXPECT_THROW(TendonTransmission({drive(0.01, 1.0, 0.5, 1.0)}), std::invalid_argument);
  EXPECT_THROW(TendonTransmission({drive(0.01, 1.0, 1.0, 0.0)}), std::invalid_argument);
  EXPECT_THROW(TendonTransmission({drive(0.01, 1.0, 1.0, std::nan(""))}), std::invalid_argument);
  try {
    TendonTransmission({drive(0.01, 1.0, 1.0, 1.0), drive(0.01, 1.0, 2.0, 1.0)});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tendons[1].sign"), std::string::npos) << e.what();
  }
}
