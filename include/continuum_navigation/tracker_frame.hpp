/**
 * @file tracker_frame.hpp
 * @brief One frame of a position tracker with a sensor at every segment tip (Eq. 7): what the
 *        multi-stage EKF consumes, whether it comes from the simulated EM tracker or a real one.
 */
#pragma once

#include <Eigen/Core>

#include <vector>

namespace continuum_navigation {

/// One tracker frame: tip positions of all N segments (3 N, bottom first) and their validity.
struct TrackerFrame {
  Eigen::VectorXd positions;  ///< [m]; entries of an invalid sensor are NaN
  std::vector<bool> valid;    ///< per sensor; false = no reading this frame
};

}  // namespace continuum_navigation
