/**
 * @file multi_stage_ekf.hpp
 * @brief Multi-stage pose estimation (Algorithm 1): an EKF (ekf.hpp) over the n active
 *        segments, n growing from 1 to N as the estimate of the last active tip converges.
 *
 * Use, once per tracker frame:
 * @code
 *   MultiStageEkf estimator(kinematics, parameters);
 *   estimator.step(u, frame.positions, frame.valid);   // u: 3N [m/s], y: 3N [m], N flags
 *   estimator.fullState();           // 3N tendon deviations [m]
 *   estimator.tipCovariance(i);      // 3 x 3 [m^2]
 * @endcode
 * With ActivationCriterion::kAllSegments it is the standard EKF (all N segments from the start).
 */
#pragma once

#include "continuum_navigation/ekf.hpp"
#include "continuum_navigation/estimator_parameters.hpp"
#include "continuum_navigation/innovation_test.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/tracker_frame.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <vector>

namespace continuum_navigation {

class MultiStageEkf {
 public:
  /**
   * @param kinematics manipulator geometry (kept by reference; must outlive the estimator).
   * @throws std::invalid_argument if the parameters are out of range (see validate()).
   */
  MultiStageEkf(const Kinematics& kinematics, const EstimatorParameters& parameters);

  /// Back to the start of Algorithm 1: n = 1 (N for kAllSegments), every tendon at init_state,
  /// P = P0, counters cleared.
  void reset();
  /**
   * @brief As reset(), with InitState() given per tendon instead of estimator.init_state.
   * @param init_state 3N deviations [m], finite and within +-state_bound_fraction L.
   * @throws std::invalid_argument on a wrong size or a value out of range (nothing changes).
   */
  void reset(const Eigen::VectorXd& init_state);

  /**
   * @brief One sample of Algorithm 1 (lines 7-16): predict with u, update with the valid tips of
   *        the active segments, then the activation test (which may add the next segment).
   * @param u tendon velocities of all N segments, 3N [m/s]; must be finite.
   * @param y measured tip positions of all N segments, 3N [m].
   * @param valid N flags, true = the sensor gave a reading in this frame. A tip whose flag is
   *        false, or whose three entries are not all finite, is not used; a tip that is flagged
   *        valid but has a non-finite entry is counted in rejectedMeasurements(). A rejected tip
   *        never touches the state or P.
   * @throws std::invalid_argument on a wrong size or a non-finite u (then nothing changes).
   */
  void step(const Eigen::VectorXd& u, const Eigen::VectorXd& y, const std::vector<bool>& valid);
  /// step(u, frame.positions, frame.valid).
  void step(const Eigen::VectorXd& u, const TrackerFrame& frame);
  /**
   * @brief As step(), predicting over the real interval since the previous frame instead of
   *        estimator.dt: x <- x + interval u, and Q scaled by interval / estimator.dt.
   * @param interval [s], finite and > 0 (a caller bounds it: see the pose estimator node).
   * @throws std::invalid_argument as step(), or on an interval out of range.
   */
  void step(const Eigen::VectorXd& u, const TrackerFrame& frame, double interval);

  /**
   * @brief New values of the live fields (EstimatorParameters::visitLiveFields: Q, R, P0 of the
   *        next segment and of a re-acquisition, the activation thresholds, the outlier gate,
   *        the iterations) from the next step on; the state, P, the stage and the innovation
   *        windows are kept.
   * @throws std::invalid_argument naming the parameter if a value is out of range or a
   *         start-up field (init_state, activation, activation_window, state_bound_fraction,
   *         dt) differs from the running one; then nothing changes.
   */
  void retune(const EstimatorParameters& parameters);

