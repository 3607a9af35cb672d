#include "continuum_navigation/innovation_test.hpp"

#include "continuum_navigation/validation.hpp"

#include <Eigen/Cholesky>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace continuum_navigation {

namespace {
/// P(X <= x) for X ~ chi^2(3): erf(sqrt(x / 2)) - sqrt(2 x / pi) exp(-x / 2).
double chiSquare3Cdf(double x) {
  if (x <= 0.0) return 0.0;
  return std::erf(std::sqrt(0.5 * x)) - std::sqrt(2.0 * x / M_PI) * std::exp(-0.5 * x);
}
}  // namespace

double chiSquare3Quantile(double probability) {
  if (!(probability > 0.0 && probability < 1.0)) {
    throw std::invalid_argument("chi-square probability " +
                                validation::formatValue(probability) +
                                " is out of range: expected (0, 1)");
  }
  // The CDF is increasing: bisection to machine precision.
  double lo = 0.0, hi = 1.0;
  while (chiSquare3Cdf(hi) < probability) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chiSquare3Cdf(mid) < probability ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

InnovationTest::InnovationTest(int window, double confidence)
    : window_(window), threshold_(chiSquare3Quantile(confidence)) {
  validation::requireIntInRange("innovation test window", window, 1, 100000);
}

void InnovationTest::reset(int num_tips) { tips_.assign(num_tips, Window{}); }

void InnovationTest::add(int tip, const Eigen::Vector3d& nu, const Eigen::Matrix3d& s) {
  if (tip >= static_cast<int>(tips_.size())) tips_.resize(tip + 1);
  Window& w = tips_.at(tip);
  if (static_cast<int>(w.nu.size()) < window_) {
    w.nu.push_back(nu);
    w.s.push_back(s);
  } else {
    w.nu[w.next] = nu;
    w.s[w.next] = s;
  }
  w.next = (w.next + 1) % window_;
}

double InnovationTest::statistic(int tip) const {
  if (tip < 0 || tip >= static_cast<int>(tips_.size())) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const Window& w = tips_[tip];
  if (static_cast<int>(w.nu.size()) < window_) return std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (int k = 0; k < window_; ++k) {
    mean += w.nu[k];
    s += w.s[k];
  }
  mean /= window_;
  s /= window_;
  // W nu_bar^T S_bar^-1 nu_bar, S_bar symmetric positive definite (it contains R > 0).
  return window_ * mean.dot(s.ldlt().solve(mean));
}

bool InnovationTest::passes(int tip) const {
  const double t = statistic(tip);
  return std::isfinite(t) && t < threshold_;
}

}  // namespace continuum_navigation
