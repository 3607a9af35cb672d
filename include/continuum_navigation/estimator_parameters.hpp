/**
 * @file estimator_parameters.hpp
 * @brief Parameters of the (multi-stage) EKF pose estimator (Sec. III-A, Table I defaults).
 */
#pragma once

#include "continuum_navigation/parameter_fields.hpp"

#include <Eigen/Core>

#include <string>

namespace continuum_navigation {

/**
 * @brief When the multi-stage EKF (Algorithm 1) adds the next segment.
 *
 * - kSingleSample: the paper's test (Algorithm 1, lines 12-16): one posterior residual
 *   e = y_hat_{k|k} - y_k of the last active tip, norm(e) < delta. With sigma = delta = 5 mm and
 *   a large initial covariance (gain close to 1) it can fire long before the segment converged.
 * - kFilteredResidual (default): the prior innovation nu = y_k - g(x_hat_{k|k-1}) of every active
 *   tip is averaged over its last activation_window readings (moving average); the next segment
 *   is added once every active tip has activation_window readings, every averaged innovation has
 *   a norm below delta, and the position standard deviation of the last active tip,
 *   sqrt(trace(C P C^T) / 3), is below activation_tip_stddev. The average reduces the sensor
 *   noise by sqrt(activation_window), so the test sees the estimation error, not one noisy
 *   sample.
 * - kNormalisedInnovation: scale-free. Every active tip's prior innovations over its last
 *   activation_window readings must be consistent with zero mean at activation_confidence, judged
 *   by the filter's own innovation covariance (InnovationTest, a chi-square test), and the last
 *   active tip's posterior position covariance must be below activation_covariance_ratio times
 *   R (trace against trace) or have settled (changed by less than activation_covariance_settled
 *   over the window): every threshold is relative, none is a length.
 * - kAllSegments: the standard EKF, all N segments active from the first step (for comparison,
 *   Fig. 4).
 */
enum class ActivationCriterion {
  kSingleSample,
  kFilteredResidual,
  kNormalisedInnovation,
  kAllSegments
};

/// "single_sample" | "filtered_residual" | "normalised_innovation" | "all_segments".
std::string toString(ActivationCriterion criterion);
/// Inverse of toString(); also accepts "paper" (= single_sample) and "standard" (= all_segments).
/// @throws std::invalid_argument naming estimator.activation and the accepted values.
ActivationCriterion activationCriterionFromString(const std::string& name);

/**
 * @brief EKF and staging parameters. Covariances are isotropic: Q = process_noise I,
 *        R = measurement_noise I, P0 = initial_covariance I, each of the active size 3n.
 */
struct EstimatorParameters {
  double process_noise = 1e-10;       ///< Q diagonal [m^2] (Table I: 1e-10), >= 0
  /// Relative error of the commanded tendon motion [-], in [0, 10]: each prediction adds
  /// (actuation_noise dt u_j)^2 to Q's diagonal, so that P grows with the motion a model that is
  /// not the arm (a rod, a real arm) renders wrongly; 0: Q alone (Eq. 9, the paper).
  double actuation_noise = 0.0;
  double measurement_noise = 2.5e-5;  ///< R diagonal [m^2] (Table I: 2.5e-5 = (5 mm)^2), > 0
  /// P0 diagonal for a newly activated segment [m^2]. Not given in the paper; default
  /// (20 mm)^2 / 3 = 1.333e-4, the variance of a tendon deviation uniform in +-20 mm.
  double initial_covariance = 1.3333333333333333e-4;
  /// InitState(): every tendon deviation of a newly activated segment starts at this value [m]
  /// (0 = straight segment of nominal length, the middle of the working range). While a segment
  /// is inactive its placeholder is dead-reckoned with the input (Eq. 6), so with u = 0 it stays
  /// at init_state. Must lie within +-state_bound_fraction L.
  double init_state = 0.0;
  double activation_threshold = 5e-3;  ///< delta [m] (Table I: 5e-3), > 0
  /// Stage activation test. Default kNormalisedInnovation: its thresholds are relative to the
  /// filter's own S and R, so it holds on any N, Q and R (docs/estimation.md, the goal grid).
  ActivationCriterion activation = ActivationCriterion::kNormalisedInnovation;
  /// kFilteredResidual and kNormalisedInnovation: moving-average length = minimum readings per
  /// stage [samples], in [1, 100000].
  int activation_window = 20;
  /// kFilteredResidual: the last active tip's position std must be below this [m], > 0.
  double activation_tip_stddev = 1e-3;
  /// kNormalisedInnovation: confidence of the chi-square test of the windowed mean innovation
  /// [-], in [0.5, 0.9999] (higher: a larger remaining bias passes).
  double activation_confidence = 0.99;
  /// kNormalisedInnovation: the last active tip's posterior position covariance must be below
  /// this fraction of R (trace against trace) [-], in (0, 10]: the tip is known better than one
  /// reading tells, whatever the sensor's noise.
  double activation_covariance_ratio = 0.25;
  /// kNormalisedInnovation: ... or its trace has changed by less than this fraction over the
  /// last activation_window samples [-], in [0, 1] (0: the ratio alone): where Q holds the
  /// posterior above the ratio, it has settled and waiting longer does not lower it.
  double activation_covariance_settled = 0.1;
  /// Outlier gate: a tip reading whose normalised innovation squared exceeds the chi^2(3)
  /// quantile at this confidence is dropped (Ekf::setOutlierGate) [-]; 0 = no gate, else in
  /// [0.9, 0.999999]. Default 0.9999 (21.1, a 4.6 sigma reading): about one honest reading in
  /// 10^4 is dropped, an EM tracker's metal-induced jumps are.
  double outlier_gate_confidence = 0.9999;
  /// Outlier gate: after this many dropped readings in a row of one tip, the next is taken as
  /// the arm having moved: the covariance of the segment ending at that tip grows by
  /// initial_covariance and the reading is used [samples], in [1, 100000].
  int outlier_reacquire_readings = 8;
  /// The estimate is confined to |l_ij| <= state_bound_fraction L, in (0, 1): keeps every arc
  /// length positive so the kinematics stays defined, while leaving room beyond any real tendon
  /// limit so that physically impossible estimates (Fig. 4) remain visible.
  double state_bound_fraction = 0.9;
  /// Linearisations per measurement update, in [1, 100]: 1 = the plain EKF of Eq. 8; more =
  /// iterated EKF (Gauss-Newton re-linearisation of g at the latest iterate, same prior and R).
  /// Default 5: with one linearisation the large first corrections of a newly activated segment
  /// leave a bias that Q = 1e-10 I never lets the filter remove (docs/estimation.md); in steady
  /// state iteration_tolerance stops after the first linearisation.
  int update_iterations = 5;
  /// Iterated EKF: no further linearisation once an iteration moved every tendon by less than
  /// this [m], in [0, 1] (second-order linearisation error of a 0.1 mm step is ~1 um).
  double iteration_tolerance = 1e-4;
  double dt = 0.025;  ///< Delta t of Eq. 6 [s] (Table I: 0.025), in [1e-6, 1]
  /// Process-noise modes of an interacting multiple model filter [-], in [1, 8]: 1 = one EKF with
  /// Q (Eq. 8); M > 1 runs M EKFs that differ only in Q, mode j with Q process_noise_mode_ratio^j,
  /// mixed each step and weighted by the likelihood of their innovations (Ekf::
  /// setProcessNoiseModes), so process_noise is the largest walk the filter allows and the tracker
  /// data decide how much of it the arm shows (docs/estimation.md).
  int process_noise_modes = 2;
  /// Factor between consecutive process-noise modes [-], in [1e-6, 0.9].
  double process_noise_mode_ratio = 0.01;
  /// Probability per nominal period dt that the arm leaves its process-noise mode [-], in
  /// [1e-6, 0.5]: the filter expects a mode to last 1 / process_noise_mode_switch periods.
  double process_noise_mode_switch = 0.01;
  /// Probability per dt that the arm leaves the nominal mode (Q itself) [-], in [1e-6, 0.5], or
  /// 0 = process_noise_mode_switch. Smaller, the filter keeps believing Q where the data cannot
  /// tell a walk from none (docs/estimation.md, "Process-noise modes").
  double process_noise_mode_nominal_switch = 3e-4;
  /// Where each EM sensor sits in the tip frame of its segment (z along the backbone), as
  /// mounted on the end disk [m], each in [-0.1, 0.1]. 0 is Eq. 7 (the sensor at the tip); with
  /// an offset the filter measures g_i(x) = p_tip_i + R_tip_i offset (Ekf::setSensorOffset), for
  /// position-only sensors whose offset the tracker bridge cannot remove.
  double sensor_offset_x = 0.0;
  double sensor_offset_y = 0.0;
  double sensor_offset_z = 0.0;

  Eigen::Vector3d sensorOffset() const {
    return Eigen::Vector3d(sensor_offset_x, sensor_offset_y, sensor_offset_z);
  }

  /// @throws std::invalid_argument naming the parameter (estimator.<field>), its value and range.
  void validate() const;
  /// As validate(), and checks init_state against +-state_bound_fraction segment_length [m].
  void validate(double segment_length) const;
  /// Calls the visitor with every field by name (`estimator.<field>` in YAML and `--set`,
  /// `~estimator/<field>` on the ROS parameter server).
  void visitFields(FieldVisitor& visitor);
  /// The fields a running estimator can change (MultiStageEkf::retune, docs/live_tuning.md): all
  /// but init_state, activation, activation_window, state_bound_fraction, dt, the sensor
  /// offset and the process-noise modes.
  void visitLiveFields(FieldVisitor& visitor);
  static constexpr const char* kGroup = "estimator";
};

}  // namespace continuum_navigation