  int numSegments() const { return num_segments_; }          ///< N
  int activeSegments() const { return ekf_.numSegments(); }  ///< n
  bool fullyActive() const { return activeSegments() == num_segments_; }
  const Eigen::VectorXd& state() const { return ekf_.state(); }            ///< x_hat, 3n [m]
  const Eigen::MatrixXd& covariance() const { return ekf_.covariance(); }  ///< P, 3n x 3n [m^2]
  /// 3N tendon deviations [m]: the estimate of the active segments followed by the placeholders
  /// of the inactive ones (init_state, dead-reckoned with u).
  Eigen::VectorXd fullState() const;
  /// Estimated tip positions of all N segments, g(fullState()) (Eq. 11), 3N [m].
  const Eigen::VectorXd& tipPositions() const { return tip_positions_; }
  /**
   * @brief Position covariance of tip i (0-based, < N) [m^2]: the 3 x 3 block J_i P J_i^T of
   *        C P C^T, with P extended by P0 for inactive segments (their prior uncertainty).
   */
  Eigen::Matrix3d tipCovariance(int i) const;
  /**
   * @brief Position covariance of any backbone point [m^2]: J P J^T at the full state (J its
   *        position Jacobian), P extended by P0 for inactive segments, as tipCovariance().
   * @throws std::invalid_argument for a point outside the N segments.
   */
  Eigen::Matrix3d positionCovariance(const BackbonePoint& point) const;
  /**
   * @brief epsilon of Eq. 15 [m]: sum over all N tips of norm(y_hat_i - y_i). The true tip
   *        positions are unknown to an estimator, so y_i is the latest valid measurement of tip i
   *        (a tip never measured yet contributes 0).
   */
  double estimationError() const { return estimation_error_; }
  /// Tips flagged valid whose entries were not finite, since reset() [-].
  std::uint64_t rejectedMeasurements() const { return rejected_; }
  /// Readings dropped by the outlier gate (estimator.outlier_gate_confidence) [-], since
  /// construction.
  std::uint64_t gatedMeasurements() const { return ekf_.gatedMeasurements(); }
  /// Times the gate re-acquired a tip after outlier_reacquire_readings rejections in a row [-].
  std::uint64_t reacquisitions() const { return ekf_.reacquisitions(); }
  /// Tips not used because their flag was false (dropout), since reset() [-].
  std::uint64_t missingMeasurements() const { return missing_; }
  /// Samples processed since reset() [-].
  std::uint64_t steps() const { return steps_; }
  /// Sample count at which segment i became active (0 for the first; -1 while inactive).
  long activationStep(int i) const { return activation_step_.at(i); }
  const EstimatorParameters& parameters() const { return parameters_; }
  const Kinematics& kinematics() const { return *kinematics_; }
  /// The underlying EKF of the active segments (chain at the estimate, prior innovation).
  const Ekf& ekf() const { return ekf_; }

 private:
  /// step() over `interval` [s] (validated by the caller).
  void stepOver(const Eigen::VectorXd& u, const Eigen::VectorXd& y, const std::vector<bool>& valid,
                double interval);
  bool activationTestPasses(const Eigen::VectorXd& y, const std::vector<bool>& used);
  bool filteredResidualPasses(const std::vector<bool>& used);
  bool normalisedInnovationPasses(const std::vector<bool>& used);
  void activateNextSegment();
  /// The EKF's noise, iterations and outlier gate from parameters_.
  void configureEkf();
  void refreshOutputs(const Eigen::VectorXd& y, const std::vector<bool>& used);
  /// The chain of all N segments: the EKF's once fully active, else full_chain_ (placeholders).
  const ChainState& allSegments() const;

  const Kinematics* kinematics_;
  EstimatorParameters parameters_;
  int num_segments_;
  Ekf ekf_;
  Eigen::VectorXd placeholders_;  // 3N, used for the inactive segments only
  ChainState full_chain_;
  Eigen::VectorXd tip_positions_;
  Eigen::VectorXd last_residual_norm_;  // per tip, norm(y_hat_i - y_i) of its last reading
  // kFilteredResidual: last activation_window prior innovations per active tip (ring buffers).
  std::vector<std::vector<Eigen::Vector3d>> innovation_windows_;
  std::vector<int> window_next_;
  InnovationTest innovation_test_;  // kNormalisedInnovation
  std::deque<double> tip_traces_;   // kNormalisedInnovation: newest tip's covariance trace
  double estimation_error_ = 0.0;
  std::uint64_t rejected_ = 0;
  std::uint64_t missing_ = 0;
  std::uint64_t steps_ = 0;
  std::vector<long> activation_step_;
  std::vector<bool> used_;
};

}  // namespace continuum_navigation
