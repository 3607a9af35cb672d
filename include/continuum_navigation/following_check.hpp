/**
 * @file following_check.hpp
 * @brief Does the tracker see the arm move as it was commanded? A check beside the estimator for
 *        a stalled actuator (commanded motion the sensors do not show), an arm moved by something
 *        else (motion without a command) and a frozen sensor (the same reading frame after
 *        frame), none of which the estimate itself reveals (docs/fault_handling.md).
 *
 * Per tip, over the last `window` readings: the commanded displacement D_c (the sum over frames
 * of J_i u dt, J_i the tip's position Jacobian at the estimate) against the measured one D_m
 * (per-axis median of the newest `window / 4` readings minus that of the oldest `window / 4`,
 * so that an outlier does not move it). The tip does not follow when, for `persistence` frames in
 * a row, both
 *   - |D_m - D_c|^2 / sigma_D^2 exceeds the chi^2(3) quantile at `confidence`, where
 *     sigma_D^2 = 2 (pi / 2) sigma^2 / (window / 4) is the noise of D_m per axis (sigma^2 = R;
 *     a median's variance is about pi / 2 times a mean's), and
 *   - |D_m - D_c| > tolerance * max(|D_c|, |D_m|): a model error of that share is not a fault;
 * and follows again after a whole window without such a frame.
 */
#pragma once

#include "continuum_navigation/parameter_fields.hpp"
#include "continuum_navigation/tracker_frame.hpp"

#include <Eigen/Core>

#include <deque>
#include <vector>

namespace continuum_navigation {

struct FollowingCheckParameters {
  int window = 80;             ///< readings compared [-] (2 s at 40 Hz), in [4, 100000]
  double confidence = 0.9999;  ///< of the chi-square test, in [0.5, 1)
  double tolerance = 0.5;      ///< |D_m - D_c| allowed as a share of the larger of the two, >= 0
  int persistence = 10;        ///< frames in a row before a tip is reported [-], >= 1
  int frozen_frames = 10;      ///< identical readings in a row that mark a frozen sensor, >= 2

  /// @throws std::invalid_argument naming the parameter (following_check.<field>), its value and
  ///         range.
  void validate() const;
  void visitFields(FieldVisitor& visitor);
  static constexpr const char* kGroup = "following_check";
};

class FollowingCheck {
 public:
  /// What the check says of one tip.
  enum class Verdict { kFollows, kNotFollowing, kFrozen };

  /**
   * @param num_tips N [-], >= 1.
   * @param measurement_noise sigma^2 per axis [m^2], > 0 (the estimator's R).
   * @throws std::invalid_argument on invalid parameters.
   */
  FollowingCheck(int num_tips, double measurement_noise, const FollowingCheckParameters& p);

  /// Forgets every frame (after a restart of the estimate).
  void reset();
  /**
   * @brief Adds one frame.
   * @param commanded 3N commanded tip displacements over the interval before this frame [m]
   *        (J u dt per tip; zero for tips whose segment is not estimated yet).
   * @param frame the tracker frame (world [m], validity per tip).
   */
  void add(const Eigen::VectorXd& commanded, const TrackerFrame& frame);

  Verdict verdict(int tip) const { return tips_.at(tip).verdict; }
  /// Commanded and measured displacement of tip i over the window [m] (0 before a full window).
  double commandedDisplacement(int tip) const { return tips_.at(tip).commanded; }
  double measuredDisplacement(int tip) const { return tips_.at(tip).measured; }
  /// Identical readings in a row of tip i [-].
  int repeatedReadings(int tip) const { return tips_.at(tip).repeats; }
  /// Tips that do not follow or are frozen [-].
  int faultyTips() const;

 private:
  struct Entry {
    Eigen::Vector3d reading;        // [m]
    Eigen::Vector3d commanded_sum;  // commanded displacement summed since the start [m]
  };
  struct Tip {
    std::deque<Entry> entries;  // the last `window` valid readings
    Eigen::Vector3d commanded_sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d last_reading = Eigen::Vector3d::Constant(0.0);
    bool have_reading = false;
    int repeats = 0;
    int failing = 0;  // frames in a row with both conditions
    int passing = 0;  // frames in a row without
    double commanded = 0.0;
    double measured = 0.0;
    Verdict verdict = Verdict::kFollows;
  };
  void update(Tip* tip) const;
  /// Per-axis median of `field` over entries [first, first + count) of a tip.
  Eigen::Vector3d medianOf(const Tip& tip, int first, int count,
                           Eigen::Vector3d Entry::*field) const;

  FollowingCheckParameters parameters_;
  double threshold_;  // chi^2(3) quantile * sigma_D^2 [m^2]
  mutable std::vector<double> scratch_;  // medianOf()'s values, kept from frame to frame
  std::vector<Tip> tips_;
};

}  // namespace continuum_navigation
