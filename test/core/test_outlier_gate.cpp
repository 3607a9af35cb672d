// Outliers: the simulated tracker's displaced readings, the EKF's Mahalanobis gate and its
// re-acquisition, and the estimator with 2 % outlier frames in a batch.
#include "continuum_navigation/ekf.hpp"
#include "continuum_navigation/chi_square.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/simulation/em_tracker.hpp"
#include "continuum_navigation/simulation/evaluator.hpp"
#include "zero_input_batch.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

using namespace continuum_navigation;

namespace {
Eigen::VectorXd bentState() {
  Eigen::VectorXd q(9);
  q << 0.004, -0.003, -0.001, -0.002, 0.004, -0.002, 0.001, 0.002, -0.003;
  return q;
}

/// An EKF that has tracked the state q for a while with exact readings (a settled estimate).
Ekf settledEkf(const Kinematics& kin, const Eigen::VectorXd& q, double gate) {
  Ekf ekf(kin, 1e-10, 2.5e-5, 0.1);
  ekf.setUpdateIterations(5, 1e-4);
  ekf.reset(q, 1e-6 * Eigen::MatrixXd::Identity(9, 9));
  if (gate > 0.0) ekf.setOutlierGate(gate, 8, 1.3333e-4);
  const Eigen::VectorXd y = ChainState(kin, q).tipPositions();
  for (int k = 0; k < 50; ++k) {
    ekf.predict(Eigen::VectorXd::Zero(9), 0.025);
    ekf.update(y, {true, true, true});
  }
  return ekf;
}
}  // namespace

TEST(Tracker, OutliersAreDisplacedByTheirMagnitudeAndLeaveTheNoiseAlone) {
  const Kinematics kin{ManipulatorParameters{}};
  const Eigen::VectorXd q = bentState();
  const Eigen::VectorXd tips = ChainState(kin, q).tipPositions();
  TrackerParameters p;
  p.noise_stddev = 0.0;
  p.outlier_probability = 0.3;
  p.outlier_magnitude = 0.08;
  EmTracker tracker(kin, p);
  int outliers = 0;
  for (int k = 0; k < 200; ++k) {
    const TrackerFrame frame = tracker.measure(q);
    for (int i = 0; i < 3; ++i) {
      const double d = (frame.positions.segment<3>(3 * i) - tips.segment<3>(3 * i)).norm();
      EXPECT_TRUE(frame.valid[i]);  // an outlier is flagged valid, as a real tracker does
      if (tracker.lastOutliers()[i]) {
        EXPECT_NEAR(d, 0.08, 1e-12);
        ++outliers;
      } else {
        EXPECT_EQ(d, 0.0);
      }
    }
  }
  EXPECT_EQ(static_cast<std::uint64_t>(outliers), tracker.outliers());
  EXPECT_NEAR(outliers / 600.0, 0.3, 0.06);
  // With outliers the noise sequence is the one without them (its own random stream).
  TrackerParameters noisy, noisy_outliers;
  noisy.seed = noisy_outliers.seed = 5;
  noisy_outliers.outlier_probability = 0.5;
  EmTracker a(kin, noisy), b(kin, noisy_outliers);
  for (int k = 0; k < 20; ++k) {
    const TrackerFrame fa = a.measure(q), fb = b.measure(q);
    for (int i = 0; i < 3; ++i) {
      if (!b.lastOutliers()[i]) {
        EXPECT_EQ(fa.positions.segment<3>(3 * i), fb.positions.segment<3>(3 * i));
      }
    }
  }
}

TEST(OutlierGate, ATenCentimetreJumpIsDroppedAndCounted) {
  const Kinematics kin{ManipulatorParameters{}};
  const Eigen::VectorXd q = bentState();
  Ekf ekf = settledEkf(kin, q, chiSquareQuantile(3.0, 0.9999));
  const Eigen::VectorXd x = ekf.state();
  Eigen::VectorXd y = ChainState(kin, q).tipPositions();
  y.segment<3>(6) += Eigen::Vector3d(0.1, 0.0, 0.0);  // the top sensor 10 cm off
  ekf.predict(Eigen::VectorXd::Zero(9), 0.025);
  EXPECT_EQ(ekf.update(y, {true, true, true}), 2);
  EXPECT_TRUE(ekf.gatedInLastUpdate(2));
  EXPECT_FALSE(ekf.gatedInLastUpdate(0));
  EXPECT_EQ(ekf.gatedMeasurements(), 1u);
  EXPECT_LT((ekf.state() - x).cwiseAbs().maxCoeff(), 1e-6);  // the good tips held it in place
  // Without the gate the same reading drags the estimate.
  Ekf open = settledEkf(kin, q, 0.0);
  open.predict(Eigen::VectorXd::Zero(9), 0.025);
  open.update(y, {true, true, true});
  EXPECT_GT((open.tipPositions() - ChainState(kin, q).tipPositions()).norm(), 1e-3);
}

