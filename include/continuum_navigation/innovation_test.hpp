/**
 * @file innovation_test.hpp
 * @brief A scale-free test of whether the EKF's estimate of the active tips has converged: the
 *        windowed mean of each tip's prior innovation against the spread the filter itself
 *        predicts for it (a chi-square test), so that its threshold is a probability, not a
 *        length tied to the arm's size, N, Q or R (docs/estimation.md, "Activation").
 */
#pragma once

#include <Eigen/Core>

#include <vector>

namespace continuum_navigation {

/**
 * @brief The chi-square quantile with 3 degrees of freedom: x with P(X <= x) = probability,
 *        X ~ chi^2(3). @param probability in (0, 1).
 * @throws std::invalid_argument outside (0, 1).
 */
double chiSquare3Quantile(double probability);

/**
 * @brief Innovation bias test per tip.
 *
 * For a consistent filter the prior innovations nu_k of a tip are zero-mean with covariance S_k
 * (Ekf::priorInnovationCovariance); over the last W readings their mean nu_bar then has
 * covariance S_bar / W (S_bar the mean of the S_k, successive innovations taken as
 * independent), and T = W nu_bar^T S_bar^-1 nu_bar is chi^2(3). A remaining estimation error
 * biases the innovations and raises T; the tip passes while T is below the chi-square quantile
 * at the given confidence.
 */
class InnovationTest {
 public:
  /**
   * @param window W, readings per tip [-], >= 1.
   * @param confidence of the chi-square quantile, in (0, 1) (e.g. 0.99).
   */
  InnovationTest(int window, double confidence);

  /// Forgets every reading; tracks num_tips tips.
  void reset(int num_tips);
  /// Adds one reading of tip i: innovation nu [m] and its covariance s [m^2].
  void add(int tip, const Eigen::Vector3d& nu, const Eigen::Matrix3d& s);
  /// Whether tip i has W readings and T below the threshold.
  bool passes(int tip) const;
  /// T of tip i over its last readings (NaN before W readings).
  double statistic(int tip) const;
  double threshold() const { return threshold_; }
  int window() const { return window_; }

 private:
  struct Window {
    std::vector<Eigen::Vector3d> nu;
    std::vector<Eigen::Matrix3d> s;
    int next = 0;
  };
  int window_;
  double threshold_;
  std::vector<Window> tips_;
};

}  // namespace continuum_navigation
