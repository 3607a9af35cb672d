#include "continuum_navigation/ekf.hpp"

#include "continuum_navigation/validation.hpp"

#include <Eigen/Cholesky>

#include <stdexcept>
#include <string>

namespace continuum_navigation {

Ekf::Ekf(const Kinematics& kinematics, double process_noise, double measurement_noise,
         double state_bound)
    : kinematics_(&kinematics),
      process_noise_(process_noise),
      measurement_noise_(measurement_noise),
      state_bound_(state_bound),
      prior_(kinematics),
      posterior_(kinematics) {
  using namespace validation;
  requireInRange("estimator.process_noise", process_noise, 0.0, 1.0);
  requireInRange("estimator.measurement_noise", measurement_noise, 1e-18, 1.0);
  const double L = kinematics.parameters().segment_length;
  requireInRange("ekf state bound", state_bound, 1e-12, L * (1.0 - 1e-9));
}

void Ekf::reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& p0) {
  const int max_size = kinematics_->stateSize();
  if (x0.size() == 0 || x0.size() % 3 != 0 || x0.size() > max_size) {
    throw std::invalid_argument(
        "EKF initial state has " + std::to_string(x0.size()) +
        " entries, expected 3 n with 1 <= n <= " + std::to_string(kinematics_->numSegments()));
  }
  validation::requireFinite("EKF initial state", x0);
  if (p0.rows() != x0.size() || p0.cols() != x0.size()) {
    throw std::invalid_argument("EKF initial covariance is " + std::to_string(p0.rows()) + " x " +
                                std::to_string(p0.cols()) + ", expected " +
                                std::to_string(x0.size()) + " x " + std::to_string(x0.size()));
  }
  validation::requireFinite("EKF initial covariance", p0.reshaped());
  x_ = x0;
  p_ = 0.5 * (p0 + p0.transpose());
  clampState();
  innovation_.setZero(x_.size());
  posterior_.update(x_);
}

void Ekf::addSegment(const Eigen::Vector3d& q_new, const Eigen::Matrix3d& p_new) {
  const Eigen::Index n3 = x_.size();
  if (n3 + 3 > kinematics_->stateSize()) {
    throw std::invalid_argument("EKF already estimates all " +
                                std::to_string(kinematics_->numSegments()) + " segments");
  }
  validation::requireFinite("new segment state", q_new);
  Eigen::VectorXd x(n3 + 3);
  x << x_, q_new;
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(n3 + 3, n3 + 3);
  p.topLeftCorner(n3, n3) = p_;  // the converged block is kept
  p.bottomRightCorner<3, 3>() = 0.5 * (p_new + p_new.transpose());
  x_.swap(x);
  p_.swap(p);
  clampState();
  innovation_.setZero(x_.size());
  posterior_.update(x_);
}

void Ekf::predict(const Eigen::VectorXd& u, double dt) {
  validation::requireSize("EKF input", u.size(), x_.size());
  x_ += dt * u;                             // f of Eq. 6
  p_.diagonal().array() += process_noise_;  // A P A^T + Q with A = I (Eq. 9)
  clampState();
}

int Ekf::update(const Eigen::VectorXd& y, const std::vector<bool>& use) {
  const int n = numSegments();
  validation::requireSize("EKF measurement", y.size(), 3 * n);
  if (static_cast<int>(use.size()) != n) {
    throw std::invalid_argument("EKF measurement mask has " + std::to_string(use.size()) +
                                " flags, expected " + std::to_string(n));
  }
  prior_.update(x_);
  innovation_.setZero(3 * n);
  int m = 0;
  for (int i = 0; i < n; ++i) m += use[i] ? 1 : 0;
  if (m == 0) {
    posterior_.update(x_);
    return 0;
  }

  // C of Eq. 10 at the predicted state; rows of the tips in use only.
  c_ = prior_.tipJacobian();
  const Eigen::VectorXd y_prior = prior_.tipPositions();
  Eigen::VectorXd nu(3 * m);
  if (m == n) {
    innovation_ = y - y_prior;
    nu = innovation_;
  } else {
    Eigen::MatrixXd c_used(3 * m, 3 * n);
    for (int i = 0, r = 0; i < n; ++i) {
      if (!use[i]) continue;
      innovation_.segment<3>(3 * i) = y.segment<3>(3 * i) - y_prior.segment<3>(3 * i);
      nu.segment<3>(3 * r) = innovation_.segment<3>(3 * i);
      c_used.middleRows<3>(3 * r) = c_.middleRows<3>(3 * i);
      ++r;
    }
    c_.swap(c_used);
  }

  // K = P C^T S^-1 with S = C P C^T + R, via LDLT of S: K^T = S^-1 (C P).
  const Eigen::MatrixXd cp = c_ * p_;
  s_.noalias() = cp * c_.transpose();
  s_.diagonal().array() += measurement_noise_;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(s_);
  if (ldlt.info() != Eigen::Success) {
    throw std::runtime_error("EKF innovation covariance is not positive definite");
  }
  k_ = ldlt.solve(cp).transpose();

  x_.noalias() += k_ * nu;
  // Joseph form: (I - K C) P (I - K C)^T + K R K^T, with R = r I.
  ikc_ = -k_ * c_;
  ikc_.diagonal().array() += 1.0;
  const Eigen::MatrixXd ikcp = ikc_ * p_;
  p_.noalias() = ikcp * ikc_.transpose();
  p_.noalias() += measurement_noise_ * (k_ * k_.transpose());
  p_ = 0.5 * (p_ + p_.transpose()).eval();
  clampState();
  posterior_.update(x_);
  return m;
}

Eigen::Matrix3d Ekf::tipCovariance(int i) const {
  if (i < 0 || i >= numSegments()) {
    throw std::invalid_argument("tip index " + std::to_string(i) +
                                " is out of range: expected [0, " +
                                std::to_string(numSegments() - 1) + "]");
  }
  const Eigen::Matrix3Xd j = posterior_.jacobian(tipOf(i));
  return j * p_ * j.transpose();
}

void Ekf::clampState() { x_ = x_.cwiseMax(-state_bound_).cwiseMin(state_bound_); }

}  // namespace continuum_navigation
