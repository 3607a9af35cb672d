// Live tuning in the core: which fields a running component may change, and a retuned
// estimator that keeps its state and applies the new values from the next step on.
#include "continuum_navigation/avoidance_parameters.hpp"
#include "continuum_navigation/innovation_test.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/simulation/em_tracker.hpp"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

using namespace continuum_navigation;

namespace {

template <typename S>
std::set<std::string> names(S s, bool live) {
  std::set<std::string> result;
  for (const auto& field : fieldTexts([&](FieldVisitor& v) {
         if (live) {
           s.visitLiveFields(v);
         } else {
           s.visitFields(v);
         }
       })) {
    result.insert(field.first);
  }
  return result;
}

/// The message of the invalid_argument `f` throws ("" if none).
template <typename F>
std::string refusal(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

/// An estimator with every segment active on a fixed pose (fixed seed).
/// One process-noise mode: the plain EKF, whose prediction grows P by exactly Q (Eq. 9).
EstimatorParameters plainFilter() {
  EstimatorParameters p;
  p.process_noise_modes = 1;
  return p;
}

struct RunningEstimator {
  explicit RunningEstimator(const EstimatorParameters& parameters = EstimatorParameters{})
      : estimator(kinematics, parameters) {
    for (int k = 0; k < 600 && !estimator.fullyActive(); ++k) step();
    for (int k = 0; k < 40; ++k) step();
  }
  Kinematics kinematics{ManipulatorParameters{}};
  MultiStageEkf estimator;
  EmTracker tracker{kinematics, TrackerParameters{}};
  Eigen::VectorXd truth = (Eigen::VectorXd(9) << 0.004, -0.006, 0.002, -0.005, 0.008, -0.003,
                           0.006, -0.002, -0.004).finished();

  void step() { estimator.step(Eigen::VectorXd::Zero(9), tracker.measure(truth)); }
  /// A step without readings: only the prediction P + Q (Eq. 9).
  void predictOnly() {
    estimator.step(Eigen::VectorXd::Zero(9), Eigen::VectorXd::Zero(9),
                   std::vector<bool>(3, false));
  }
};

}  // namespace

TEST(LiveTuning, LiveFieldsAreFieldsAndTheSharedQuantitiesAreNot) {
  const std::set<std::string> all = names(AvoidanceParameters{}, false);
  const std::set<std::string> live = names(AvoidanceParameters{}, true);
  for (const std::string& name : live) EXPECT_TRUE(all.count(name)) << name;
  for (const char* name : {"c", "eta", "rho0", "omega", "min_distance", "combination"}) {
    EXPECT_TRUE(live.count(name)) << name;
  }
  for (const char* name :
       {"body_radius", "tendon_min", "tendon_max", "tendon_velocity_max", "dt"}) {
    EXPECT_FALSE(live.count(name)) << name;
  }
  const std::set<std::string> estimator_all = names(EstimatorParameters{}, false);
  const std::set<std::string> estimator_live = names(EstimatorParameters{}, true);
  for (const std::string& name : estimator_live) EXPECT_TRUE(estimator_all.count(name)) << name;
  for (const char* name : {"process_noise", "measurement_noise", "outlier_gate_confidence",
                           "activation_confidence", "activation_threshold"}) {
    EXPECT_TRUE(estimator_live.count(name)) << name;
  }
  for (const char* name : {"init_state", "activation", "activation_window", "dt"}) {
    EXPECT_FALSE(estimator_live.count(name)) << name;
  }
}

TEST(LiveTuning, StartupFieldChangesAreRefusedByName) {
  AvoidanceParameters running, requested;
  requested.eta = 5e-7;
  requested.combination = AvoidanceParameters::Combination::Priority;
  EXPECT_NO_THROW(requireStartupFieldsUnchanged(running, requested));
  requested.body_radius = 0.02;
  const std::string message =
      refusal([&] { requireStartupFieldsUnchanged(running, requested); });
  EXPECT_NE(message.find("avoidance.body_radius"), std::string::npos) << message;
  EXPECT_NE(message.find("start-up"), std::string::npos) << message;
}

TEST(LiveTuning, RetunedProcessNoiseIsThePredictionsNewQ) {
  RunningEstimator run(plainFilter());
  const Eigen::VectorXd state = run.estimator.state();
  const Eigen::MatrixXd p = run.estimator.covariance();
  EstimatorParameters tuned = plainFilter();
  tuned.process_noise = 1e-7;
  run.estimator.retune(tuned);
  EXPECT_EQ(run.estimator.state(), state);  // kept as it was
  EXPECT_EQ(run.estimator.covariance(), p);
  EXPECT_TRUE(run.estimator.fullyActive());
  run.predictOnly();
  const Eigen::MatrixXd grown = run.estimator.covariance() - p;
  EXPECT_TRUE(grown.isApprox(1e-7 * Eigen::MatrixXd::Identity(9, 9), 1e-9)) << grown.diagonal();
  EXPECT_DOUBLE_EQ(run.estimator.parameters().process_noise, 1e-7);
}

TEST(LiveTuning, RefusedRetuneChangesNothing) {
  RunningEstimator run(plainFilter());
  const Eigen::MatrixXd p = run.estimator.covariance();
  EstimatorParameters bad = plainFilter();
  bad.process_noise = -1.0;
  EXPECT_NE(refusal([&] { run.estimator.retune(bad); }).find("estimator.process_noise"),
            std::string::npos);
  EstimatorParameters startup = plainFilter();
  startup.process_noise = 1e-7;  // would be fine alone: the request goes as a whole
  startup.activation_window = 5;
  EXPECT_NE(refusal([&] { run.estimator.retune(startup); }).find("estimator.activation_window"),
            std::string::npos);
  run.predictOnly();
  EXPECT_TRUE((run.estimator.covariance() - p)
                  .isApprox(1e-10 * Eigen::MatrixXd::Identity(9, 9), 1e-9));
  EXPECT_DOUBLE_EQ(run.estimator.parameters().process_noise, 1e-10);
}

TEST(LiveTuning, OutlierGateTurnsOffAndOnAtRunTime) {
  RunningEstimator run;
  const auto jump = [&run] {
    TrackerFrame frame = run.tracker.measure(run.truth);
    frame.positions.segment<3>(6) += Eigen::Vector3d(0.05, 0.0, 0.0);  // 50 mm off: an outlier
    run.estimator.step(Eigen::VectorXd::Zero(9), frame);
  };
  const std::uint64_t gated = run.estimator.gatedMeasurements();
  jump();
  EXPECT_EQ(run.estimator.gatedMeasurements(), gated + 1);
  EstimatorParameters no_gate;
  no_gate.outlier_gate_confidence = 0.0;
  run.estimator.retune(no_gate);
  jump();
  EXPECT_EQ(run.estimator.gatedMeasurements(), gated + 1) << "gate off: the reading is used";
  run.estimator.retune(EstimatorParameters{});
  for (int k = 0; k < 20; ++k) run.step();  // back to the truth before the next outlier
  jump();
  EXPECT_EQ(run.estimator.gatedMeasurements(), gated + 2);
}

TEST(LiveTuning, InnovationTestAtANewConfidenceIsTheTestBuiltAtIt) {
  InnovationTest retuned(20, 0.99);
  retuned.setConfidence(0.9);
  const InnovationTest built(20, 0.9);
  EXPECT_DOUBLE_EQ(retuned.threshold(), built.threshold());
  EXPECT_DOUBLE_EQ(retuned.spreadThreshold(), built.spreadThreshold());
  EXPECT_LT(retuned.threshold(), InnovationTest(20, 0.99).threshold());
}
