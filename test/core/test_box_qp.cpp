// The bounded QP of the qp combination: closed forms, optimality (KKT) on random problems, the
// one-sided penalty, rows the bounds cannot satisfy, and bad inputs.
#include "continuum_navigation/box_qp.hpp"

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include <cmath>
#include <random>
#include <stdexcept>

using namespace continuum_navigation;

namespace {
BoxQpProblem boxOnly(const Eigen::MatrixXd& h, const Eigen::VectorXd& b, double bound) {
  BoxQpProblem p;
  p.H = h;
  p.b = b;
  p.G.resize(0, b.size());
  p.r.resize(0);
  p.weights.resize(0);
  p.lo = Eigen::VectorXd::Constant(b.size(), -bound);
  p.hi = Eigen::VectorXd::Constant(b.size(), bound);
  return p;
}

Eigen::VectorXd gradientAt(const BoxQpProblem& p, const Eigen::VectorXd& u) {
  Eigen::VectorXd g = p.H * u - p.b;
  for (Eigen::Index a = 0; a < p.r.size(); ++a) {
    const double s = p.r[a] - p.G.row(a).dot(u);
    if (s > 0.0) g -= p.weights[a] * s * p.G.row(a).transpose();
  }
  return g;
}

// First-order optimality of a convex problem over a box: zero gradient inside, pointing
// outward at an active bound.
void expectKkt(const BoxQpProblem& p, const Eigen::VectorXd& u, double tolerance) {
  const Eigen::VectorXd g = gradientAt(p, u);
  for (Eigen::Index j = 0; j < u.size(); ++j) {
    ASSERT_GE(u[j], p.lo[j]);
    ASSERT_LE(u[j], p.hi[j]);
    if (p.lo[j] == p.hi[j]) continue;  // fixed: any gradient
    const double near = 1e-9 * (p.hi[j] - p.lo[j]);
    if (u[j] <= p.lo[j] + near) {
      EXPECT_GE(g[j], -tolerance) << j;
    } else if (u[j] >= p.hi[j] - near) {
      EXPECT_LE(g[j], tolerance) << j;
    } else {
      EXPECT_NEAR(g[j], 0.0, tolerance) << j;
    }
  }
}

Eigen::MatrixXd randomSpd(std::mt19937& rng, int n) {
  std::normal_distribution<double> normal;
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < a.size(); ++i) a.data()[i] = normal(rng);
  return a * a.transpose() + 1e-2 * Eigen::MatrixXd::Identity(n, n);
}

// n variables in random boxes around 0, k penalty rows with weights over four decades.
BoxQpProblem randomProblem(std::mt19937& rng, int n, int k) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  BoxQpProblem p;
  p.H = randomSpd(rng, n);
  p.b = Eigen::VectorXd::NullaryExpr(n, [&] { return 3.0 * normal(rng); });
  p.G = Eigen::MatrixXd::NullaryExpr(k, n, [&] { return normal(rng); });
  p.r = Eigen::VectorXd::NullaryExpr(k, [&] { return normal(rng); });
  p.weights = Eigen::VectorXd::NullaryExpr(k, [&] { return std::pow(10.0, 4.0 * uni(rng)); });
  p.lo = Eigen::VectorXd::NullaryExpr(n, [&] { return -uni(rng); });
  p.hi = Eigen::VectorXd::NullaryExpr(n, [&] { return uni(rng); });
  return p;
}
}  // namespace

TEST(BoxQp, WideBoundsGiveTheUnconstrainedMinimiser) {
  std::mt19937 rng(1);
  const Eigen::MatrixXd h = randomSpd(rng, 9);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(9, -1.0, 1.0);
  const BoxQpResult r = solveBoxQp(boxOnly(h, b, 1e6));
  EXPECT_TRUE(r.converged);
  EXPECT_LT((r.u - h.ldlt().solve(b)).norm(), 1e-9 * (1.0 + h.ldlt().solve(b).norm()));
}

