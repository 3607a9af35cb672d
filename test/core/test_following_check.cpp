// The commanded-vs-observed check: silent on an arm that follows its commands (batch, fixed
// seeds), reports a stalled actuator, an arm moved without a command and a frozen sensor.
#include "continuum_navigation/following_check.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/simulation/em_tracker.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace continuum_navigation;

namespace {
enum class Fault { kNone, kStalled, kUncommanded, kFrozen };

/// Tendon rates bending every segment back and forth [m/s] (each triplet sums to zero).
Eigen::VectorXd bendingCommand(int num_segments, double amplitude, double t) {
  Eigen::VectorXd u(3 * num_segments);
  for (int i = 0; i < num_segments; ++i) {
    const double phase = 2.0 * M_PI * t / (3.0 + i) + i;
    for (int j = 0; j < 3; ++j) u[3 * i + j] = amplitude * std::cos(phase + 2.0 * M_PI * j / 3.0);
  }
  return u;
}

struct Outcome {
  int first_fault_frame = -1;  // first frame with a faulty tip (-1: none)
  FollowingCheck::Verdict verdict = FollowingCheck::Verdict::kFollows;  // at the end, worst tip
};

/// The estimator and the check on a simulated arm; the fault starts at frame `fault_from`.
Outcome run(Fault fault, double amplitude, std::uint64_t seed, int frames, int fault_from = 0) {
  const Kinematics kin{ManipulatorParameters{}};
  const EstimatorParameters ep;
  MultiStageEkf estimator(kin, ep);
  TrackerParameters tp;
  tp.seed = seed;
  EmTracker tracker(kin, tp);
  FollowingCheck check(kin.numSegments(), ep.measurement_noise, FollowingCheckParameters{});
  Eigen::VectorXd truth = Eigen::VectorXd::Zero(kin.stateSize());
  ChainState chain(kin);
  TrackerFrame frozen;
  Outcome outcome;
  for (int k = 0; k < frames; ++k) {
    const bool faulty = fault != Fault::kNone && k >= fault_from;
    const Eigen::VectorXd u = bendingCommand(kin.numSegments(), amplitude, k * ep.dt);
    const Eigen::VectorXd commanded = fault == Fault::kUncommanded && faulty ? 0.0 * u : u;
    if (!(fault == Fault::kStalled && faulty)) truth += ep.dt * u;
    TrackerFrame frame = tracker.measure(truth);
    if (fault == Fault::kFrozen && faulty) {
      if (frozen.positions.size() == 0) frozen = frame;
      frame = frozen;
    }
    // What the node gives the check: J u dt of every tip at the estimate (placeholders for the
    // segments not estimated yet).
    chain.update(estimator.fullState());
    const Eigen::VectorXd displacement = chain.tipJacobian() * (ep.dt * commanded);
    // As the node: the tips of the estimated segments only.
    TrackerFrame checked = frame;
    for (int i = estimator.activeSegments(); i < kin.numSegments(); ++i) checked.valid[i] = false;
    estimator.step(commanded, frame);
    check.add(displacement, checked);
    if (check.faultyTips() > 0 && outcome.first_fault_frame < 0) outcome.first_fault_frame = k;
  }
  for (int i = 0; i < kin.numSegments(); ++i) {
    if (check.verdict(i) != FollowingCheck::Verdict::kFollows) outcome.verdict = check.verdict(i);
  }
  return outcome;
}
}  // namespace

TEST(FollowingCheck, SilentOnAnArmThatFollowsItsCommands) {
  // 40 trials x 15 s, fast (5 mm/s tendons) and slow (1 mm/s) bending, sensor noise = R.
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    for (double amplitude : {0.005, 0.001}) {
      const Outcome o = run(Fault::kNone, amplitude, seed, 600);
      EXPECT_EQ(o.first_fault_frame, -1) << "seed " << seed << " amplitude " << amplitude;
    }
  }
}

TEST(FollowingCheck, ReportsAStalledActuatorWithinThreeSeconds) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    // 1 mm/s tendons: the tip moves at about 8 mm/s.
    const Outcome o = run(Fault::kStalled, 0.001, seed, 440, 200);
    EXPECT_GE(o.first_fault_frame, 200) << "seed " << seed;
    EXPECT_LE(o.first_fault_frame, 200 + 120) << "seed " << seed;
    EXPECT_EQ(o.verdict, FollowingCheck::Verdict::kNotFollowing);
  }
}

TEST(FollowingCheck, ReportsAnArmMovingWithoutACommand) {
  const Outcome o = run(Fault::kUncommanded, 0.002, 3, 440, 200);
  EXPECT_GE(o.first_fault_frame, 200);
  EXPECT_LE(o.first_fault_frame, 320);
  EXPECT_EQ(o.verdict, FollowingCheck::Verdict::kNotFollowing);
}

TEST(FollowingCheck, ReportsAFrozenSensorAfterItsRepeats) {
  const Outcome o = run(Fault::kFrozen, 0.0, 4, 300, 200);  // even on an arm at rest
  EXPECT_EQ(o.first_fault_frame, 200 + FollowingCheckParameters{}.frozen_frames - 1);
  EXPECT_EQ(o.verdict, FollowingCheck::Verdict::kFrozen);
}

TEST(FollowingCheck, RecoversAndForgets) {
  FollowingCheck check(1, 2.5e-5, FollowingCheckParameters{});
  TrackerFrame frame{Eigen::Vector3d(0.0, 0.0, 0.12), {true}};
  for (int k = 0; k < 12; ++k) check.add(Eigen::Vector3d::Zero(), frame);
  EXPECT_EQ(check.verdict(0), FollowingCheck::Verdict::kFrozen);
  EXPECT_EQ(check.repeatedReadings(0), 11);
  frame.positions.z() += 1e-4;
  check.add(Eigen::Vector3d::Zero(), frame);
  EXPECT_EQ(check.verdict(0), FollowingCheck::Verdict::kFollows);
  check.reset();
  EXPECT_EQ(check.repeatedReadings(0), 0);
  EXPECT_EQ(check.faultyTips(), 0);
  EXPECT_THROW(check.add(Eigen::VectorXd::Zero(6), frame), std::invalid_argument);
}

TEST(FollowingCheckParameters, ValidateNamesTheParameter) {
  FollowingCheckParameters p;
  p.window = 2;
  try {
    p.validate();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("following_check.window"), std::string::npos);
  }
  p = FollowingCheckParameters{};
  p.confidence = 1.0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = FollowingCheckParameters{};
  p.frozen_frames = 1;
  EXPECT_THROW(FollowingCheck(3, 2.5e-5, p), std::invalid_argument);
}
