#include "continuum_navigation/ekf.hpp"

#include "continuum_navigation/validation.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace continuum_navigation {

namespace {
/// The strictly upper triangle of a square matrix from its lower one.
template <typename Derived>
void mirrorLower(Eigen::MatrixBase<Derived>& a) {
  for (Eigen::Index j = 1; j < a.cols(); ++j) {
    for (Eigen::Index i = 0; i < j; ++i) a(i, j) = a(j, i);
  }
}

}  // namespace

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
  ModeVector predicted = ModeVector::Zero(modes);
  for (int j = 0; j < modes; ++j) {
    for (int i = 0; i < modes; ++i) predicted[j] += transition(i, j) * mode_probability_[i];
  }
  mixed_x_.resize(modes);
  mixed_p_.resize(modes);
  ModeVector weights(modes);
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
  clampState();
}

void Ekf::momentMatch(const Eigen::Ref<const Eigen::VectorXd>& weights, Eigen::VectorXd* x,
                      Eigen::MatrixXd* p) {
  const int modes = numModes();
  const Eigen::Index n = x_.size();
  x->setZero(n);
  for (int i = 0; i < modes; ++i) *x += weights[i] * mode_x_[i];
  spread_.resize(n, modes);  // column i: the mode's offset from the mean
  for (int i = 0; i < modes; ++i) spread_.col(i) = mode_x_[i] - *x;
  // One pass over the lower triangle of P, mirrored: sum_i w_i (P_i + d_i d_i^T).
  p->resize(n, n);
  double* out = p->data();
  for (Eigen::Index col = 0; col < n; ++col) {
    for (Eigen::Index row = col; row < n; ++row) out[col * n + row] = 0.0;
    for (int i = 0; i < modes; ++i) {
      const double* pi = mode_p_[i].data() + col * n;
      const double* d = spread_.data() + i * n;
      const double wd = weights[i] * d[col];
      const double w = weights[i];
      for (Eigen::Index row = col; row < n; ++row) {
        out[col * n + row] += w * pi[row] + wd * d[row];
      }
    }
  }
  mirrorLower(*p);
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
 * The Cholesky factor L (S = L L^T) of a symmetric positive definite M x M matrix S, M fixed,
 * from S's lower triangle, and the triangular solves the update needs. The loops unroll; Eigen
 * solves small fixed-size systems through its generic triangular-solve kernels, several times
 * slower here.
 */
template <int M>
class CholeskyFactor {
 public:
  explicit CholeskyFactor(const Eigen::Matrix<double, M, M>& s)
      : l_(Eigen::Matrix<double, M, M>::Zero()) {
    for (int j = 0; j < M; ++j) {
      double d = s(j, j);
      for (int q = 0; q < j; ++q) d -= l_(j, q) * l_(j, q);
      if (!(d > 0.0)) {
        throw std::runtime_error("EKF innovation covariance is not positive definite");
      }
      l_(j, j) = std::sqrt(d);
      inverse_diagonal_[j] = 1.0 / l_(j, j);
      for (int i = j + 1; i < M; ++i) {
        double v = s(i, j);
        for (int q = 0; q < j; ++q) v -= l_(i, q) * l_(j, q);
        l_(i, j) = v * inverse_diagonal_[j];
      }
    }
  }

  const Eigen::Matrix<double, M, M>& matrixL() const { return l_; }

  /// L^-1 v.
  Eigen::Matrix<double, M, 1> solveLower(const Eigen::Matrix<double, M, 1>& v) const {
    Eigen::Matrix<double, M, 1> z = v;
    for (int i = 0; i < M; ++i) {
      for (int q = 0; q < i; ++q) z[i] -= l_(i, q) * z[q];
      z[i] *= inverse_diagonal_[i];
    }
    return z;
  }

  /// L^-T z.
  Eigen::Matrix<double, M, 1> solveUpper(const Eigen::Matrix<double, M, 1>& z) const {
    Eigen::Matrix<double, M, 1> g = z;
    for (int i = M - 1; i >= 0; --i) {
      for (int q = i + 1; q < M; ++q) g[i] -= l_(q, i) * g[q];
      g[i] *= inverse_diagonal_[i];
    }
    return g;
  }

 private:
  Eigen::Matrix<double, M, M> l_;
  Eigen::Matrix<double, M, 1> inverse_diagonal_;
};

/// -(z^T z) / 2 - log det L = log N(nu; 0, S) + (M / 2) log(2 pi), with z = L^-1 nu.
template <typename Z, typename L>
double logLikelihood(const Z& z, const L& l) {
  return -0.5 * z.squaredNorm() - l.diagonal().array().log().sum();
}

/// Blocks (B, D <= B) of C P C^T from block row B of C P.
template <int M, int N, int B, int D = 0>
void blockTriangularRow(const Eigen::Matrix<double, M, N>& c, const Eigen::Matrix<double, M, N>& cp,
                        Eigen::Matrix<double, M, M>* s) {
  if constexpr (D <= B) {
    constexpr int K = 3 * (D + 1);
    s->template block<3, 3>(3 * B, 3 * D) = cp.template block<3, K>(3 * B, 0).lazyProduct(
        c.template block<3, K>(3 * D, 0).transpose());
    blockTriangularRow<M, N, B, D + 1>(c, cp, s);
  }
}

/**
 * Fixed sizes, every tip in use (block b of rows is tip b): C P and the lower triangle of
 * C P C^T, skipping the zero blocks of C (block row b has 3 (b + 1) nonzero columns).
 */
template <int M, int N, int B = 0>
void blockTriangularProducts(const Eigen::Matrix<double, M, N>& c,
                             const Eigen::Matrix<double, N, N>& p, Eigen::Matrix<double, M, N>* cp,
                             Eigen::Matrix<double, M, M>* s) {
  if constexpr (3 * B < M) {
    constexpr int K = 3 * (B + 1);
    cp->template middleRows<3>(3 * B) =
        c.template block<3, K>(3 * B, 0).lazyProduct(p.template topRows<K>());
    blockTriangularRow<M, N, B>(c, *cp, s);
    blockTriangularProducts<M, N, B + 1>(c, p, cp, s);
  }
}

/**
 * C P and the lower triangle of S = C P C^T + r I; with M = 3m rows and N = 3n states known at
 * compile time for the common sizes (no heap, unrolled), else Dynamic. Tip i moves with the
 * first i + 1 segments only: C is block lower triangular, and its zero blocks are skipped.
 */
template <int M, int N>
void computeInnovationProducts(const Eigen::MatrixXd& c, const std::vector<int>& rows,
                               const Eigen::MatrixXd& p, double r, Eigen::MatrixXd* cp,
                               Eigen::MatrixXd* s) {
  if constexpr (M == Eigen::Dynamic) {
    cp->resize(c.rows(), c.cols());
    for (std::size_t b = 0; b < rows.size(); ++b) {
      const Eigen::Index k = 3 * (rows[b] + 1);
      cp->middleRows<3>(3 * b).noalias() = c.block(3 * b, 0, 3, k) * p.topRows(k);
    }
    s->resize(c.rows(), c.rows());
    s->triangularView<Eigen::Lower>() = *cp * c.transpose();  // half the products of C P C^T
    s->diagonal().array() += r;
  } else {
    static_assert(M == N, "the fixed sizes have every tip in use");
    const Eigen::Matrix<double, M, N> cf = c;
    const Eigen::Matrix<double, N, N> pf = p;
    Eigen::Matrix<double, M, N> cpf;
    Eigen::Matrix<double, M, M> sf = Eigen::Matrix<double, M, M>::Zero();
    blockTriangularProducts(cf, pf, &cpf, &sf);
    sf.diagonal().array() += r;
    *cp = cpf;
    *s = sf;
  }
}

/**
 * The Cholesky factor L of S into l, and K nu = P C^T S^-1 nu = (C P)^T L^-T L^-1 nu into
 * k_nu; returns the log-likelihood of nu under N(0, S), up to its constant, from the same
 * factor (the IMM's mode weights).
 */
template <int M, int N>
double gainStep(const Eigen::MatrixXd& cp, const Eigen::MatrixXd& s, const Eigen::VectorXd& nu,
                Eigen::MatrixXd* l, Eigen::VectorXd* k_nu) {
  if constexpr (M == Eigen::Dynamic) {
    *l = s;
    const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(*l);  // in place, from the lower triangle
    if (llt.info() != Eigen::Success) {
      throw std::runtime_error("EKF innovation covariance is not positive definite");
    }
    const Eigen::VectorXd z = l->triangularView<Eigen::Lower>().solve(nu);
    k_nu->noalias() = cp.transpose() * l->transpose().triangularView<Eigen::Upper>().solve(z);
    return logLikelihood(z, *l);
  } else {
    const Eigen::Matrix<double, M, M> sf = s;
    const Eigen::Matrix<double, M, 1> nuf = nu;
    const CholeskyFactor<M> factor(sf);
    const Eigen::Matrix<double, M, 1> z = factor.solveLower(nuf);
    const Eigen::Matrix<double, M, N> cpf = cp;
    *k_nu = product(cpf.transpose(), factor.solveUpper(z));
    *l = factor.matrixL();
    return logLikelihood(z, factor.matrixL());
  }
}

/**
 * P <- P - (C P)^T S^-1 (C P) = P - W^T W with W = L^-1 C P: one symmetric rank-M update of the
 * lower triangle, mirrored, so P stays exactly symmetric.
 */
template <int M, int N>
void covarianceUpdate(const Eigen::MatrixXd& l, const Eigen::MatrixXd& cp, Eigen::MatrixXd* w,
                      Eigen::MatrixXd* p) {
  if constexpr (M == Eigen::Dynamic) {
    *w = cp;
    l.triangularView<Eigen::Lower>().solveInPlace(*w);
    p->selfadjointView<Eigen::Lower>().rankUpdate(w->transpose(), -1.0);
    mirrorLower(*p);
  } else {
    const Eigen::Matrix<double, M, M> lf = l;
    const Eigen::Matrix<double, M, N> cpf = cp;
    Eigen::Matrix<double, N, M> wt = cpf.transpose();  // W^T by forward substitution
    for (int i = 0; i < M; ++i) {
      for (int q = 0; q < i; ++q) wt.col(i) -= lf(i, q) * wt.col(q);
      wt.col(i) /= lf(i, i);
    }
    Eigen::Matrix<double, N, N> pf = *p;
    pf.noalias() -= product(wt, wt.transpose());
    mirrorLower(pf);
    *p = pf;
  }
}

// One process-noise mode, the paper's single EKF: the gain K by LDL^T solves and the Joseph
// form of the covariance update.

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

 private:
  Eigen::Matrix<double, M, M> l_;
  Eigen::Matrix<double, M, 1> d_;
};

