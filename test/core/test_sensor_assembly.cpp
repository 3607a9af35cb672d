// Tracker frames from a driver's sensors: units, offsets, segment mapping, one frame per stamp,
// a sensor missing or out of volume invalid, late readings and time jumps.
#include "continuum_navigation/sensor_assembly.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace continuum_navigation;

namespace {

SensorReading reading(double stamp, const Eigen::Vector3d& position,
                      const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity()) {
  SensorReading r;
  r.stamp = stamp;
  r.position = position;
  r.orientation = orientation;
  return r;
}

/// Three sensors in millimetres, listed top segment first: the mapping, not the order, counts.
SensorAssembly threeSensors() {
  SensorAssemblyParameters p;
  p.scale = 1e-3;
  return SensorAssembly({{"top", 3, Eigen::Vector3d::Zero()},
                         {"bottom", 1, Eigen::Vector3d::Zero()},
                         {"middle", 2, Eigen::Vector3d(0.0, 0.0, 5.0)}},
                        3, p);
}

}  // namespace

TEST(SensorAssembly, AFrameOnceEverySensorHasReported) {
  SensorAssembly assembly = threeSensors();
  EXPECT_TRUE(assembly.add(0, reading(1.0, {0.0, 0.0, 360.0}), 0.0).empty());
  EXPECT_TRUE(assembly.add(1, reading(1.0, {0.0, 0.0, 120.0}), 0.0).empty());
  // The middle sensor 5 mm below its tip along its own z axis, turned 90 deg about x: the tip
  // is 5 mm along the tracker's -y from the sensor.
  const Eigen::Quaterniond turned(Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::UnitX()));
  const auto frames = assembly.add(2, reading(1.0, {10.0, 0.0, 240.0}, turned), 0.0);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].stamp, 1.0);  // the driver's stamp
  const Eigen::VectorXd& p = frames[0].frame.positions;
  EXPECT_TRUE((p.segment<3>(0) - Eigen::Vector3d(0.0, 0.0, 0.12)).norm() < 1e-12);
  EXPECT_TRUE((p.segment<3>(3) - Eigen::Vector3d(0.01, -0.005, 0.24)).norm() < 1e-12);
  EXPECT_TRUE((p.segment<3>(6) - Eigen::Vector3d(0.0, 0.0, 0.36)).norm() < 1e-12);
  EXPECT_EQ(frames[0].frame.valid, std::vector<bool>({true, true, true}));
  EXPECT_EQ(assembly.incompleteFrames(), 0);
}

TEST(SensorAssembly, ReadingsWithinTheSyncToleranceShareAFrame) {
  SensorAssembly assembly = threeSensors();
  assembly.add(0, reading(1.000, {0.0, 0.0, 1.0}), 0.0);
  assembly.add(1, reading(1.003, {0.0, 0.0, 1.0}), 0.0);
  const auto frames = assembly.add(2, reading(0.998, {0.0, 0.0, 1.0}), 0.0);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].stamp, 1.0);
}

TEST(SensorAssembly, AMissingSensorIsInvalidWhenTheNextFrameStarts) {
  SensorAssembly assembly = threeSensors();
  assembly.add(0, reading(1.0, {0.0, 0.0, 1.0}), 0.0);
  assembly.add(1, reading(1.0, {0.0, 0.0, 1.0}), 0.0);
  // The middle sensor left the volume; the next frame's first reading ends this one.
  const auto frames = assembly.add(0, reading(1.025, {0.0, 0.0, 1.0}), 0.0);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].frame.valid, std::vector<bool>({true, false, true}));
  EXPECT_TRUE(std::isnan(frames[0].frame.positions[3]));
  EXPECT_EQ(assembly.incompleteFrames(), 1);
}

