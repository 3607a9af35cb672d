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

#include <Eigen/Core>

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
 * @brief Solves the problem from the starting point clamp(start, lo, hi); with an empty start, from
 *        the clamped minimiser of the piece of f at 0 without the bounds.
 * @throws std::invalid_argument on inconsistent sizes, lo > hi, a weight <= 0 or a non-finite
 *         entry.
 */
BoxQpResult solveBoxQp(const BoxQpProblem& problem, const Eigen::VectorXd& start = {},
                       int max_iterations = 50);

/// f(u) of the problem (for tests and line searches).
double boxQpObjective(const BoxQpProblem& problem, const Eigen::VectorXd& u);

}  // namespace continuum_navigation
