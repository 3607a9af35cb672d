/**
 * @file ekf.hpp
 * @brief Extended Kalman filter of the tendon state of the first n segments from their tip
 *        positions (Eqs. 8-11).
 *
 * Model: x_{k+1} = x_k + dt u_k (Eq. 6, so A = I, Eq. 9) and y_k = g(x_k), the stacked tip
 * positions (Eq. 7) with C = dg/dx the stacked tip Jacobians (Eq. 10, ChainState::tipJacobian()).
 * The update linearises g at the predicted state (optionally iterated, see setUpdateIterations()).
 * With one process-noise mode (the paper's filter) it solves with S = C P C^T + R by an LDL^T
 * factorisation (unrolled for the fixed sizes 3, 6, 9, Eigen::LDLT otherwise) for the gain K and
 * updates P in Joseph form, (I - K C) P (I - K C)^T + K R K^T, symmetrised. Each mode of the
 * interacting multiple model needs only K nu and its likelihood: it factors S as L L^T
 * (Cholesky, no gain matrix), moves the state by (C P)^T L^-T L^-1 nu and updates P as the
 * symmetric rank update P - W^T W with W = L^-1 C P on the lower triangle, mirrored, skipping
 * the zero blocks of C (block lower triangular: tip i moves with the first i + 1 segments).
 * Sensors are per segment tip; a frame can carry any subset of them.
 *
 * With setProcessNoiseModes() it is an interacting multiple model (IMM) filter: M EKFs that
 * differ only in Q, mixed before every prediction and weighted after every update by the
 * likelihood of their innovations; state() and covariance() are then the mixture's.
 */
#pragma once

#include "continuum_navigation/kinematics.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace continuum_navigation {

class Ekf {
 public:
  /**
   * @param kinematics manipulator geometry (kept by reference; must outlive the filter).
   * @param process_noise Q = process_noise I [m^2], >= 0.
   * @param measurement_noise R = measurement_noise I [m^2], > 0.
   * @param state_bound every estimated l_ij is kept in [-state_bound, state_bound] [m],
   *        0 < state_bound < L, so that every arc length stays positive.
   * @throws std::invalid_argument on out-of-range values.
   */
  Ekf(const Kinematics& kinematics, double process_noise, double measurement_noise,
      double state_bound);

