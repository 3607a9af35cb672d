/**
 * @file box_qp.hpp
 * @brief A small convex quadratic program with box bounds and one-sided quadratic penalties,
 *        solved by a primal active-set method with exact line searches. Used by the `qp`
 * combination of the avoidance controller: tendon velocities (bounds from the length and velocity
 * limits), the tip task as the quadratic, the repulsions of Eq. 13 as soft inequalities.
 *
 *   minimise  f(u) = 1/2 u^T H u - b^T u + 1/2 sum_a w_a max(0, r_a - g_a^T u)^2
 *   subject to lo <= u <= hi
 *
 * H must be symmetric positive definite (the avoidance controller adds lambda^2 I), so the
 * minimiser is unique. The penalty is the exact-in-the-limit form of g_a^T u >= r_a: it is never
 * infeasible (a row the bounds cannot satisfy is realised as far as they allow), and with large
 * w_a a feasible row is met to within |grad of the rest| / (w_a |g_a|^2).
 */
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <vector>

namespace continuum_navigation {

/// The problem data; sizes: H n x n, b n, G k x n (row a = g_a^T), r k, weights k, lo / hi n.
struct BoxQpProblem {
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
  Eigen::MatrixXd G;
  Eigen::VectorXd r;
  Eigen::VectorXd weights;  ///< w_a > 0
  Eigen::VectorXd lo;       ///< lower bounds, lo <= hi
  Eigen::VectorXd hi;       ///< upper bounds
};

struct BoxQpResult {
  Eigen::VectorXd u;       ///< the minimiser (within the bounds)
  int iterations = 0;      ///< iterations used (Newton steps and releases)
  bool converged = false;  ///< KKT conditions met within the iteration limit
};

/**
 * @brief The solver with its working storage: a solver kept from call to call (one per control
 *        loop) allocates only where a problem's size differs from the last one's. The result is
 *        that of solveBoxQp() to the bit.
 */
class BoxQpSolver {
 public:
  /**
   * @brief Solves the problem from the starting point clamp(start, lo, hi); with an empty start,
   *        from the clamped minimiser of the piece of f at 0 without the bounds.
   * @return the result, valid until the next call.
   * @throws std::invalid_argument on inconsistent sizes, lo > hi, a weight <= 0 or a non-finite
   *         entry.
   */
  const BoxQpResult& solve(const BoxQpProblem& problem, const Eigen::VectorXd& start = {},
                           int max_iterations = 50);

 private:
  /// result_.u = the clamped minimiser of the piece of f that 0 lies on, without the bounds.
  void startAtPieceMinimiser(const BoxQpProblem& p);
  /// The factorisation object for size x size matrices.
  Eigen::LDLT<Eigen::MatrixXd>& factorisation(Eigen::Index size);

  BoxQpResult result_;
  Eigen::VectorXd gradient_, smooth_gradient_, piece_b_, h_direction_;
  Eigen::MatrixXd hessian_;
  Eigen::MatrixXd h_free_;
  // ldlt_[m]: the factorisation of m x m matrices, so that none is resized from call to call.
  std::vector<Eigen::LDLT<Eigen::MatrixXd>> ldlt_;
  Eigen::VectorXd g_free_, d_free_, direction_;
  Eigen::VectorXd row_scale_;  // max_j |g_aj| of each penalty row
  Eigen::VectorXd slack_, slope_;
  std::vector<int> fixed_;
  std::vector<Eigen::Index> free_;
  std::vector<char> in_hessian_, active_;
  std::vector<double> breaks_;
};

/// BoxQpSolver().solve(problem, start, max_iterations) (a solver of its own for one call).
BoxQpResult solveBoxQp(const BoxQpProblem& problem, const Eigen::VectorXd& start = {},
                       int max_iterations = 50);

/// f(u) of the problem (for tests and line searches).
double boxQpObjective(const BoxQpProblem& problem, const Eigen::VectorXd& u);

}  // namespace continuum_navigation