TEST(BoxQp, DiagonalProblemIsClampedPerVariable) {
  // Separable: the minimiser is clamp(b_j / h_j, lo_j, hi_j).
  Eigen::VectorXd d(4), b(4);
  d << 1.0, 2.0, 4.0, 0.5;
  b << 3.0, -5.0, 0.2, -0.1;
  const BoxQpProblem p = boxOnly(d.asDiagonal().toDenseMatrix(), b, 1.0);
  const BoxQpResult r = solveBoxQp(p);
  EXPECT_TRUE(r.converged);
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(r.u[j], std::max(-1.0, std::min(1.0, b[j] / d[j])), 1e-12) << j;
  }
}

TEST(BoxQp, ToleranceIsRelativeToTheProblem) {
  // A right-hand side of 1e-9 next to a Hessian of order 1e2 (the qp combination's centering
  // term, lambda^2 u_c): solved to full relative precision, not stopped at u = 0.
  std::mt19937 rng(3);
  const Eigen::MatrixXd h = 100.0 * randomSpd(rng, 6);
  const Eigen::VectorXd b = 1e-9 * Eigen::VectorXd::LinSpaced(6, -1.0, 2.0);
  const BoxQpResult r = solveBoxQp(boxOnly(h, b, 1.0));
  const Eigen::VectorXd expected = h.ldlt().solve(b);
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.u.norm(), 0.0);
  EXPECT_LT((r.u - expected).norm(), 1e-6 * expected.norm());
}

TEST(BoxQp, OneSidedPenaltyClosedForm) {
  // minimise 1/2 h u^2 + 1/2 w max(0, r - u)^2: u = w r / (h + w) for r > 0, 0 for r <= 0.
  BoxQpProblem p = boxOnly(Eigen::MatrixXd::Constant(1, 1, 2.0), Eigen::VectorXd::Zero(1), 10.0);
  p.G = Eigen::MatrixXd::Ones(1, 1);
  p.weights = Eigen::VectorXd::Constant(1, 6.0);
  p.r = Eigen::VectorXd::Constant(1, 0.8);
  EXPECT_NEAR(solveBoxQp(p).u[0], 6.0 * 0.8 / 8.0, 1e-12);
  p.r[0] = -0.8;  // already satisfied at the unconstrained minimum
  EXPECT_NEAR(solveBoxQp(p).u[0], 0.0, 1e-12);
  // A row beyond the bounds is realised as far as they allow.
  p.r[0] = 50.0;
  EXPECT_NEAR(solveBoxQp(p).u[0], 10.0, 1e-12);
}

TEST(BoxQp, LargeWeightApproachesTheHardInequality) {
  // Projection of c onto the half-space g^T u >= r: c + max(0, r - g^T c) g / |g|^2.
  const int n = 6;
  Eigen::VectorXd c(n), g(n);
  c << 0.1, -0.2, 0.3, 0.0, 0.05, -0.1;
  g << 1.0, 2.0, -1.0, 0.5, 0.0, 1.5;
  const double rhs = 1.0;
  BoxQpProblem p = boxOnly(Eigen::MatrixXd::Identity(n, n), c, 1e3);
  p.G = g.transpose();
  p.r = Eigen::VectorXd::Constant(1, rhs);
  p.weights = Eigen::VectorXd::Constant(1, 1e8);
  const Eigen::VectorXd expected = c + (rhs - g.dot(c)) / g.squaredNorm() * g;
  const BoxQpResult r = solveBoxQp(p);
  EXPECT_TRUE(r.converged);
  EXPECT_LT((r.u - expected).norm(), 1e-6);
  EXPECT_GT(g.dot(r.u), rhs - 1e-6);
}

