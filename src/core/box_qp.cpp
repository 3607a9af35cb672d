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

Eigen::VectorXd clamp(const Eigen::VectorXd& u, const BoxQpProblem& p) {
  return u.cwiseMax(p.lo).cwiseMin(p.hi);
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
  Eigen::VectorXd s, c, w;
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
  // Primal active-set method: a working set of variables fixed at a bound; Newton's direction
  // for the others on the current piece of f; an exact line search along it, stopped at the first
  // bound it reaches (which joins the working set); at a minimiser over the free variables the
  // fixed variable whose gradient points most into the box is released.
  check(p);
  const Eigen::Index n = p.b.size();
  const Eigen::Index k = p.r.size();
  BoxQpResult result;
  if (start.size() == n) {
    result.u = clamp(start, p);
  } else {
    // Default start: the minimiser of the piece of f that 0 lies on, without the bounds, clamped
    // to them. Its clamped variables are usually the active bounds, which saves most of the
    // active-set iterations of a start at 0 (18 -> 13 in bench_avoidance).
    Eigen::MatrixXd h0 = p.H;
    Eigen::VectorXd b0 = p.b;
    for (Eigen::Index a = 0; a < k; ++a) {
      if (p.r[a] > 0.0) {
        h0 += p.weights[a] * p.G.row(a).transpose() * p.G.row(a);
        b0 += p.weights[a] * p.r[a] * p.G.row(a).transpose();
      }
    }
    result.u = n > 0 ? clamp(h0.ldlt().solve(b0), p) : Eigen::VectorXd();
    if (!result.u.allFinite()) result.u = clamp(Eigen::VectorXd::Zero(n), p);
  }
  Eigen::VectorXd& u = result.u;
  // Tolerance on the free gradient, relative to the size of its terms (|H u|, |b|, the penalty
  // rows), so that neither units nor a tiny right-hand side stop the iteration early.
  const double h_max = p.H.cwiseAbs().maxCoeff();
  const double relative = 1e-11;
  // -1: fixed at lo, +1: fixed at hi, 0: free. Start with the bounds the start point sits on.
  std::vector<int> fixed(n, 0);
  for (Eigen::Index j = 0; j < n; ++j) {
    if (p.lo[j] == p.hi[j] || u[j] <= p.lo[j]) {
      fixed[j] = -1;
    } else if (u[j] >= p.hi[j]) {
      fixed[j] = 1;
    }
  }
  Eigen::VectorXd gradient(n), smooth_gradient(n);
  Eigen::MatrixXd hessian(n, n);
  LineDerivative derivative;
  derivative.s.resize(k);
  derivative.c.resize(k);
  derivative.w = p.weights;
  std::vector<Eigen::Index> free;
  free.reserve(n);
  // The Newton step's storage, sized once: an iteration allocates nothing.
  Eigen::MatrixXd h_free_storage(n, n);
  Eigen::VectorXd g_free_storage(n), d_free_storage(n), direction(n);
  Eigen::LDLT<Eigen::MatrixXd> ldlt(n);
  std::vector<double> breaks;
  breaks.reserve(k + 2);
  // The penalty rows in the Hessian: it is rebuilt only when they change.
  std::vector<char> in_hessian(k, 0), active(k, 0);
  bool hessian_built = false;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    result.iterations = iteration;
    smooth_gradient = p.H * u - p.b;  // the quadratic's part, reused by the line search
    gradient = smooth_gradient;
    double term_scale = p.b.cwiseAbs().maxCoeff() + h_max * u.cwiseAbs().maxCoeff();
    for (Eigen::Index a = 0; a < k; ++a) {
      const double g_u = p.G.row(a).dot(u);
      const double s = p.r[a] - g_u;
      derivative.s[a] = s;
      active[a] = s > 0.0;
      if (s > 0.0) {
        gradient -= p.weights[a] * s * p.G.row(a).transpose();
        term_scale +=
            p.weights[a] * p.G.row(a).cwiseAbs().maxCoeff() * (std::abs(p.r[a]) + std::abs(g_u));
      }
    }
    if (!hessian_built || active != in_hessian) {
      hessian = p.H;
      for (Eigen::Index a = 0; a < k; ++a) {
        if (active[a]) hessian += p.weights[a] * p.G.row(a).transpose() * p.G.row(a);
      }
      in_hessian = active;
      hessian_built = true;
    }
    const double tolerance = relative * term_scale;
    free.clear();
    double free_gradient = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (fixed[j] == 0) {
        free.push_back(j);
        free_gradient = std::max(free_gradient, std::abs(gradient[j]));
      }
    }
    if (free_gradient <= tolerance) {
      // Minimiser with this working set: release the bound that holds u back the most.
      Eigen::Index release = -1;
      double worst = tolerance;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (fixed[j] == 0 || p.lo[j] == p.hi[j]) continue;
        const double inward = fixed[j] < 0 ? -gradient[j] : gradient[j];
        if (inward > worst) {
          worst = inward;
          release = j;
        }
      }
      if (release < 0) {
        result.converged = true;
        return result;
      }
      fixed[release] = 0;
      continue;
    }
    const Eigen::Index nf = static_cast<Eigen::Index>(free.size());
    auto h_free = h_free_storage.topLeftCorner(nf, nf);
    auto g_free = g_free_storage.head(nf);
    auto d_free = d_free_storage.head(nf);
    for (Eigen::Index i = 0; i < nf; ++i) {
      g_free[i] = gradient[free[i]];
      for (Eigen::Index j = 0; j < nf; ++j) h_free(i, j) = hessian(free[i], free[j]);
    }
    ldlt.compute(h_free);
    d_free = ldlt.solve(g_free);
    d_free = -d_free;
    direction.setZero();
    double alpha_max = std::numeric_limits<double>::infinity();
    Eigen::Index blocking = -1;
    for (Eigen::Index i = 0; i < nf; ++i) {
      const Eigen::Index j = free[i];
      direction[j] = d_free[i];
      const double room = d_free[i] > 0.0   ? (p.hi[j] - u[j]) / d_free[i]
                          : d_free[i] < 0.0 ? (p.lo[j] - u[j]) / d_free[i]
                                            : std::numeric_limits<double>::infinity();
      if (room < alpha_max) {
        alpha_max = std::max(0.0, room);
        blocking = j;
      }
    }
    derivative.linear = direction.dot(smooth_gradient);
    derivative.curvature = direction.dot(p.H * direction);
    for (Eigen::Index a = 0; a < k; ++a) derivative.c[a] = p.G.row(a).dot(direction);
    const double alpha = exactStep(derivative, alpha_max, &breaks);
    u = clamp(u + alpha * direction, p);
    if (blocking >= 0 && alpha >= alpha_max) {
      fixed[blocking] = direction[blocking] > 0.0 ? 1 : -1;
      u[blocking] = fixed[blocking] > 0 ? p.hi[blocking] : p.lo[blocking];
    }
  }
  return result;
}

}  // namespace continuum_navigation
