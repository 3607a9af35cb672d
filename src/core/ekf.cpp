#include "continuum_navigation/ekf.hpp"

#include "continuum_navigation/validation.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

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
  setNoise(process_noise, measurement_noise);
  const double L = kinematics.parameters().segment_length;
  requireInRange("ekf state bound", state_bound, 1e-12, L * (1.0 - 1e-9));
}

void Ekf::setNoise(double process_noise, double measurement_noise) {
  validation::requireInRange("estimator.process_noise", process_noise, 0.0, 1.0);
  validation::requireInRange("estimator.measurement_noise", measurement_noise, 1e-18, 1.0);
  process_noise_ = process_noise;
  measurement_noise_ = measurement_noise;
}

void Ekf::setActuationNoise(double actuation_noise) {
  validation::requireInRange("estimator.actuation_noise", actuation_noise, 0.0, 10.0);
  actuation_noise_ = actuation_noise;
}

void Ekf::setSensorOffset(const Eigen::Vector3d& offset) {
  validation::requireFinite("estimator sensor offset", offset);
  sensor_offset_ = offset;
  sensor_at_tip_ = offset.isZero(0.0);
}

void Ekf::measurementAndJacobian(const ChainState& chain, int i, Eigen::Vector3d* position,
                                 Eigen::Matrix3Xd* jacobian) const {
  if (sensor_at_tip_) {
    chain.positionAndJacobian(tipOf(i), position, jacobian);
  } else {
    chain.attachedPositionAndJacobian(i, sensor_offset_, position, jacobian);
  }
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
  innovation_covariance_.assign(x_.size() / 3, Eigen::Matrix3d::Zero());
  segment_updates_.assign(x_.size() / 3, 0);
  resetModes();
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
  if (numModes() > 1) {
    for (std::size_t j = 0; j < mode_x_.size(); ++j) {  // each mode gains the same new block
      Eigen::VectorXd xj(n3 + 3);
      xj << mode_x_[j], x_.tail<3>();
      Eigen::MatrixXd pj = Eigen::MatrixXd::Zero(n3 + 3, n3 + 3);
      pj.topLeftCorner(n3, n3) = mode_p_[j];
      pj.bottomRightCorner<3, 3>() = p_.bottomRightCorner<3, 3>();
      mode_x_[j].swap(xj);
      mode_p_[j].swap(pj);
    }
  }
  innovation_.setZero(x_.size());
  innovation_covariance_.assign(x_.size() / 3, Eigen::Matrix3d::Zero());
  segment_updates_.push_back(0);
  posterior_.update(x_);
}

void Ekf::addActuationNoise(const Eigen::VectorXd& u, double dt, Eigen::MatrixXd* p) const {
  // Every mode alike: the error of the motion does not depend on how fast the arm walks.
  if (actuation_noise_ > 0.0) {
    p->diagonal().array() += (actuation_noise_ * dt * u.array()).square();
  }
}

void Ekf::predict(const Eigen::VectorXd& u, double dt, double noise_scale) {
  validation::requireSize("EKF input", u.size(), x_.size());
  if (numModes() == 1) {
    x_ += dt * u;                                           // f of Eq. 6
    p_.diagonal().array() += noise_scale * process_noise_;  // A P A^T + Q with A = I (Eq. 9)
    addActuationNoise(u, dt, &p_);
    clampState();
    return;
  }
  mixModes(noise_scale);
  for (int j = 0; j < numModes(); ++j) {
    mode_x_[j] = (mixed_x_[j] + dt * u).cwiseMax(-state_bound_).cwiseMin(state_bound_);
    mode_p_[j] = mixed_p_[j];
    mode_p_[j].diagonal().array() += noise_scale * mode_scales_[j] * process_noise_;
    addActuationNoise(u, dt, &mode_p_[j]);
  }
  combineModes();  // the mixture's prior: the gate and the innovations are judged on it
}

