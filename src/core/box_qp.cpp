#include "continuum_navigation/box_qp.hpp"

#include "continuum_navigation/validation.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace continuum_navigation {

namespace {

void check(const BoxQpProblem& p) {
  const Eigen::Index n = p.b.size();
  const Eigen::Index k = p.r.size();
  if (p.H.rows() != n || p.H.cols() != n || p.lo.size() != n || p.hi.size() != n ||
      p.G.rows() != k || (k > 0 && p.G.cols() != n) || p.weights.size() != k) {
    throw std::invalid_argument("box QP: inconsistent sizes (n = " + std::to_string(n) +
                                ", k = " + std::to_string(k) + ")");
  }
  validation::requireFinite("box QP H", p.H);
  validation::requireFinite("box QP b", p.b);
  validation::requireFinite("box QP G", p.G);
  validation::requireFinite("box QP r", p.r);
  validation::requireFinite("box QP lo", p.lo);
  validation::requireFinite("box QP hi", p.hi);
  for (Eigen::Index j = 0; j < n; ++j) {
    if (p.lo[j] > p.hi[j]) {
      throw std::invalid_argument("box QP: lo[" + std::to_string(j) +
                                  "] = " + validation::formatValue(p.lo[j]) + " > hi[" +
                                  std::to_string(j) + "] = " + validation::formatValue(p.hi[j]));
    }
  }
  for (Eigen::Index a = 0; a < k; ++a) {
    if (!(p.weights[a] > 0.0) || !std::isfinite(p.weights[a])) {
      throw std::invalid_argument("box QP: weight[" + std::to_string(a) +
                                  "] = " + validation::formatValue(p.weights[a]) +
                                  " is out of range: expected (0, inf)");
    }
  }
}

void clampInPlace(const BoxQpProblem& p, Eigen::VectorXd* u) {
  *u = u->cwiseMax(p.lo).cwiseMin(p.hi);
}

}  // namespace

double boxQpObjective(const BoxQpProblem& p, const Eigen::VectorXd& u) {
  double f = 0.5 * u.dot(p.H * u) - p.b.dot(u);
  for (Eigen::Index a = 0; a < p.r.size(); ++a) {
    const double s = p.r[a] - p.G.row(a).dot(u);
    if (s > 0.0) f += 0.5 * p.weights[a] * s * s;
  }
  return f;
}

namespace {
// f'(u + alpha d) along d: d^T (H u - b) + alpha d^T H d - sum_a w_a max(0, s_a - alpha c_a) c_a,
// with s_a = r_a - g_a^T u, c_a = g_a^T d. Non-decreasing in alpha (f is convex).
struct LineDerivative {
  double linear;     // d^T (H u - b)
  double curvature;  // d^T H d
  const Eigen::VectorXd& s;
  const Eigen::VectorXd& c;
  const Eigen::VectorXd& w;
  double operator()(double alpha) const {
    double value = linear + alpha * curvature;
    for (Eigen::Index a = 0; a < s.size(); ++a) {
      const double slack = s[a] - alpha * c[a];
      if (slack > 0.0) value -= w[a] * slack * c[a];
    }
    return value;
  }
};

// The minimiser of the convex piecewise quadratic f(u + alpha d) over [0, alpha_max]; exact: f'
// is piecewise linear between the breakpoints where a penalty row switches on or off.
// breaks: scratch storage, reused from step to step.
double exactStep(const LineDerivative& derivative, double alpha_max, std::vector<double>* scratch) {
  std::vector<double>& breaks = *scratch;
  breaks.assign(1, 0.0);
  for (Eigen::Index a = 0; a < derivative.s.size(); ++a) {
    if (derivative.c[a] != 0.0) {
      const double at = derivative.s[a] / derivative.c[a];
      if (at > 0.0 && at < alpha_max) breaks.push_back(at);
    }
  }
  breaks.push_back(alpha_max);
  std::sort(breaks.begin(), breaks.end());
  for (std::size_t k = 0; k + 1 < breaks.size(); ++k) {
    const double a0 = breaks[k], a1 = breaks[k + 1];
    if (!(a1 > a0)) continue;
    const double f0 = derivative(a0), f1 = derivative(std::isfinite(a1) ? a1 : a0 + 1.0);
    if (f0 >= 0.0) return a0;
    if (!std::isfinite(a1)) {
      // Last piece unbounded: f' is linear there with slope (f1 - f0) > 0 (H positive definite).
      return a0 - f0 / (f1 - f0);
    }
    if (f1 >= 0.0) return a0 - f0 * (a1 - a0) / (f1 - f0);  // linear on the piece
  }
  return alpha_max;
}
}  // namespace