  /**
   * @brief Starts over with n = x0.size() / 3 segments.
   * @param x0 3n tendon deviations [m]; @param p0 3n x 3n symmetric positive definite [m^2].
   * @throws std::invalid_argument on a wrong size or a non-finite entry.
   */
  void reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& p0);

  /**
   * @brief Appends one segment (Algorithm 1, lines 3-5): the state grows by q_new, P by the
   *        block p_new with zero cross-covariance; the existing block of P is kept.
   */
  void addSegment(const Eigen::Vector3d& q_new, const Eigen::Matrix3d& p_new);

  /**
   * @brief Prediction (Eq. 8, first two lines): x <- x + dt u, P <- P + s Q.
   * @param u 3n [m/s]. @param dt interval [s].
   * @param noise_scale s [-], >= 0: Q is the noise of one nominal period, so a prediction over
   *        k periods adds k Q (a random walk's variance grows with the interval).
   */
  void predict(const Eigen::VectorXd& u, double dt, double noise_scale = 1.0);

  /**
   * @brief Measurement update (Eq. 8, last three lines) with the tips whose flag is true.
   * @param y 3n measured tip positions [m] (entries of unused tips are ignored).
   * @param use n flags; a tip is used only if its flag is true.
   * @return number of tips used. With none, x and P are unchanged.
   * Afterwards priorInnovation() holds y - g(x_{k|k-1}) and tipPositions() g(x_{k|k}).
   */
  int update(const Eigen::VectorXd& y, const std::vector<bool>& use);

  int numSegments() const { return static_cast<int>(x_.size() / 3); }
  const Eigen::VectorXd& state() const { return x_; }       ///< x_hat_{k|k}, 3n [m]
  const Eigen::MatrixXd& covariance() const { return p_; }  ///< P_{k|k}, 3n x 3n [m^2]
  /// y - g(x_hat_{k|k-1}) of the last update, 3n [m] (zero for tips not used).
  const Eigen::VectorXd& priorInnovation() const { return innovation_; }
  /**
   * @brief Covariance of tip i's prior innovation in the last update, S_i = C_i P_{k|k-1} C_i^T
   *        + R, 3 x 3 [m^2] (C_i at the predicted state; zero for a tip not used): the diagonal
   *        block of the S that the update's gain uses.
   * @throws std::invalid_argument for i outside [0, n).
   */
  const Eigen::Matrix3d& priorInnovationCovariance(int i) const;
  /// Chain evaluated at x_hat_{k|k}: tip positions (Eq. 11), Jacobians, any backbone point.
  const ChainState& chain() const { return posterior_; }
  /// y_hat_{k|k} = g(x_hat_{k|k}) (Eq. 11), 3n [m].
  Eigen::VectorXd tipPositions() const { return posterior_.tipPositions(); }
  /// Position covariance of tip i at x_hat_{k|k}: J_i P J_i^T, 3 x 3 [m^2].
  Eigen::Matrix3d tipCovariance(int i) const;

  /**
   * @brief Linearisations per update: 1 (default) is the EKF of Eq. 8; k > 1 is the iterated
   *        EKF, which re-linearises g at the latest iterate up to k - 1 more times before P is
   *        updated, stopping early once an iteration moved no tendon by tolerance or more.
   * @param tolerance [m], >= 0 (0 = always k linearisations).
   * @throws std::invalid_argument unless 1 <= iterations <= 100 and 0 <= tolerance <= 1.
   */
  void setUpdateIterations(int iterations, double tolerance = 0.0);

  /**
   * @brief A Mahalanobis gate on each tip's reading: a reading whose normalised innovation
   *        squared nu^T S^-1 nu exceeds threshold is an outlier and not used, unless it is the
   *        (reacquire_after + 1)-th in a row of that tip: then the arm, not the sensor, has moved
   *        away from the estimate, so the covariance of the segment ending at that tip grows
   *        by reacquire_covariance I and the reading is used (the gate cannot lock the filter
   *        out). Only that segment: the tips before it still agree, or re-acquire themselves;
   *        opening the whole chain lets one tip's reading bend every segment below it.
   *        A segment's tip is not gated in its first settle_updates updates after reset() or
   *        addSegment(): until then its estimate is not consistent with its covariance.
   * @param threshold on nu^T S^-1 nu [-] (e.g. chiSquareQuantile(3.0, 0.9999)); 0 = no gate.
   * @param reacquire_after readings in a row, >= 1. @param reacquire_covariance [m^2], >= 0.
   * @param settle_updates [-], >= 0.
   */
  void setOutlierGate(double threshold, int reacquire_after, double reacquire_covariance,
                      int settle_updates = 0);
  /// Whether the gate dropped tip i's reading in the last update.
  bool gatedInLastUpdate(int i) const;
  /// Readings the gate dropped, since construction [-].
  std::uint64_t gatedMeasurements() const { return gated_; }
  /// Times a tip's readings were re-acquired after reacquire_after rejections in a row [-].
  std::uint64_t reacquisitions() const { return reacquisitions_; }
  int updateIterations() const { return iterations_; }

  /**
   * @brief New Q = process_noise I and R = measurement_noise I from the next step on; the
   *        state and P are kept.
   * @throws std::invalid_argument as the constructor (then nothing changes).
   */
  void setNoise(double process_noise, double measurement_noise);

  double processNoise() const { return process_noise_; }

  /**
   * @brief From the next prediction on, Q gains (actuation_noise dt u_j)^2 on its diagonal: a
   *        relative error of the commanded motion (EstimatorParameters::actuation_noise).
   * @param actuation_noise [-], in [0, 10]. @throws std::invalid_argument otherwise.
   */
  void setActuationNoise(double actuation_noise);
  double actuationNoise() const { return actuation_noise_; }
  double measurementNoise() const { return measurement_noise_; }

  /**
   * @brief Where each sensor sits in the tip frame of its segment (Eq. 2): the measurement of
   *        tip i becomes g_i(x) = p_tip_i + R_tip_i offset, its Jacobian C_i includes the
   *        frame's rotation. Zero (the default) is Eq. 7: the sensor at the tip.
   * @param offset [m], finite. @throws std::invalid_argument otherwise.
   */
  void setSensorOffset(const Eigen::Vector3d& offset);
  const Eigen::Vector3d& sensorOffset() const { return sensor_offset_; }

  /**
   * @brief Interacting multiple model over the process noise (Bar-Shalom's IMM): mode j uses
   *        Q_j = scales[j] process_noise I. Before each prediction the modes' estimates are
   *        mixed through a Markov chain that leaves a mode with probability switch_probability
   *        per nominal period (shared equally among the others); after each update a mode's
   *        probability is multiplied by the Gaussian likelihood of its innovations N(nu_j; 0,
   *        S_j) and renormalised. state() and covariance() are the mixture's mean and covariance
   *        (spread of the modes included); the outlier gate and priorInnovation() use the
   *        mixture's prior. One scale (the default, {1}) is the plain EKF.
   *        Every mode restarts from the current estimate with the chain's stationary
   *        probabilities (equal ones when the nominal mode is left as often as the others).
   * @param scales M factors on Q [-], 1 <= M <= 8, each in (0, 1e6]; scales[0] is the nominal
   *        mode.
   * @param switch_probability [-], in (0, 0.5] (ignored for M = 1).
   * @param nominal_switch probability per nominal period of leaving the nominal mode [-], in
   *        (0, 0.5], or 0: switch_probability. Below switch_probability the chain believes the
   *        nominal Q unless the data show the arm walks less: where they cannot tell (a walk too
   *        small to see), the mixture keeps the nominal mode's covariance.
   * @throws std::invalid_argument otherwise (then nothing changes).
   */
  void setProcessNoiseModes(const std::vector<double>& scales, double switch_probability,
                            double nominal_switch = 0.0);
  int numModes() const { return static_cast<int>(mode_scales_.size()); }
  /// Probability of each process-noise mode after the last update (1 for a single mode) [-].
  const Eigen::VectorXd& modeProbabilities() const { return mode_probability_; }

 private:
  using ModeVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 8, 1>;  // per mode, no heap

  /// g_i(x) and C_i on `chain`: the tip, or the sensor attached to it.
  void measurementAndJacobian(const ChainState& chain, int i, Eigen::Vector3d* position,
                              Eigen::Matrix3Xd* jacobian) const;
  void clampState();
  void innovationProducts();  // cp_ = C P and s_ = C P C^T + R (modes: lower triangle) from c_, p_
  double gain();  // modes: l_, k_nu_ = K nu_ from cp_, s_; returns log N(nu_; 0, s_) + const
  void gainMatrix();  // one mode: k_ from cp_, s_
  /// y_i - g_i(prior_), storing tip i's prior Jacobian in prior_jacobians_[i].
  Eigen::Vector3d tipInnovation(const Eigen::VectorXd& y, int i);
  /// Innovations, their covariances and the prior Jacobians of the tips in use; rows_.
  void priorInnovations(const Eigen::VectorXd& y, const std::vector<bool>& use);
  /// c_ from the prior Jacobians of rows_, then innovationProducts().
  void priorProducts();
  /// innovation_covariance_ of rows_ at the prior (with one mode from the update's full s_).
  void priorCovariances();
  void gate();  // drops the outliers from rows_ (setOutlierGate)
  void posteriorCovariance();  // p_ -= (C P)^T S^-1 C P: modes from l_, cp_; one mode Joseph
  /// Gain, (iterated) correction of x_ and update of p_ from the prior in x_, p_, prior_
  /// and the products of rows_ (c_, cp_, s_), nu_ holding the stacked prior innovations.
  double correct(const Eigen::VectorXd& y);  // IMM: the prior innovation's log-likelihood
  /// IMM: every mode's update with rows_, the modes' probabilities, then x_, p_ as the mixture.
  void updateModes(const Eigen::VectorXd& y);
  /// IMM: mixed initial conditions of every mode (Markov chain over `periods` nominal periods).
  void mixModes(double periods);
  /// IMM: x_, p_ = mean and covariance of the modes weighted by mode_probability_.
  void combineModes();
  /// P += diag((actuation_noise dt u)^2).
  void addActuationNoise(const Eigen::VectorXd& u, double dt, Eigen::MatrixXd* p) const;
  /// Mean and covariance (spread of the means included) of mode_x_, mode_p_ under weights.
  void momentMatch(const Eigen::Ref<const Eigen::VectorXd>& weights, Eigen::VectorXd* x,
                   Eigen::MatrixXd* p);
  void resetModes();  // every mode = x_, p_, the chain's stationary probabilities

  const Kinematics* kinematics_;
  double process_noise_;
  double actuation_noise_ = 0.0;  // [-], setActuationNoise()
  double measurement_noise_;
  double state_bound_;
  int iterations_ = 1;
  double iteration_tolerance_ = 0.0;
  Eigen::Vector3d sensor_offset_ = Eigen::Vector3d::Zero();
  bool sensor_at_tip_ = true;
  std::vector<int> rows_;       // tips used in the current update
  std::vector<int> kept_rows_;  // gate(): rows_ without the dropped readings
  Eigen::VectorXd x_;
  Eigen::MatrixXd p_;
  Eigen::VectorXd innovation_;
  std::vector<Eigen::Matrix3d> innovation_covariance_;  // S_i per tip, of the last update
  std::vector<Eigen::Matrix3Xd> prior_jacobians_;      // C_i at the prior, per tip
  double gate_threshold_ = 0.0;                         // 0: no gate
  int reacquire_after_ = 1;
  double reacquire_covariance_ = 0.0;
  int settle_updates_ = 0;
  std::vector<long> segment_updates_;  // updates since each segment was added
  std::vector<int> gate_streak_;  // readings in a row that failed the gate, per tip
  std::vector<bool> gated_now_;   // per tip, in the last update
  std::vector<int> reacquired_now_;  // segments whose covariance the gate grew, this update
  std::uint64_t gated_ = 0;
  std::uint64_t reacquisitions_ = 0;
  ChainState prior_;
  ChainState posterior_;
  // IMM over the process noise (setProcessNoiseModes); one mode = the plain EKF.
  std::vector<double> mode_scales_{1.0};
  double mode_switch_ = 0.0;
  double nominal_switch_ = 0.0;  // leaving mode 0 (the nominal Q) per nominal period
  Eigen::VectorXd mode_probability_ = Eigen::VectorXd::Ones(1);
  std::vector<Eigen::VectorXd> mode_x_;
  std::vector<Eigen::MatrixXd> mode_p_;
  std::vector<Eigen::VectorXd> mixed_x_;
  std::vector<Eigen::MatrixXd> mixed_p_;
  // Workspace, reused between updates to avoid allocation in the common all-tips case.
  Eigen::MatrixXd c_;   // C of the tips in use
  Eigen::MatrixXd cp_;  // C P
  Eigen::MatrixXd s_;   // S = C P C^T + R (modes: its lower triangle)
  Eigen::MatrixXd k_;   // one mode: the gain
  Eigen::MatrixXd l_;   // modes: S = L L^T
  Eigen::MatrixXd w_;   // modes: L^-1 C P
  Eigen::VectorXd k_nu_;  // modes: K nu = P C^T S^-1 nu
  Eigen::VectorXd nu_;
  Eigen::VectorXd x_pred_;
  Eigen::VectorXd x_prev_;
  Eigen::MatrixXd spread_;  // momentMatch(): the modes' offsets from the mixture
  Eigen::VectorXd mixture_x_;   // updateModes(): the mixture's prior,
  Eigen::MatrixXd mixture_c_;   // its C and
  Eigen::VectorXd mixture_nu_;  // innovations, of rows_
};

}  // namespace continuum_navigation