void Ekf::setProcessNoiseModes(const std::vector<double>& scales, double switch_probability,
                               double nominal_switch) {
  validation::requireIntInRange("estimator.process_noise_modes", static_cast<int>(scales.size()),
                                1, 8);
  for (const double scale : scales) {
    validation::requireInRange("EKF process noise mode scale", scale, 1e-12, 1e6);
  }
  if (scales.size() > 1) {
    validation::requireInRange("estimator.process_noise_mode_switch", switch_probability, 1e-9,
                               0.5);
    if (nominal_switch != 0.0) {
      validation::requireInRange("estimator.process_noise_mode_nominal_switch", nominal_switch,
                                 1e-9, 0.5);
    }
  }
  mode_scales_ = scales;
  mode_switch_ = switch_probability;
  nominal_switch_ = nominal_switch != 0.0 ? nominal_switch : switch_probability;
  resetModes();
}

void Ekf::resetModes() {
  const int modes = numModes();
  mode_probability_ = Eigen::VectorXd::Constant(modes, 1.0 / modes);
  if (modes > 1 && nominal_switch_ != mode_switch_) {
    // Stationary: the flow out of the nominal mode, p_0 s_0, equals the flow back into it,
    // (1 - p_0) s / (M - 1); the other modes share the rest equally.
    const double total = mode_switch_ + (modes - 1) * nominal_switch_;
    mode_probability_.setConstant(nominal_switch_ / total);
    mode_probability_[0] = mode_switch_ / total;
  }
  mode_x_.assign(modes, x_);
  mode_p_.assign(modes, p_);
}

void Ekf::mixModes(double periods) {
  // Markov chain over the modes: stay with 1 - s, move to each other mode with s / (M - 1);
  // s is nominal_switch_ for the nominal mode 0.
  const int modes = numModes();
  const double leave = std::min(0.5, mode_switch_ * periods);
  const double leave_nominal = std::min(0.5, nominal_switch_ * periods);
  auto transition = [&](int from, int to) {
    const double away = from == 0 ? leave_nominal : leave;
    return from == to ? 1.0 - away : away / (modes - 1);
  };
  Eigen::VectorXd predicted = Eigen::VectorXd::Zero(modes);
  for (int j = 0; j < modes; ++j) {
    for (int i = 0; i < modes; ++i) predicted[j] += transition(i, j) * mode_probability_[i];
  }
  mixed_x_.resize(modes);
  mixed_p_.resize(modes);
  Eigen::VectorXd weights(modes);
  for (int j = 0; j < modes; ++j) {
    for (int i = 0; i < modes; ++i) {
      weights[i] = transition(i, j) * mode_probability_[i] / predicted[j];
    }
    momentMatch(weights, &mixed_x_[j], &mixed_p_[j]);
  }
  mode_probability_ = predicted;
}

void Ekf::combineModes() {
  momentMatch(mode_probability_, &x_, &p_);
  p_ = 0.5 * (p_ + p_.transpose());
  clampState();
}

void Ekf::momentMatch(const Eigen::VectorXd& weights, Eigen::VectorXd* x, Eigen::MatrixXd* p) {
  x->setZero(x_.size());
  for (int i = 0; i < numModes(); ++i) *x += weights[i] * mode_x_[i];
  p->setZero(x_.size(), x_.size());
  Eigen::VectorXd& d = spread_;
  for (int i = 0; i < numModes(); ++i) {
    d = mode_x_[i] - *x;
    *p += weights[i] * mode_p_[i];
    p->noalias() += (weights[i] * d).lazyProduct(d.transpose());  // rank one, no temporary
  }
}

