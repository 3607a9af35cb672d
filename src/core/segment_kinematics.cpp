#include "continuum_navigation/segment_kinematics.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>
#include <string>

namespace continuum_navigation {
namespace segment {

namespace {

constexpr double kTwoPiOverThree = 2.0943951023931954923;

// Below this theta^2 the closed forms lose digits to cancellation; the series is exact to
// machine precision there (first omitted term ~ x^9 / 19! < 1e-22).
constexpr double kSeriesThreshold = 0.25;
constexpr int kSeriesTerms = 9;

/// Sum_k (-x)^k / (2k+m)! and (unless derivative is null) its derivative in x, for m = 1 (f0),
/// 2 (f1), 3 (f2).
void series(double x, int m, double* value, double* derivative) {
  double factorial = 1.0;  // (2k+m)!
  for (int i = 2; i <= m; ++i) factorial *= i;
  double power = 1.0;       // (-x)^k
  double power_prev = 0.0;  // (-x)^(k-1) * (-1), i.e. d/dx (-x)^k / k
  double v = 0.0, dv = 0.0;
  for (int k = 0; k < kSeriesTerms; ++k) {
    if (k > 0) factorial *= (2.0 * k + m - 1) * (2.0 * k + m);
    v += power / factorial;
    if (derivative && k > 0) dv += k * power_prev / factorial;
    power_prev = -power;  // d/dx (-x)^(k+1) = -(k+1) (-x)^k
    power *= -x;
  }
  *value = v;
  if (derivative) *derivative = dv;
}

struct ArcFunctions {
  double f0, f1, f2;  // sin(t)/t, (1-cos t)/t^2, (t-sin t)/t^3 with t^2 = x
  double df0, df1;    // derivatives with respect to x = t^2
};

/// f0 and f1 of theta^2 = x, and with `with_derivatives` also f2, df0 and df1 (else left 0):
/// the pose needs the first two, its derivatives the rest.
ArcFunctions arcFunctions(double x, bool with_derivatives) {
  ArcFunctions a{0.0, 0.0, 0.0, 0.0, 0.0};
  if (x < kSeriesThreshold) {
    series(x, 1, &a.f0, with_derivatives ? &a.df0 : nullptr);
    series(x, 2, &a.f1, with_derivatives ? &a.df1 : nullptr);
    if (with_derivatives) series(x, 3, &a.f2, nullptr);
  } else {
    const double t = std::sqrt(x);
    const double st = std::sin(t), ct = std::cos(t);
    a.f0 = st / t;
    a.f1 = (1.0 - ct) / x;
    if (with_derivatives) {
      a.f2 = (t - st) / (x * t);
      a.df0 = (t * ct - st) / (2.0 * x * t);
      a.df1 = (t * st - 2.0 * (1.0 - ct)) / (2.0 * x * x);
    }
  }
  return a;
}

/// The arc's end point relative to its base (Eq. 2's translation) from f0 and f1 [m].
Eigen::Vector3d arcTranslation(const ArcFunctions& a, double u, double v, double s) {
  return Eigen::Vector3d(s * s * a.f1 * u, s * s * a.f1 * v, s * a.f0);
}

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return m;
}

}  // namespace

double tendonAngle(int j) { return j * kTwoPiOverThree; }

CurvatureVector tendonToCurvature(const Eigen::Vector3d& q, double L, double d) {
  CurvatureVector c;
  c.s = L + (q[0] + q[1] + q[2]) / 3.0;
  if (!(c.s > 0.0)) {
    throw std::domain_error("segment arc length s = L + mean(l) = " + std::to_string(c.s) +
                            " m is not positive");
  }
  // sum_j l_j (cos sigma_j, sin sigma_j) with sigma = 0, 2pi/3, 4pi/3.
  constexpr double kSin = 0.86602540378443864676;  // sin(2 pi / 3)
  const double a = q[0] - 0.5 * (q[1] + q[2]);
  const double b = kSin * (q[1] - q[2]);
  const double scale = -2.0 / (3.0 * d * c.s);
  c.u = scale * a;
  c.v = scale * b;
  return c;
}

Eigen::Matrix3d curvatureJacobian(const Eigen::Vector3d& q, double L, double d) {
  const CurvatureVector c = tendonToCurvature(q, L, d);
  Eigen::Matrix3d jac;
  for (int j = 0; j < 3; ++j) {
    const double sj = tendonAngle(j);
    jac(0, j) = -2.0 * std::cos(sj) / (3.0 * d * c.s) - c.u / (3.0 * c.s);
    jac(1, j) = -2.0 * std::sin(sj) / (3.0 * d * c.s) - c.v / (3.0 * c.s);
    jac(2, j) = 1.0 / 3.0;
  }
  return jac;
}

SegmentConfiguration toConfiguration(const CurvatureVector& c) {
  SegmentConfiguration config;
  config.kappa = std::hypot(c.u, c.v);
  config.phi = config.kappa > 0.0 ? std::atan2(c.v, c.u) : 0.0;
  config.length = c.s;
  return config;
}

CurvatureVector toCurvatureVector(const SegmentConfiguration& config) {
  CurvatureVector c;
  c.u = config.kappa * std::cos(config.phi);
  c.v = config.kappa * std::sin(config.phi);
  c.s = config.length;
  return c;
}

SegmentConfiguration tendonToConfiguration(const Eigen::Vector3d& q, double L, double d) {
  return toConfiguration(tendonToCurvature(q, L, d));
}

Eigen::Vector3d configurationToTendon(const SegmentConfiguration& config, double L, double d) {
  Eigen::Vector3d q;
  for (int j = 0; j < 3; ++j) {
    q[j] = config.length - L -
           config.length * config.kappa * d * std::cos(tendonAngle(j) - config.phi);
  }
  return q;
}

SegmentTransform transform(double u, double v, double s, bool with_derivatives) {
  const double kk = u * u + v * v;
  const double x = s * s * kk;  // theta^2
  const ArcFunctions a = arcFunctions(x, with_derivatives);
  const Eigen::Vector3d omega(-v * s, u * s, 0.0);
  const Eigen::Matrix3d w = skew(omega);
  const Eigen::Matrix3d w2 = w * w;

  SegmentTransform out;
  out.rotation = Eigen::Matrix3d::Identity() + a.f0 * w + a.f1 * w2;
  out.translation = arcTranslation(a, u, v, s);
  if (!with_derivatives) return out;

  const double s2 = s * s;
  const double dx_du = 2.0 * s2 * u, dx_dv = 2.0 * s2 * v, dx_ds = 2.0 * s * kk;
  // d t / d u
  out.d_translation(0, 0) = s2 * a.f1 + s2 * u * a.df1 * dx_du;
  out.d_translation(1, 0) = s2 * v * a.df1 * dx_du;
  out.d_translation(2, 0) = s * a.df0 * dx_du;
  // d t / d v
  out.d_translation(0, 1) = s2 * u * a.df1 * dx_dv;
  out.d_translation(1, 1) = s2 * a.f1 + s2 * v * a.df1 * dx_dv;
  out.d_translation(2, 1) = s * a.df0 * dx_dv;
  // d t / d s
  out.d_translation(0, 2) = 2.0 * s * u * a.f1 + s2 * u * a.df1 * dx_ds;
  out.d_translation(1, 2) = 2.0 * s * v * a.f1 + s2 * v * a.df1 * dx_ds;
  out.d_translation(2, 2) = a.f0 + s * a.df0 * dx_ds;

  // (dR/dc) R^T = [J_l(omega) d omega / dc]^, J_l the left Jacobian of SO(3).
  const Eigen::Matrix3d left_jacobian = Eigen::Matrix3d::Identity() + a.f1 * w + a.f2 * w2;
  Eigen::Matrix3d d_omega;
  d_omega.col(0) << 0.0, s, 0.0;
  d_omega.col(1) << -s, 0.0, 0.0;
  d_omega.col(2) << -v, u, 0.0;
  out.d_rotation = left_jacobian * d_omega;
  return out;
}

void arcProfile(double kappa_squared, double s, double* a, double* b) {
  const ArcFunctions f = arcFunctions(s * s * kappa_squared, false);
  *a = s * f.f0;
  *b = s * s * f.f1;
}

Eigen::Vector3d translation(double u, double v, double s) {
  return arcTranslation(arcFunctions(s * s * (u * u + v * v), false), u, v, s);
}

}  // namespace segment
}  // namespace continuum_navigation
