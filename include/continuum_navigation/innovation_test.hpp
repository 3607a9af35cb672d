/**
 * @file innovation_test.hpp
 * @brief A scale-free test of whether the EKF's estimate of the active tips has converged: the
 *        windowed mean and the windowed spread of each tip's prior innovation against what the
 *        filter itself predicts for them (chi-square tests), so that the thresholds are
 *        probabilities, not lengths tied to the arm's size, N, Q or R (docs/estimation.md,
 *        "Activation criteria").
 */
#pragma once

#include <Eigen/Core>

#include <vector>

namespace continuum_navigation {

/**
 * @brief Innovation consistency test per tip: no bias, and no more spread than predicted.
 *
 * For a consistent filter the prior innovations nu_k of a tip are zero-mean with covariance S_k
 * (Ekf::priorInnovationCovariance), successive ones independent. Over the last W readings:
 * - bias: their mean nu_bar has covariance S_bar / W (S_bar the mean of the S_k), so
 *   T = W nu_bar^T S_bar^-1 nu_bar is chi^2(3). A remaining estimation error biases the
 *   innovations and raises T.
 * - spread: the normalised innovations squared sum to chi^2(3 W), their mean
 *   U = (1/W) sum nu_k^T S_k^-1 nu_k has expectation 3. Readings noisier than R says, or an
 *   error the filter believes smaller than it is, raise U.
 * The tip passes while T and W U are below their chi-square quantiles at the given confidence.
 */
class InnovationTest {
 public:
  /**
   * @param window W, readings per tip [-], >= 1.
   * @param confidence of the chi-square quantile, in (0, 1) (e.g. 0.99).
   */
  InnovationTest(int window, double confidence);

  /// New thresholds at another confidence, in (0, 1); the readings are kept.
  void setConfidence(double confidence);

  /// Forgets every reading; tracks num_tips tips.
  void reset(int num_tips);
  /// Adds one reading of tip i: innovation nu [m] and its covariance s [m^2].
  void add(int tip, const Eigen::Vector3d& nu, const Eigen::Matrix3d& s);
  /// Whether tip i has W readings, T below threshold() and U below spreadThreshold().
  bool passes(int tip) const;
  /// T of tip i over its last readings (NaN before W readings).
  double statistic(int tip) const;
  /// U of tip i over its last readings (NaN before W readings).
  double spread(int tip) const;
  double threshold() const { return threshold_; }
  /// chi^2(3 W) quantile / W.
  double spreadThreshold() const { return spread_threshold_; }
  int window() const { return window_; }

 private:
  struct Window {
    std::vector<Eigen::Vector3d> nu;
    std::vector<Eigen::Matrix3d> s;
    std::vector<double> nis;  // nu^T S^-1 nu of each reading
    int next = 0;
  };
  int window_;
  double threshold_;
  double spread_threshold_;
  std::vector<Window> tips_;
};

}  // namespace continuum_navigation