/**
 * One mode: C P and the full S = C P C^T + r I; with M = 3m rows and N = 3n states known at
 * compile time for the common sizes (no heap, unrolled), else Dynamic.
 */
template <int M, int N>
void computeFullInnovationProducts(const Eigen::MatrixXd& c, const Eigen::MatrixXd& p, double r,
                                   Eigen::MatrixXd* cp, Eigen::MatrixXd* s) {
  const Eigen::Matrix<double, M, N> cf = c;
  const Eigen::Matrix<double, N, N> pf = p;
  const Eigen::Matrix<double, M, N> cpf = product(cf, pf);
  Eigen::Matrix<double, M, M> sf = product(cpf, cf.transpose());
  sf.diagonal().array() += r;
  *cp = cpf;
  *s = sf;
}

/// Gain K = P C^T S^-1 by LDLT of S (K^T = S^-1 (C P)).
template <int M, int N>
void kalmanGain(const Eigen::MatrixXd& cp, const Eigen::MatrixXd& s, Eigen::MatrixXd* k) {
  if constexpr (M == Eigen::Dynamic) {
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(s);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0.0).all()) {
      throw std::runtime_error("EKF innovation covariance is not positive definite");
    }
    *k = ldlt.solve(cp).transpose();
  } else {
    const Eigen::Matrix<double, M, M> sf = s;
    const Eigen::Matrix<double, M, N> cpf = cp;
    const LdltFactor<M> ldlt(sf);
    *k = ldlt.solveTransposed(cpf);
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
  if (numModes() == 1) {
    withSizes(c_.rows(), c_.cols(), [this](auto m, auto n) {
      computeFullInnovationProducts<decltype(m)::value, decltype(n)::value>(
          c_, p_, measurement_noise_, &cp_, &s_);
    });
    return;
  }
  withSizes(c_.rows(), c_.cols(), [this](auto m, auto n) {
    computeInnovationProducts<decltype(m)::value, decltype(n)::value>(
        c_, rows_, p_, measurement_noise_, &cp_, &s_);
  });
}