BoxQpResult solveBoxQp(const BoxQpProblem& p, const Eigen::VectorXd& start, int max_iterations) {
  BoxQpSolver solver;
  return solver.solve(p, start, max_iterations);
}

Eigen::LDLT<Eigen::MatrixXd>& BoxQpSolver::factorisation(Eigen::Index size) {
  if (static_cast<Eigen::Index>(ldlt_.size()) <= size) ldlt_.resize(size + 1);
  return ldlt_[size];
}

void BoxQpSolver::startAtPieceMinimiser(const BoxQpProblem& p) {
  // Its clamped variables are usually the active bounds, which saves most of the active-set
  // iterations of a start at 0 (18 -> 13 in bench_avoidance).
  const Eigen::Index n = p.b.size();
  hessian_ = p.H;
  piece_b_ = p.b;
  for (Eigen::Index a = 0; a < p.r.size(); ++a) {
    if (p.r[a] > 0.0) {
      hessian_.noalias() += p.weights[a] * p.G.row(a).transpose() * p.G.row(a);
      piece_b_ += p.weights[a] * p.r[a] * p.G.row(a).transpose();
    }
  }
  if (n > 0) {
    Eigen::LDLT<Eigen::MatrixXd>& ldlt = factorisation(n);
    ldlt.compute(hessian_);
    result_.u = ldlt.solve(piece_b_);
    clampInPlace(p, &result_.u);
  } else {
    result_.u.resize(0);
  }
  if (!result_.u.allFinite()) {
    result_.u.setZero(n);
    clampInPlace(p, &result_.u);
  }
}

