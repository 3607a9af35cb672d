#include "continuum_navigation/registration.hpp"

#include "continuum_navigation/segment_kinematics.hpp"
#include "continuum_navigation/validation.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace continuum_navigation {
namespace {

/// Standard deviation of the points across their principal line [m] (second principal axis).
double spreadAcrossLine(const Eigen::Matrix3Xd& points) {
  const Eigen::Matrix3Xd centred = points.colwise() - points.rowwise().mean();
  const Eigen::Matrix3d scatter = centred * centred.transpose() / points.cols();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  return std::sqrt(std::max(solver.eigenvalues()(1), 0.0));  // ascending: (1) is the middle
}

void checkPoints(const Eigen::Matrix3Xd& tracker_points, const Eigen::Matrix3Xd& base_points,
                 double min_spread) {
  if (tracker_points.cols() != base_points.cols()) {
    throw std::invalid_argument("registration: " + std::to_string(tracker_points.cols()) +
                                " tracker points but " + std::to_string(base_points.cols()) +
                                " base points");
  }
  if (tracker_points.cols() < 3) {
    throw std::invalid_argument("registration: " + std::to_string(tracker_points.cols()) +
                                " point pairs, at least 3 needed");
  }
  validation::requireFinite("registration tracker points", tracker_points);
  validation::requireFinite("registration base points", base_points);
  const double spread = spreadAcrossLine(base_points);
  if (!(spread >= min_spread)) {
    throw std::invalid_argument(
        "registration: the points lie on a line (spread across it " +
        validation::formatValue(spread * 1e3) + " mm, at least " +
        validation::formatValue(min_spread * 1e3) +
        " mm needed): add a configuration that bends the arm in another direction");
  }
}

}  // namespace

Registration registerPoints(const Eigen::Matrix3Xd& tracker_points,
                            const Eigen::Matrix3Xd& base_points, double min_spread) {
  checkPoints(tracker_points, base_points, min_spread);
  Registration result;
  result.base_from_tracker.matrix() = Eigen::umeyama(tracker_points, base_points, false);
  const Eigen::VectorXd residuals =
      (base_points - result.base_from_tracker * tracker_points).colwise().norm();
  result.rms_residual = std::sqrt(residuals.squaredNorm() / residuals.size());
  result.max_residual = residuals.maxCoeff();
  return result;
}

std::vector<Eigen::VectorXd> calibrationConfigurations(int num_segments, double deviation) {
  std::vector<Eigen::VectorXd> configurations{Eigen::VectorXd::Zero(3 * num_segments)};
  for (int bend = 0; bend < 3; ++bend) {
    // Bent towards tendon `bend`: that tendon shortest, the three summing to zero (s = L).
    Eigen::VectorXd q(3 * num_segments);
    for (int i = 0; i < num_segments; ++i) {
      for (int j = 0; j < 3; ++j) {
        q[3 * i + j] = -deviation * std::cos(segment::tendonAngle(j) - segment::tendonAngle(bend));
      }
    }
    configurations.push_back(q);
  }
  return configurations;
}

Eigen::Matrix3Xd configurationTips(const Kinematics& kinematics,
                                   const std::vector<Eigen::VectorXd>& configurations) {
  const int n = kinematics.numSegments();
  Eigen::Matrix3Xd tips(3, n * static_cast<int>(configurations.size()));
  for (std::size_t c = 0; c < configurations.size(); ++c) {
    const Eigen::VectorXd p = kinematics.evaluate(configurations[c]).tipPositions();
    for (int i = 0; i < n; ++i) tips.col(n * c + i) = p.segment<3>(3 * i);
  }
  return tips;
}

}  // namespace continuum_navigation