TEST(BoxQp, RandomProblemsAreOptimal) {
  // KKT at the solution, and no random feasible point does better.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 9, k = trial % 4;
    BoxQpProblem p = randomProblem(rng, n, k);
    p.hi[0] = p.lo[0];  // a fixed variable
    const BoxQpResult r = solveBoxQp(p);
    ASSERT_TRUE(r.converged) << "trial " << trial;
    EXPECT_LE(r.iterations, 3 * n) << "trial " << trial;
    const double scale = 1.0 + p.b.cwiseAbs().maxCoeff() + p.weights.sum() * 10.0;
    expectKkt(p, r.u, 1e-8 * scale);
    const double best = boxQpObjective(p, r.u);
    for (int s = 0; s < 50; ++s) {
      const Eigen::VectorXd x =
          p.lo +
          (p.hi - p.lo).cwiseProduct(Eigen::VectorXd::NullaryExpr(n, [&] { return uni(rng); }));
      EXPECT_GE(boxQpObjective(p, x), best - 1e-12 * (1.0 + std::abs(best)));
    }
    // A warm start converges to the same point.
    const BoxQpResult warm = solveBoxQp(p, p.hi);
    EXPECT_TRUE(warm.converged) << "trial " << trial;
    EXPECT_LT((warm.u - r.u).norm(), 1e-7 * (1.0 + r.u.norm())) << "trial " << trial;
  }
}

TEST(BoxQp, AKeptSolverGivesAFreshSolversResultToTheBit) {
  // One solver over problems of changing size and row count (its storage and factorisations
  // reused, some of them sized for a larger problem): the result of solveBoxQp() exactly.
  std::mt19937 rng(11);
  BoxQpSolver solver;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + trial % 9, k = (trial / 3) % 4;
    const BoxQpProblem p = randomProblem(rng, n, k);
    const BoxQpResult fresh = solveBoxQp(p);
    const BoxQpResult& kept = solver.solve(p);
    ASSERT_EQ(kept.u.size(), n);
    for (int j = 0; j < n; ++j) EXPECT_EQ(kept.u[j], fresh.u[j]) << "trial " << trial;
    EXPECT_EQ(kept.iterations, fresh.iterations) << "trial " << trial;
    EXPECT_EQ(kept.converged, fresh.converged) << "trial " << trial;
    // A warm start as well.
    const BoxQpResult fresh_warm = solveBoxQp(p, p.hi);
    const BoxQpResult& kept_warm = solver.solve(p, p.hi);
    for (int j = 0; j < n; ++j) EXPECT_EQ(kept_warm.u[j], fresh_warm.u[j]) << "trial " << trial;
  }
  // An error leaves the solver usable.
  BoxQpProblem bad = boxOnly(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Ones(2), 1.0);
  bad.lo[0] = 2.0;
  EXPECT_THROW(solver.solve(bad), std::invalid_argument);
  const BoxQpProblem good =
      boxOnly(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Constant(2, 0.5), 1.0);
  EXPECT_TRUE(solver.solve(good).u.isApprox(Eigen::VectorXd::Constant(2, 0.5)));
}

TEST(BoxQp, RejectsBadProblems) {
  const BoxQpProblem good = boxOnly(Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Ones(2), 1.0);
  BoxQpProblem p = good;
  p.b = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(solveBoxQp(p), std::invalid_argument);
  p = good;
  p.lo[1] = 2.0;  // lo > hi
  EXPECT_THROW(solveBoxQp(p), std::invalid_argument);
  p = good;
  p.H(0, 1) = std::nan("");
  EXPECT_THROW(solveBoxQp(p), std::invalid_argument);
  p = good;
  p.G = Eigen::MatrixXd::Ones(1, 2);
  p.r = Eigen::VectorXd::Ones(1);
  p.weights = Eigen::VectorXd::Zero(1);  // weight must be > 0
  EXPECT_THROW(solveBoxQp(p), std::invalid_argument);
  p.weights = Eigen::VectorXd::Ones(2);  // one weight per row
  EXPECT_THROW(solveBoxQp(p), std::invalid_argument);
}