namespace {
/// Small fixed sizes: coefficient-based (unrolled) products; Eigen would otherwise take its
/// blocked GEMM path for 9 x 9 operands, which dominates the step time. Beyond them (dynamic
/// sizes) GEMM is the faster one.
template <typename A, typename B>
auto product(const A& a, const B& b) {
  if constexpr (A::RowsAtCompileTime == Eigen::Dynamic || B::ColsAtCompileTime == Eigen::Dynamic) {
    return a * b;
  } else {
    return a.lazyProduct(b);
  }
}

/**
 * S = L D L^T of a symmetric positive definite M x M matrix S, M fixed (unit lower L, diagonal
 * D; no pivoting is needed for S = C P C^T + R with R > 0). The loops unroll; Eigen's LDLT
 * solves small fixed-size systems through its generic triangular-solve kernels, several times
 * slower here.
 */
template <int M>
class LdltFactor {
 public:
  explicit LdltFactor(const Eigen::Matrix<double, M, M>& s)
      : l_(Eigen::Matrix<double, M, M>::Identity()), d_(Eigen::Matrix<double, M, 1>::Zero()) {
    for (int j = 0; j < M; ++j) {
      double dj = s(j, j);
      for (int q = 0; q < j; ++q) dj -= l_(j, q) * l_(j, q) * d_[q];
      if (!(dj > 0.0)) {
        throw std::runtime_error("EKF innovation covariance is not positive definite");
      }
      d_[j] = dj;
      for (int i = j + 1; i < M; ++i) {
        double v = s(i, j);
        for (int q = 0; q < j; ++q) v -= l_(i, q) * l_(j, q) * d_[q];
        l_(i, j) = v / dj;
      }
    }
  }

  /// (S^-1 B)^T = B^T S^-1 by two triangular solves over all rows of B at once, on the columns
  /// of B^T (contiguous in memory).
  template <int N>
  Eigen::Matrix<double, N, M> solveTransposed(const Eigen::Matrix<double, M, N>& b) const {
    Eigen::Matrix<double, N, M> x = b.transpose();
    for (int i = 1; i < M; ++i) {  // L z = b
      for (int q = 0; q < i; ++q) x.col(i) -= l_(i, q) * x.col(q);
    }
    for (int i = 0; i < M; ++i) x.col(i) /= d_[i];  // D w = z
    for (int i = M - 2; i >= 0; --i) {              // L^T x = w
      for (int q = i + 1; q < M; ++q) x.col(i) -= l_(q, i) * x.col(q);
    }
    return x;
  }

  /// log N(nu; 0, S) + (M / 2) log(2 pi) = -(nu^T S^-1 nu + log det S) / 2, by L z = nu.
  double logLikelihood(const Eigen::Matrix<double, M, 1>& nu) const {
    Eigen::Matrix<double, M, 1> z = nu;
    for (int i = 1; i < M; ++i) {
      for (int q = 0; q < i; ++q) z[i] -= l_(i, q) * z[q];
    }
    return -0.5 * ((z.array().square() / d_.array()).sum() + d_.array().log().sum());
  }

 private:
  Eigen::Matrix<double, M, M> l_;
  Eigen::Matrix<double, M, 1> d_;
};

/**
 * C P and S = C P C^T + r I; with M = 3m rows and N = 3n states known at compile time for the
 * common sizes (no heap, unrolled), else Dynamic.
 */
template <int M, int N>
void computeInnovationProducts(const Eigen::MatrixXd& c, const Eigen::MatrixXd& p, double r,
                               Eigen::MatrixXd* cp, Eigen::MatrixXd* s) {
  const Eigen::Matrix<double, M, N> cf = c;
  const Eigen::Matrix<double, N, N> pf = p;
  const Eigen::Matrix<double, M, N> cpf = product(cf, pf);
  Eigen::Matrix<double, M, M> sf = product(cpf, cf.transpose());
  sf.diagonal().array() += r;
  *cp = cpf;
  *s = sf;
}

/**
 * Gain K = P C^T S^-1 by LDLT of S (K^T = S^-1 (C P)); with an innovation nu, returns its
 * log-likelihood under N(0, S), up to its constant, from the same factorisation (the IMM's
 * mode weights), else 0.
 */
template <int M, int N>
double kalmanGain(const Eigen::MatrixXd& cp, const Eigen::MatrixXd& s, const Eigen::VectorXd* nu,
                  Eigen::MatrixXd* k) {
  if constexpr (M == Eigen::Dynamic) {
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(s);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0.0).all()) {
      throw std::runtime_error("EKF innovation covariance is not positive definite");
    }
    *k = ldlt.solve(cp).transpose();
    if (nu == nullptr) return 0.0;
    return -0.5 * (nu->dot(ldlt.solve(*nu)) + ldlt.vectorD().array().log().sum());
  } else {
    const Eigen::Matrix<double, M, M> sf = s;
    const Eigen::Matrix<double, M, N> cpf = cp;
    const LdltFactor<M> ldlt(sf);
    *k = ldlt.solveTransposed(cpf);
    return nu != nullptr ? ldlt.logLikelihood(*nu) : 0.0;
  }
}

