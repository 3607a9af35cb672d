#include "continuum_navigation/following_check.hpp"

#include "continuum_navigation/chi_square.hpp"
#include "continuum_navigation/validation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace continuum_navigation {

void FollowingCheckParameters::validate() const {
  using namespace validation;
  requireIntInRange("following_check.window", window, 4, 100000);
  requireInRange("following_check.confidence", confidence, 0.5, 1.0 - 1e-12);
  requireInRange("following_check.tolerance", tolerance, 0.0, 1e6);
  requireIntInRange("following_check.persistence", persistence, 1, 100000);
  requireIntInRange("following_check.frozen_frames", frozen_frames, 2, 100000);
}

void FollowingCheckParameters::visitFields(FieldVisitor& visitor) {
  visitor.field("window", &window);
  visitor.field("confidence", &confidence);
  visitor.field("tolerance", &tolerance);
  visitor.field("persistence", &persistence);
  visitor.field("frozen_frames", &frozen_frames);
}

FollowingCheck::FollowingCheck(int num_tips, double measurement_noise,
                               const FollowingCheckParameters& p)
    : parameters_(p) {
  parameters_.validate();
  validation::requireIntInRange("following check tips", num_tips, 1, 1000);
  validation::requireInRange("following check measurement noise", measurement_noise, 1e-18, 1.0);
  // Two medians of window / 4 readings: each has about pi / 2 times the variance of a mean.
  const int quarter = parameters_.window / 4;
  threshold_ = chiSquareQuantile(3.0, parameters_.confidence) * M_PI * measurement_noise / quarter;
  tips_.resize(num_tips);
}

void FollowingCheck::reset() {
  for (Tip& tip : tips_) tip = Tip{};
}

int FollowingCheck::faultyTips() const {
  return static_cast<int>(std::count_if(tips_.begin(), tips_.end(), [](const Tip& t) {
    return t.verdict != Verdict::kFollows;
  }));
}

void FollowingCheck::add(const Eigen::VectorXd& commanded, const TrackerFrame& frame) {
  const int n = static_cast<int>(tips_.size());
  validation::requireSize("following check commanded displacement", commanded.size(), 3 * n);
  validation::requireSize("following check frame", frame.positions.size(), 3 * n);
  for (int i = 0; i < n; ++i) {
    Tip& tip = tips_[i];
    tip.commanded_sum += commanded.segment<3>(3 * i);
    const Eigen::Vector3d y = frame.positions.segment<3>(3 * i);
    if (!frame.valid[i] || !y.allFinite()) continue;  // a gap keeps the window's sums
    // A real sensor's noise never repeats a reading exactly.
    tip.repeats = tip.have_reading && y == tip.last_reading ? tip.repeats + 1 : 0;
    tip.last_reading = y;
    tip.have_reading = true;
    tip.entries.push_back({y, tip.commanded_sum});
    if (static_cast<int>(tip.entries.size()) > parameters_.window) tip.entries.pop_front();
    update(&tip);
  }
}

Eigen::Vector3d FollowingCheck::medianOf(const Tip& tip, int first, int count,
                                          Eigen::Vector3d Entry::*field) const {
  Eigen::Vector3d median;
  std::vector<double>& values = scratch_;
  values.resize(count);
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < count; ++k) values[k] = (tip.entries[first + k].*field)[axis];
    std::nth_element(values.begin(), values.begin() + count / 2, values.end());
    median[axis] = values[count / 2];
  }
  return median;
}

void FollowingCheck::update(Tip* tip) const {
  if (tip->repeats + 1 >= parameters_.frozen_frames) {
    tip->verdict = Verdict::kFrozen;
    return;
  }
  const int window = parameters_.window;
  if (static_cast<int>(tip->entries.size()) < window) {
    if (tip->verdict == Verdict::kFrozen) tip->verdict = Verdict::kFollows;
    return;
  }
  // Medians of the oldest and of the newest quarter: their noise shrinks with the quarter's
  // size, and an outlier the gate let through does not move them.
  const int quarter = window / 4;
  const Eigen::Vector3d measured =
      medianOf(*tip, window - quarter, quarter, &Entry::reading) -
      medianOf(*tip, 0, quarter, &Entry::reading);
  const Eigen::Vector3d commanded =
      medianOf(*tip, window - quarter, quarter, &Entry::commanded_sum) -
      medianOf(*tip, 0, quarter, &Entry::commanded_sum);
  tip->measured = measured.norm();
  tip->commanded = commanded.norm();
  const double error = (measured - commanded).norm();
  const bool beyond_noise = error * error > threshold_;
  const bool beyond_model =
      error > parameters_.tolerance * std::max(tip->commanded, tip->measured);
  const bool failing = beyond_noise && beyond_model;
  tip->failing = failing ? tip->failing + 1 : 0;
  tip->passing = failing ? 0 : tip->passing + 1;
  // Reported after `persistence` failing frames; cleared only after a whole window without one
  // (an oscillating command passes through small displacements that prove nothing).
  if (tip->failing >= parameters_.persistence) {
    tip->verdict = Verdict::kNotFollowing;
  } else if (tip->verdict != Verdict::kFollows && tip->passing >= window) {
    tip->verdict = Verdict::kFollows;
  } else if (tip->verdict == Verdict::kFrozen) {
    tip->verdict = Verdict::kFollows;  // the readings change again
  }
}

}  // namespace continuum_navigation