const BoxQpResult& BoxQpSolver::solve(const BoxQpProblem& p, const Eigen::VectorXd& start,
                                      int max_iterations) {
  // Primal active-set method: a working set of variables fixed at a bound; Newton's direction
  // for the others on the current piece of f; an exact line search along it, stopped at the first
  // bound it reaches (which joins the working set); at a minimiser over the free variables the
  // fixed variable whose gradient points most into the box is released.
  check(p);
  const Eigen::Index n = p.b.size();
  const Eigen::Index k = p.r.size();
  result_.iterations = 0;
  result_.converged = false;
  if (start.size() == n) {
    result_.u = start;
    clampInPlace(p, &result_.u);
  } else {
    startAtPieceMinimiser(p);
  }
  Eigen::VectorXd& u = result_.u;
  // Tolerance on the free gradient, relative to the size of its terms (|H u|, |b|, the penalty
  // rows), so that neither units nor a tiny right-hand side stop the iteration early.
  const double h_max = p.H.cwiseAbs().maxCoeff();
  const double relative = 1e-11;
  row_scale_.resize(k);
  for (Eigen::Index a = 0; a < k; ++a) row_scale_[a] = p.G.row(a).cwiseAbs().maxCoeff();
  // -1: fixed at lo, +1: fixed at hi, 0: free. Start with the bounds the start point sits on.
  fixed_.assign(n, 0);
  for (Eigen::Index j = 0; j < n; ++j) {
    if (p.lo[j] == p.hi[j] || u[j] <= p.lo[j]) {
      fixed_[j] = -1;
    } else if (u[j] >= p.hi[j]) {
      fixed_[j] = 1;
    }
  }
  gradient_.resize(n);
  smooth_gradient_.resize(n);
  hessian_.resize(n, n);
  slack_.resize(k);
  slope_.resize(k);
  LineDerivative derivative{0.0, 0.0, slack_, slope_, p.weights};
  // The Newton step's storage, sized once: an iteration allocates only in the factorisation,
  // when the number of free variables changes.
  h_free_.resize(n, n);
  g_free_.resize(n);
  d_free_.resize(n);
  direction_.resize(n);
  h_direction_.resize(n);
  free_.reserve(n);
  breaks_.reserve(k + 2);
  // The penalty rows in the Hessian: it is rebuilt only when they change.
  in_hessian_.assign(k, 0);
  active_.assign(k, 0);
  bool hessian_built = false;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    result_.iterations = iteration;
    smooth_gradient_ = p.H * u - p.b;  // the quadratic's part, reused by the line search
    gradient_ = smooth_gradient_;
    double term_scale = p.b.cwiseAbs().maxCoeff() + h_max * u.cwiseAbs().maxCoeff();
    for (Eigen::Index a = 0; a < k; ++a) {
      const double g_u = p.G.row(a).dot(u);
      const double s = p.r[a] - g_u;
      slack_[a] = s;
      active_[a] = s > 0.0;
      if (s > 0.0) {
        gradient_ -= p.weights[a] * s * p.G.row(a).transpose();
        term_scale += p.weights[a] * row_scale_[a] * (std::abs(p.r[a]) + std::abs(g_u));
      }
    }
    if (!hessian_built || active_ != in_hessian_) {
      hessian_ = p.H;
      for (Eigen::Index a = 0; a < k; ++a) {
        if (active_[a]) hessian_.noalias() += p.weights[a] * p.G.row(a).transpose() * p.G.row(a);
      }
      in_hessian_ = active_;
      hessian_built = true;
    }
    const double tolerance = relative * term_scale;
    free_.clear();
    double free_gradient = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (fixed_[j] == 0) {
        free_.push_back(j);
        free_gradient = std::max(free_gradient, std::abs(gradient_[j]));
      }
    }
    if (free_gradient <= tolerance) {
      // Minimiser with this working set: release the bound that holds u back the most.
      Eigen::Index release = -1;
      double worst = tolerance;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (fixed_[j] == 0 || p.lo[j] == p.hi[j]) continue;
        const double inward = fixed_[j] < 0 ? -gradient_[j] : gradient_[j];
        if (inward > worst) {
          worst = inward;
          release = j;
        }
      }
      if (release < 0) {
        result_.converged = true;
        return result_;
      }
      fixed_[release] = 0;
      continue;
    }
    const Eigen::Index nf = static_cast<Eigen::Index>(free_.size());
    auto h_free = h_free_.topLeftCorner(nf, nf);
    auto g_free = g_free_.head(nf);
    auto d_free = d_free_.head(nf);
    for (Eigen::Index i = 0; i < nf; ++i) {
      g_free[i] = gradient_[free_[i]];
      for (Eigen::Index j = 0; j < nf; ++j) h_free(i, j) = hessian_(free_[i], free_[j]);
    }
    Eigen::LDLT<Eigen::MatrixXd>& ldlt = factorisation(nf);
    ldlt.compute(h_free);
    d_free = ldlt.solve(g_free);
    d_free = -d_free;
    direction_.setZero();
    double alpha_max = std::numeric_limits<double>::infinity();
    Eigen::Index blocking = -1;
    for (Eigen::Index i = 0; i < nf; ++i) {
      const Eigen::Index j = free_[i];
      direction_[j] = d_free[i];
      const double room = d_free[i] > 0.0   ? (p.hi[j] - u[j]) / d_free[i]
                          : d_free[i] < 0.0 ? (p.lo[j] - u[j]) / d_free[i]
                                            : std::numeric_limits<double>::infinity();
      if (room < alpha_max) {
        alpha_max = std::max(0.0, room);
        blocking = j;
      }
    }
    derivative.linear = direction_.dot(smooth_gradient_);
    h_direction_.noalias() = p.H * direction_;
    derivative.curvature = direction_.dot(h_direction_);
    for (Eigen::Index a = 0; a < k; ++a) slope_[a] = p.G.row(a).dot(direction_);
    const double alpha = exactStep(derivative, alpha_max, &breaks_);
    u = (u + alpha * direction_).cwiseMax(p.lo).cwiseMin(p.hi);
    if (blocking >= 0 && alpha >= alpha_max) {
      fixed_[blocking] = direction_[blocking] > 0.0 ? 1 : -1;
      u[blocking] = fixed_[blocking] > 0 ? p.hi[blocking] : p.lo[blocking];
    }
  }
  return result_;
}

}  // namespace continuum_navigation