/**
 * Joseph form P <- (I - K C) P (I - K C)^T + r K K^T, symmetrised, from C P of the gain: with
 * A P = P - K (C P) it is A P + (r K - A P C^T) K^T, three products instead of four.
 */
template <int M, int N>
void josephUpdate(const Eigen::MatrixXd& k, const Eigen::MatrixXd& c, const Eigen::MatrixXd& cp,
                  double r, Eigen::MatrixXd* p) {
  const Eigen::Matrix<double, N, M> kf = k;
  const Eigen::Matrix<double, M, N> cf = c;
  const Eigen::Matrix<double, M, N> cpf = cp;
  Eigen::Matrix<double, N, N> ap = *p;
  ap.noalias() -= product(kf, cpf);
  Eigen::Matrix<double, N, M> correction = r * kf;
  correction.noalias() -= product(ap, cf.transpose());
  Eigen::Matrix<double, N, N> pn = ap;
  pn.noalias() += product(correction, kf.transpose());
  *p = 0.5 * (pn + pn.transpose());
}

template <int V>
using Size = std::integral_constant<int, V>;

/**
 * f(Size<M>{}, Size<N>{}) with M x N, the size of C, known at compile time in the common case
 * of a short arm (every tip of n <= 3 active segments in use: M = N = 3n), else Dynamic.
 */
template <typename F>
decltype(auto) withSizes(Eigen::Index m, Eigen::Index n, F&& f) {
  if (m == n) {
    switch (m) {
      case 3: return f(Size<3>{}, Size<3>{});
      case 6: return f(Size<6>{}, Size<6>{});
      case 9: return f(Size<9>{}, Size<9>{});
      default: break;
    }
  }
  return f(Size<Eigen::Dynamic>{}, Size<Eigen::Dynamic>{});
}
}  // namespace

void Ekf::innovationProducts() {
  withSizes(c_.rows(), c_.cols(), [this](auto m, auto n) {
    computeInnovationProducts<decltype(m)::value, decltype(n)::value>(c_, p_, measurement_noise_,
                                                                      &cp_, &s_);
  });
}

double Ekf::gain(bool log_likelihood) {
  const Eigen::VectorXd* nu = log_likelihood ? &nu_ : nullptr;
  return withSizes(c_.rows(), c_.cols(), [&](auto m, auto n) {
    return kalmanGain<decltype(m)::value, decltype(n)::value>(cp_, s_, nu, &k_);
  });
}

void Ekf::joseph() {
  withSizes(c_.rows(), c_.cols(), [this](auto m, auto n) {
    josephUpdate<decltype(m)::value, decltype(n)::value>(k_, c_, cp_, measurement_noise_, &p_);
  });
}

void Ekf::priorProducts() {
  const int m = static_cast<int>(rows_.size());
  c_.resize(3 * m, 3 * numSegments());
  for (int r = 0; r < m; ++r) c_.middleRows<3>(3 * r) = prior_jacobians_[rows_[r]];
  innovationProducts();
}

int Ekf::update(const Eigen::VectorXd& y, const std::vector<bool>& use) {
  const int n = numSegments();
  validation::requireSize("EKF measurement", y.size(), 3 * n);
  if (static_cast<int>(use.size()) != n) {
    throw std::invalid_argument("EKF measurement mask has " + std::to_string(use.size()) +
                                " flags, expected " + std::to_string(n));
  }
  prior_.update(x_);
  priorInnovations(y, use);
  gate();
  for (long& age : segment_updates_) ++age;
  const int m = static_cast<int>(rows_.size());
  if (m == 0) {
    posterior_.update(x_);
    return 0;
  }
  if (numModes() > 1) {
    updateModes(y);
  } else {
    nu_.resize(3 * m);
    for (int r = 0; r < m; ++r) nu_.segment<3>(3 * r) = innovation_.segment<3>(3 * rows_[r]);
    correct(y);
  }
  posterior_.update(x_);
  return m;
}