TEST(OutlierGate, ATrueStepOfTheArmIsReacquired) {
  // The arm really moves (e.g. an unmodelled push): its readings fail the gate 8 times in a row,
  // then the estimator takes the arm to have moved and follows it.
  const Kinematics kin{ManipulatorParameters{}};
  const Eigen::VectorXd q = bentState();
  Ekf ekf = settledEkf(kin, q, chiSquareQuantile(3.0, 0.9999));
  Eigen::VectorXd moved = q;
  moved.segment<3>(3) += Eigen::Vector3d(0.01, -0.01, 0.0);  // segment 2 bends by 1 cm of tendon
  const Eigen::VectorXd y = ChainState(kin, moved).tipPositions();
  for (int k = 0; k < 200; ++k) {
    ekf.predict(Eigen::VectorXd::Zero(9), 0.025);
    ekf.update(y, {true, true, true});
  }
  EXPECT_GE(ekf.reacquisitions(), 1u);
  EXPECT_LE(ekf.gatedMeasurements(), 16u);  // 8 per re-acquired tip at most
  EXPECT_LT((ekf.tipPositions() - y).norm(), 1e-4);
}

TEST(OutlierGate, AReacquisitionOpensOnlyTheSegmentOfItsTip) {
  // Only the top segment moves: tips 1 and 2 still agree, so re-acquiring tip 3 must not let
  // the update bend segments 1 and 2 to explain it (on a long arm that cascades).
  const Kinematics kin{ManipulatorParameters{}};
  const Eigen::VectorXd q = bentState();
  Ekf ekf = settledEkf(kin, q, chiSquareQuantile(3.0, 0.9999));
  Eigen::VectorXd moved = q;
  moved.segment<3>(6) += Eigen::Vector3d(0.01, -0.01, 0.0);
  const Eigen::VectorXd y = ChainState(kin, moved).tipPositions();
  double lower_moved = 0.0;
  for (int k = 0; k < 200; ++k) {
    ekf.predict(Eigen::VectorXd::Zero(9), 0.025);
    ekf.update(y, {true, true, true});
    lower_moved =
        std::max(lower_moved, (ekf.state().head<6>() - q.head<6>()).cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(ekf.reacquisitions(), 1u);
  EXPECT_LT(lower_moved, 1e-4) << "segments 1 and 2 moved";
  EXPECT_LT((ekf.state() - moved).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(OutlierGate, ParametersAreChecked) {
  EstimatorParameters p;
  p.outlier_gate_confidence = 0.5;
  try {
    p.validate();
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0 (no gate) or [0.9, 0.999999]"), std::string::npos);
  }
  p.outlier_gate_confidence = 0.9999;
  p.outlier_reacquire_readings = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  TrackerParameters t;
  t.outlier_probability = 1.5;
  EXPECT_THROW(t.validate(), std::invalid_argument);
}

TEST(OutlierGate, TwoPercentOutlierFramesInABatch) {
  // 2 % of frames with a 10 cm outlier on one sensor (probability 0.0067 per sensor): with the
  // gate every trial converges and no outlier moves a settled estimated tip by 5 mm; without it
  // they drag it further.
  const auto run = [](double gate) {
    return test::zeroInputBatch(60, [&](EvaluationConfig* config, ParameterTable*) {
      config->tracker.outlier_probability = 0.0067;
      config->tracker.outlier_magnitude = 0.1;
      config->estimator.outlier_gate_confidence = gate;
    });
  };
  const auto largest_jump = [](const EvaluationResult& r) {
    double jump = 0.0;
    for (const TrialResult& t : r.trials) {
      jump = std::max(jump, t.metrics.get("outlier_tip_jump_max"));
    }
    return jump;
  };
  const EvaluationResult gated = run(0.9999);
  EXPECT_GE(gated.summary.get("converged_fraction"), 0.98);
  EXPECT_LE(gated.summary.get("tip_rmse"), 1.5e-3);
  EXPECT_GT(gated.summary.get("gated_measurements_mean"), 4.0);
  EXPECT_LT(largest_jump(gated), 5e-3);
  const EvaluationResult open = run(0.0);
  EXPECT_EQ(open.summary.get("gated_measurements_mean"), 0.0);
  EXPECT_GT(largest_jump(open), 2.0 * largest_jump(gated));
}
