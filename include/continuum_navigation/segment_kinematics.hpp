/**
 * @file segment_kinematics.hpp
 * @brief Constant-curvature kinematics of one tendon-driven segment (Sec. II-A, after [4]).
 *
 * A segment is parametrised smoothly by its curvature vector (u, v) = kappa (cos phi, sin phi)
 * [1/m] and its arc length s [m]. The tip transform is the SE(3) exponential of the twist with
 * angular part omega = s (-v, u, 0) and linear part (0, 0, s), so every quantity below is an even
 * power series in theta = kappa s. Near theta = 0 those series are evaluated directly, so the
 * straight configuration is exact and smooth (no small-curvature stand-ins, no NaN).
 */
#pragma once

#include <Eigen/Core>

namespace continuum_navigation {

/// Arc parameters of one segment: curvature [1/m], bending direction [rad], arc length [m].
struct SegmentConfiguration {
  double kappa = 0.0;   ///< curvature kappa >= 0 [1/m]
  double phi = 0.0;     ///< direction of bending about the base z axis, from x (tendon 1) [rad]
  double length = 0.0;  ///< arc length s of the backbone [m]
};

/// Smooth arc parameters: curvature vector (u, v) = kappa (cos phi, sin phi) [1/m], length s [m].
struct CurvatureVector {
  double u = 0.0;  ///< kappa cos(phi) [1/m]
  double v = 0.0;  ///< kappa sin(phi) [1/m]
  double s = 0.0;  ///< arc length [m]
};

/**
 * @brief Transform from a segment's base frame to a point on it, with derivatives.
 *
 * All derivatives are with respect to (u, v, s) of the point's own arc, i.e. columns 0, 1, 2.
 */
struct SegmentTransform {
  Eigen::Matrix3d rotation;       ///< R, base frame -> point frame
  Eigen::Vector3d translation;    ///< t, point position in the base frame [m]
  Eigen::Matrix3d d_translation;  ///< columns dt/du [m^2], dt/dv [m^2], dt/ds [-]
  Eigen::Matrix3d d_rotation;     ///< columns (dR/dc R^T)^vee for c = u, v, s, in the base frame
};

namespace segment {

/// Tendon angle sigma_j = j * 2 pi / 3 about the base z axis, j in {0, 1, 2} [rad].
double tendonAngle(int j);

/**
 * @brief Tendon deviations -> curvature vector and arc length.
 *
 * s = L + (l_1 + l_2 + l_3) / 3 and (u, v) = -2 / (3 d s) sum_j l_j (cos sigma_j, sin sigma_j).
 * @param q tendon deviations l_j [m]; @param L nominal length [m]; @param d tendon radius [m].
 * @throws std::domain_error if s <= 0 (the tendons are shorter than a segment can be).
 */
CurvatureVector tendonToCurvature(const Eigen::Vector3d& q, double L, double d);

/// d(u, v, s)/d(l_1, l_2, l_3) at q (rows u, v, s).
Eigen::Matrix3d curvatureJacobian(const Eigen::Vector3d& q, double L, double d);

/// Curvature vector -> (kappa, phi, s); phi = 0 when kappa = 0.
SegmentConfiguration toConfiguration(const CurvatureVector& c);

/// (kappa, phi, s) -> curvature vector.
CurvatureVector toCurvatureVector(const SegmentConfiguration& config);

/**
 * @brief Tendon deviations -> (kappa, phi, s). kappa equals the paper's
 * 2 sqrt(l1^2+l2^2+l3^2-l1 l2-l2 l3-l1 l3) / (d (3L+l1+l2+l3)).
 */
SegmentConfiguration tendonToConfiguration(const Eigen::Vector3d& q, double L, double d);

/// (kappa, phi, s) -> tendon deviations l_j = s - L - s kappa d cos(sigma_j - phi) [m].
Eigen::Vector3d configurationToTendon(const SegmentConfiguration& config, double L, double d);

/**
 * @brief Base-to-point transform of an arc with curvature vector (u, v) and length s.
 * @param with_derivatives fill d_translation and d_rotation (otherwise left unset).
 */
SegmentTransform transform(double u, double v, double s, bool with_derivatives);

/// The translation of transform() alone, the same value to the bit, without the rotation [m].
Eigen::Vector3d translation(double u, double v, double s);

/**
 * @brief The arc's profile: sin(theta) / kappa [m] along the base tangent and
 *        (1 - cos(theta)) / kappa^2 [m^2], theta = kappa s, kappa^2 = u^2 + v^2 [1/m^2],
 *        without the cancellation at kappa -> 0; translation() is (u b, v b, a).
 */
void arcProfile(double kappa_squared, double s, double* a, double* b);

}  // namespace segment
}  // namespace continuum_navigation