double Ekf::correct(const Eigen::VectorXd& y) {
  const int m = static_cast<int>(rows_.size());
  Eigen::Vector3d tip;
  Eigen::Matrix3Xd jac;

  // Iteration 0 is the EKF of Eq. 8: C of Eq. 10 at the predicted state, whose C P and S the
  // innovations computed already (unless the gate changed the rows or P). Further iterations
  // (iterated EKF, Gauss-Newton on the same prior) re-linearise g at the latest iterate x_i:
  // x_{i+1} = x_pred + K_i (y - g(x_i) - C_i (x_pred - x_i)).
  x_pred_ = x_;
  double prior_log_likelihood = 0.0;
  for (int it = 0; it < iterations_; ++it) {
    if (it > 0) {
      for (int r = 0; r < m; ++r) {
        const int i = rows_[r];
        measurementAndJacobian(posterior_, i, &tip, &jac);
        nu_.segment<3>(3 * r) = y.segment<3>(3 * i) - tip;
        c_.middleRows<3>(3 * r) = jac;
      }
      nu_.noalias() -= c_ * (x_pred_ - x_);
      innovationProducts();
    }
    const double log_likelihood = gain(it == 0 && numModes() > 1);
    if (it == 0) prior_log_likelihood = log_likelihood;
    x_prev_ = x_;
    x_ = x_pred_;
    x_.noalias() += k_ * nu_;
    clampState();
    if (it + 1 == iterations_) break;
    // A small step leaves a linearisation error of second order in it: stop iterating.
    if ((x_ - x_prev_).cwiseAbs().maxCoeff() < iteration_tolerance_) break;
    posterior_.update(x_);
  }
  joseph();
  return prior_log_likelihood;
}

void Ekf::updateModes(const Eigen::VectorXd& y) {
  // Each mode's own update with the tips the gate kept (judged on the mixture's prior), and the
  // log-likelihood of its prior innovations (the constant cancels between the modes).
  const int m = static_cast<int>(rows_.size());
  Eigen::VectorXd log_likelihood(numModes());
  for (int j = 0; j < numModes(); ++j) {
    x_ = mode_x_[j];
    p_ = mode_p_[j];
    for (const int i : reacquired_now_) {
      p_.block<3, 3>(3 * i, 3 * i).diagonal().array() += reacquire_covariance_;
    }
    // Each mode linearised at its own prior: at the mixture's instead (nu - C (x_j - x)) the
    // step is a fifth faster, but right after an activation it moves the estimate of long arms.
    prior_.update(x_);
    nu_.resize(3 * m);
    for (int r = 0; r < m; ++r) nu_.segment<3>(3 * r) = tipInnovation(y, rows_[r]);
    priorProducts();
    log_likelihood[j] = correct(y);
    mode_x_[j] = x_;
    mode_p_[j] = p_;
  }
  // Bayes' rule on the predicted mode probabilities, relative to the likeliest mode so that a
  // reading far from every mode does not underflow them all.
  const Eigen::VectorXd likelihood =
      (log_likelihood.array() - log_likelihood.maxCoeff()).exp().matrix();
  const Eigen::VectorXd weights = mode_probability_.cwiseProduct(likelihood);
  if (weights.sum() > 0.0 && std::isfinite(weights.sum())) {
    mode_probability_ = weights / weights.sum();
  }
  combineModes();
}

Eigen::Vector3d Ekf::tipInnovation(const Eigen::VectorXd& y, int i) {
  Eigen::Vector3d tip;
  measurementAndJacobian(prior_, i, &tip, &prior_jacobians_[i]);
  return y.segment<3>(3 * i) - tip;
}

void Ekf::priorInnovations(const Eigen::VectorXd& y, const std::vector<bool>& use) {
  const int n = numSegments();
  innovation_.setZero(3 * n);
  innovation_covariance_.assign(n, Eigen::Matrix3d::Zero());
  prior_jacobians_.resize(n);
  gated_now_.assign(n, false);
  rows_.clear();
  for (int i = 0; i < n; ++i) {
    if (!use[i]) continue;
    innovation_.segment<3>(3 * i) = tipInnovation(y, i);
    rows_.push_back(i);
  }
  priorCovariances();
}

