#include "continuum_navigation/chi_square.hpp"

#include "continuum_navigation/validation.hpp"

#include <cmath>
#include <stdexcept>

namespace continuum_navigation {

namespace {
/// Regularised lower incomplete gamma P(a, x), a > 0, x > 0: its power series where it
/// converges fast (x < a + 1), else 1 - the continued fraction of Q(a, x) (Lentz's method).
double lowerGammaRegularised(double a, double x) {
  const double log_prefactor = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 100000 && std::abs(term) > 1e-16 * std::abs(sum); ++n) {
      term *= x / (a + n);
      sum += term;
    }
    return std::exp(log_prefactor) * sum;
  }
  constexpr double kTiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int n = 1; n < 100000; ++n) {
    const double an = -n * (n - a);
    b += 2.0;
    d = an * d + b;
    d = std::abs(d) < kTiny ? kTiny : d;
    c = b + an / c;
    c = std::abs(c) < kTiny ? kTiny : c;
    d = 1.0 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1.0) < 1e-16) break;
  }
  return 1.0 - std::exp(log_prefactor) * h;
}
}  // namespace

double chiSquareCdf(double dof, double x) {
  validation::requireInRange("chi-square degrees of freedom", dof, 1.0, 1e7);
  return x <= 0.0 ? 0.0 : lowerGammaRegularised(0.5 * dof, 0.5 * x);
}

double chiSquareQuantile(double dof, double probability) {
  validation::requireInRange("chi-square degrees of freedom", dof, 1.0, 1e7);
  if (!(probability > 0.0 && probability < 1.0)) {
    throw std::invalid_argument("chi-square probability " +
                                validation::formatValue(probability) +
                                " is out of range: expected (0, 1)");
  }
  // The CDF is increasing: bisection to machine precision.
  double lo = 0.0, hi = dof + 1.0;
  while (chiSquareCdf(dof, hi) < probability) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chiSquareCdf(dof, mid) < probability ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace continuum_navigation