void Ekf::gainMatrix() {
  withSizes(c_.rows(), c_.cols(), [this](auto m, auto n) {
    kalmanGain<decltype(m)::value, decltype(n)::value>(cp_, s_, &k_);
  });
}

double Ekf::gain() {
  // A reading absurdly far from every arm would overflow S^-1 nu where K nu is finite: such
  // innovations are solved for as nu / |nu|_max and scaled back.
  const double scale = nu_.cwiseAbs().maxCoeff();
  const bool absurd = scale > 1e100;
  if (absurd) nu_ /= scale;
  const double log_likelihood = withSizes(c_.rows(), c_.cols(), [this](auto m, auto n) {
    return gainStep<decltype(m)::value, decltype(n)::value>(cp_, s_, nu_, &l_, &k_nu_);
  });
  if (!absurd) return log_likelihood;
  nu_ *= scale;
  k_nu_ *= scale;
  return -std::numeric_limits<double>::infinity();
}

void Ekf::posteriorCovariance() {
  if (numModes() == 1) {
    withSizes(c_.rows(), c_.cols(), [this](auto m, auto n) {
      josephUpdate<decltype(m)::value, decltype(n)::value>(k_, c_, cp_, measurement_noise_, &p_);
    });
    return;
  }
  withSizes(c_.rows(), c_.cols(), [this](auto m, auto n) {
    covarianceUpdate<decltype(m)::value, decltype(n)::value>(l_, cp_, &w_, &p_);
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
    x_prev_ = x_;
    if (numModes() == 1) {
      gainMatrix();
      x_ = x_pred_;
      x_.noalias() += k_ * nu_;
    } else {
      const double log_likelihood = gain();
      if (it == 0) prior_log_likelihood = log_likelihood;
      x_ = x_pred_ + k_nu_;
    }
    clampState();
    if (it + 1 == iterations_) break;
    // A small step leaves a linearisation error of second order in it: stop iterating.
    if ((x_ - x_prev_).cwiseAbs().maxCoeff() < iteration_tolerance_) break;
    posterior_.update(x_);
  }
  posteriorCovariance();
  return prior_log_likelihood;
}

void Ekf::updateModes(const Eigen::VectorXd& y) {
  // Each mode's own update with the tips the gate kept (judged on the mixture's prior), and the
  // log-likelihood of its prior innovations (the constant cancels between the modes).
  const int m = static_cast<int>(rows_.size());
  mixture_x_ = x_;
  mixture_c_.resize(3 * m, x_.size());
  mixture_nu_.resize(3 * m);
  for (int r = 0; r < m; ++r) {
    mixture_c_.middleRows<3>(3 * r) = prior_jacobians_[rows_[r]];
    mixture_nu_.segment<3>(3 * r) = innovation_.segment<3>(3 * rows_[r]);
  }
  ModeVector log_likelihood(numModes());
  for (int j = 0; j < numModes(); ++j) {
    x_ = mode_x_[j];
    p_ = mode_p_[j];
    for (const int i : reacquired_now_) {
      p_.block<3, 3>(3 * i, 3 * i).diagonal().array() += reacquire_covariance_;
    }
    // A mode whose prior is within the iteration tolerance of the mixture's is linearised at
    // the mixture's (nu - C (x_j - x)): the error is of the order the iterations leave. Others
    // (right after an activation the modes part) at their own: the mixture's would move the
    // estimate of long arms.
    if ((x_ - mixture_x_).cwiseAbs().maxCoeff() < iteration_tolerance_) {
      c_ = mixture_c_;
      nu_ = mixture_nu_;
      nu_.noalias() -= mixture_c_ * (x_ - mixture_x_);
      innovationProducts();
    } else {
      prior_.update(x_);
      nu_.resize(3 * m);
      for (int r = 0; r < m; ++r) nu_.segment<3>(3 * r) = tipInnovation(y, rows_[r]);
      priorProducts();
    }
    log_likelihood[j] = correct(y);
    mode_x_[j] = x_;
    mode_p_[j] = p_;
  }
  // Bayes' rule on the predicted mode probabilities, relative to the likeliest mode so that a
  // reading far from every mode does not underflow them all.
  const ModeVector likelihood =
      (log_likelihood.array() - log_likelihood.maxCoeff()).exp().matrix();
  const ModeVector weights = mode_probability_.cwiseProduct(likelihood);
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
    const Eigen::Index k = 3 * (i + 1);  // tip i moves with the first i + 1 segments only
    const auto c = prior_jacobians_[i].leftCols(k);
    Eigen::Matrix3d s = (c * p_.topLeftCorner(k, k)).lazyProduct(c.transpose());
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