TEST(SensorAssembly, ADriverReportingMissingMarksTheSensorInvalid) {
  SensorAssembly assembly = threeSensors();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  assembly.add(0, reading(1.0, {0.0, 0.0, 1.0}), 0.0);
  assembly.add(1, reading(1.0, {nan, nan, nan}), 0.0);  // NaN position: out of volume
  const auto frames =
      assembly.add(2, reading(1.0, {0.0, 0.0, 1.0}, Eigen::Quaterniond(0.0, 0.0, 0.0, 0.0)), 0.0);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].frame.valid, std::vector<bool>({false, false, true}));
  EXPECT_EQ(assembly.invalidReadings(), 2);
}

TEST(SensorAssembly, FlushSendsAnIncompleteFrameAfterTheDelay) {
  SensorAssembly assembly = threeSensors();
  assembly.add(0, reading(5.0, {0.0, 0.0, 1.0}), 100.0);
  EXPECT_FALSE(assembly.flush(100.04));
  const auto frame = assembly.flush(100.06);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->stamp, 5.0);
  EXPECT_EQ(frame->frame.valid, std::vector<bool>({false, false, true}));
  EXPECT_FALSE(assembly.flush(101.0));  // nothing pending any more
}

TEST(SensorAssembly, LateReadingsAreDroppedAndTimeJumpsRestart) {
  SensorAssembly assembly = threeSensors();
  for (std::size_t i = 0; i < 3; ++i) assembly.add(i, reading(2.0, {0.0, 0.0, 1.0}), 0.0);
  EXPECT_TRUE(assembly.add(0, reading(1.9, {0.0, 0.0, 1.0}), 0.0).empty());
  EXPECT_TRUE(assembly.add(1, reading(2.0, {0.0, 0.0, 1.0}), 0.0).empty());  // a repeat
  EXPECT_EQ(assembly.lateReadings(), 2);
  // A looping bag: 10 s back starts a new time line instead of dropping everything.
  for (std::size_t i = 0; i < 2; ++i) assembly.add(i, reading(-8.0, {0.0, 0.0, 1.0}), 0.0);
  const auto frames = assembly.add(2, reading(-8.0, {0.0, 0.0, 1.0}), 0.0);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].stamp, -8.0);
  EXPECT_EQ(assembly.timeJumps(), 1);
}

TEST(SensorAssembly, ASegmentWithoutASensorIsAlwaysInvalid) {
  SensorAssembly assembly({{"only", 2, Eigen::Vector3d::Zero()}}, 3, SensorAssemblyParameters{});
  const auto frames = assembly.add(0, reading(1.0, {0.0, 0.0, 0.24}), 0.0);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].frame.valid, std::vector<bool>({false, true, false}));
  EXPECT_EQ(assembly.incompleteFrames(), 0);  // every configured sensor reported
}

TEST(SensorAssembly, RefusesABadConfiguration) {
  const SensorAssemblyParameters p;
  EXPECT_THROW(SensorAssembly({{"a", 4, Eigen::Vector3d::Zero()}}, 3, p), std::invalid_argument);
  EXPECT_THROW(SensorAssembly({{"a", 0, Eigen::Vector3d::Zero()}}, 3, p), std::invalid_argument);
  EXPECT_THROW(
      SensorAssembly({{"a", 1, Eigen::Vector3d::Zero()}, {"b", 1, Eigen::Vector3d::Zero()}}, 3, p),
      std::invalid_argument);
  EXPECT_THROW(SensorAssembly({{"a", 1, Eigen::Vector3d(0.0, std::nan(""), 0.0)}}, 3, p),
               std::invalid_argument);
  SensorAssemblyParameters bad;
  bad.scale = 0.0;
  EXPECT_THROW(SensorAssembly({{"a", 1, Eigen::Vector3d::Zero()}}, 3, bad), std::invalid_argument);
  try {
    SensorAssembly({{"a", 1, Eigen::Vector3d::Zero()}, {"b", 1, Eigen::Vector3d::Zero()}}, 3, p);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensors[1].segment"), std::string::npos) << e.what();
  }
}