void Ekf::priorCovariances() {
  if (numModes() == 1) {
    // S of all the tips in use, for the update; its diagonal blocks are each tip's S_i.
    priorProducts();
    for (std::size_t r = 0; r < rows_.size(); ++r) {
      innovation_covariance_[rows_[r]] = s_.block<3, 3>(3 * r, 3 * r);
    }
    return;
  }
  // The modes update with S of their own: the mixture's prior needs only each tip's block.
  for (const int i : rows_) {
    const Eigen::Matrix3Xd& c = prior_jacobians_[i];
    const Eigen::Matrix3Xd cp = c.lazyProduct(p_);
    Eigen::Matrix3d s = cp.lazyProduct(c.transpose());
    s.diagonal().array() += measurement_noise_;
    innovation_covariance_[i] = s;
  }
}

void Ekf::gate() {
  reacquired_now_.clear();
  if (!(gate_threshold_ > 0.0)) return;
  const int n = numSegments();
  gate_streak_.resize(n, 0);
  std::vector<int>& kept = kept_rows_;
  kept.clear();
  bool reacquired = false;
  for (const int i : rows_) {
    const Eigen::Vector3d nu = innovation_.segment<3>(3 * i);
    // A segment is not consistent with its covariance before it has settled: its first
    // settle_updates updates after it was added are not gated.
    const bool settled = segment_updates_[i] >= settle_updates_;
    const double nis = settled ? nu.dot(innovation_covariance_[i].ldlt().solve(nu)) : 0.0;
    if (nis <= gate_threshold_) {
      gate_streak_[i] = 0;
    } else if (++gate_streak_[i] <= reacquire_after_) {
      ++gated_;  // an outlier: this reading does not touch the state or P
      gated_now_[i] = true;
      continue;
    } else {
      // As many readings in a row that disagree are the arm, not outliers: the estimate of the
      // segment ending at this tip is lost (the tips before it still agree, or re-acquire
      // themselves). Its covariance grows by P0, and the reading is used.
      p_.block<3, 3>(3 * i, 3 * i).diagonal().array() += reacquire_covariance_;
      reacquired_now_.push_back(i);
      gate_streak_[i] = 0;
      ++reacquisitions_;
      reacquired = true;
    }
    kept.push_back(i);
  }
  const bool dropped = kept.size() != rows_.size();
  rows_.swap(kept);
  if (reacquired) {
    priorCovariances();  // P has grown
  } else if (dropped && numModes() == 1) {
    priorProducts();  // the update's S without the dropped tips
  }
}


bool Ekf::gatedInLastUpdate(int i) const {
  return i >= 0 && i < static_cast<int>(gated_now_.size()) && gated_now_[i];
}

void Ekf::setOutlierGate(double threshold, int reacquire_after, double reacquire_covariance,
                         int settle_updates) {
  validation::requireInRange("EKF gate threshold", threshold, 0.0, 1e12);
  validation::requireIntInRange("EKF gate settle updates", settle_updates, 0, 100000);
  settle_updates_ = settle_updates;
  validation::requireIntInRange("estimator.outlier_reacquire_readings", reacquire_after, 1, 100000);
  validation::requireInRange("EKF re-acquisition covariance", reacquire_covariance, 0.0, 1.0);
  gate_threshold_ = threshold;
  reacquire_after_ = reacquire_after;
  reacquire_covariance_ = reacquire_covariance;
}

const Eigen::Matrix3d& Ekf::priorInnovationCovariance(int i) const {
  if (i < 0 || i >= numSegments()) {
    throw std::invalid_argument("tip index " + std::to_string(i) +
                                " is out of range: expected [0, " +
                                std::to_string(numSegments() - 1) + "]");
  }
  return innovation_covariance_[i];
}

void Ekf::setUpdateIterations(int iterations, double tolerance) {
  validation::requireIntInRange("estimator.update_iterations", iterations, 1, 100);
  validation::requireInRange("estimator.iteration_tolerance", tolerance, 0.0, 1.0);
  iterations_ = iterations;
  iteration_tolerance_ = tolerance;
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
