// Arms and random states for the estimator tests.
#pragma once

#include "continuum_navigation/manipulator_parameters.hpp"

#include <Eigen/Core>

#include <random>

namespace continuum_navigation {
namespace test {

/// Table I's arm with n segments.
inline ManipulatorParameters segments(int n) {
  ManipulatorParameters p;
  p.num_segments = n;
  return p;
}

/// size tendon deviations uniform in +-half_range [m].
inline Eigen::VectorXd uniformState(int size, double half_range, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> dist(-half_range, half_range);
  Eigen::VectorXd x(size);
  for (int i = 0; i < size; ++i) x[i] = dist(*rng);
  return x;
}

}  // namespace test
}  // namespace continuum_navigation
