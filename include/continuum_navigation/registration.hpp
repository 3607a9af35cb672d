/**
 * @file registration.hpp
 * @brief The rigid transform between a tracker's frame and the arm's base frame from pairs of
 *        corresponding points (a sensor's reading and where the kinematics puts it), by least
 *        squares (Umeyama 1991, without scaling): what the calibration tool computes.
 */
#pragma once

#include "continuum_navigation/kinematics.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace continuum_navigation {

/// A registration and how well the points agree with it.
struct Registration {
  Eigen::Isometry3d base_from_tracker = Eigen::Isometry3d::Identity();
  double rms_residual = 0.0;  ///< root mean square of |base - T tracker| over the pairs [m]
  double max_residual = 0.0;  ///< largest |base - T tracker| [m]
};

/**
 * @brief The rotation and translation T minimising sum |base_i - T tracker_i|^2.
 * @param tracker_points 3 x P points in the tracker's frame [m].
 * @param base_points 3 x P corresponding points in the base frame [m].
 * @param min_spread smallest standard deviation of the base points along the second principal
 *        axis [m]: points on or near one line leave the rotation about that line undetermined.
 * @throws std::invalid_argument on fewer than 3 pairs, different counts, non-finite points or
 *         points spread less than min_spread across their principal line (the message says
 *         which and by how much).
 */
Registration registerPoints(const Eigen::Matrix3Xd& tracker_points,
                            const Eigen::Matrix3Xd& base_points, double min_spread = 0.005);

/**
 * @brief The calibration's default configurations: the straight arm, then the whole arm bent
 *        towards each of the three tendon angles sigma_j, every tendon deviating by at most
 *        `deviation`. The bends spread the tips in three dimensions, which the straight arm alone
 *        (every tip on the base's z axis) cannot.
 * @param num_segments N [-]; @param deviation largest |l_ij| of a bend [m].
 * @return four states of 3 N tendon deviations [m].
 */
std::vector<Eigen::VectorXd> calibrationConfigurations(int num_segments, double deviation);

/// Every segment tip of every state [m], 3 x (N x states), state-major: the base-frame points
/// of a calibration.
Eigen::Matrix3Xd configurationTips(const Kinematics& kinematics,
                                   const std::vector<Eigen::VectorXd>& configurations);

}  // namespace continuum_navigation
