/**
 * @file chi_square.hpp
 * @brief The chi-square distribution's CDF and quantile, for the estimator's consistency tests
 *        (activation, outlier gate) and the evaluator's NEES bands.
 */
#pragma once

namespace continuum_navigation {

/**
 * @brief P(X <= x) for X ~ chi^2(dof): the regularised lower incomplete gamma P(dof/2, x/2).
 * @param dof degrees of freedom [-], in [1, 1e7]. @param x [-]; <= 0 gives 0.
 * @throws std::invalid_argument on a dof outside its range.
 */
double chiSquareCdf(double dof, double x);

/**
 * @brief The chi-square quantile: x with P(X <= x) = probability, X ~ chi^2(dof).
 * @param dof degrees of freedom [-], in [1, 1e7]. @param probability in (0, 1).
 * @throws std::invalid_argument naming the value outside its range.
 */
double chiSquareQuantile(double dof, double probability);

}  // namespace continuum_navigation
