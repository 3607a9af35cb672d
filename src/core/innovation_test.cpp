#include "continuum_navigation/innovation_test.hpp"

#include "continuum_navigation/chi_square.hpp"
#include "continuum_navigation/validation.hpp"

#include <Eigen/Cholesky>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace continuum_navigation {

InnovationTest::InnovationTest(int window, double confidence)
    : window_(window), threshold_(chiSquareQuantile(3.0, confidence)), spread_threshold_(0.0) {
  validation::requireIntInRange("innovation test window", window, 1, 100000);
  spread_threshold_ = chiSquareQuantile(3.0 * window, confidence) / window;
}

void InnovationTest::setConfidence(double confidence) {
  threshold_ = chiSquareQuantile(3.0, confidence);
  spread_threshold_ = chiSquareQuantile(3.0 * window_, confidence) / window_;
}

void InnovationTest::reset(int num_tips) { tips_.assign(num_tips, Window{}); }

void InnovationTest::add(int tip, const Eigen::Vector3d& nu, const Eigen::Matrix3d& s) {
  if (tip >= static_cast<int>(tips_.size())) tips_.resize(tip + 1);
  Window& w = tips_.at(tip);
  const double nis = nu.dot(s.ldlt().solve(nu));
  if (static_cast<int>(w.nu.size()) < window_) {
    w.nu.push_back(nu);
    w.s.push_back(s);
    w.nis.push_back(nis);
  } else {
    w.nu[w.next] = nu;
    w.s[w.next] = s;
    w.nis[w.next] = nis;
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

double InnovationTest::spread(int tip) const {
  if (tip < 0 || tip >= static_cast<int>(tips_.size())) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const Window& w = tips_[tip];
  if (static_cast<int>(w.nis.size()) < window_) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0.0;
  for (double v : w.nis) sum += v;
  return sum / window_;
}

bool InnovationTest::passes(int tip) const {
  const double t = statistic(tip);
  const double u = spread(tip);
  return std::isfinite(t) && t < threshold_ && std::isfinite(u) && u < spread_threshold_;
}

}  // namespace continuum_navigation
