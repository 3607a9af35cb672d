#include "continuum_navigation/sensor_assembly.hpp"

#include "continuum_navigation/validation.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace continuum_navigation {

void SensorAssemblyParameters::validate() const {
  validation::requirePositive("scale", scale);
  validation::requireNonNegative("sync_tolerance", sync_tolerance);
  validation::requirePositive("max_delay", max_delay);
  validation::requirePositive("time_jump_tolerance", time_jump_tolerance);
}

SensorAssembly::SensorAssembly(std::vector<TrackerSensor> sensors, int num_segments,
                               const SensorAssemblyParameters& parameters)
    : sensors_(std::move(sensors)), num_segments_(num_segments), parameters_(parameters) {
  parameters_.validate();
  validation::requireIntInRange("num_segments", num_segments, 1, 1000);
  std::vector<bool> taken(num_segments, false);
  for (std::size_t i = 0; i < sensors_.size(); ++i) {
    const std::string name = "sensors[" + std::to_string(i) + "]";
    validation::requireIntInRange(name + ".segment", sensors_[i].segment, 1, num_segments);
    validation::requireFinite(name + ".offset", sensors_[i].offset);
    if (taken[sensors_[i].segment - 1]) {
      throw std::invalid_argument(name + ".segment = " + std::to_string(sensors_[i].segment) +
                                  " is marked by another sensor already: one sensor per segment");
    }
    taken[sensors_[i].segment - 1] = true;
  }
}

std::optional<Eigen::Vector3d> SensorAssembly::tipOf(std::size_t sensor,
                                                     const SensorReading& reading) const {
  const Eigen::Quaterniond& q = reading.orientation;
  const bool finite = reading.position.allFinite() && q.coeffs().allFinite();
  if (!finite || std::abs(q.norm() - 1.0) > 1e-3) return std::nullopt;
  return parameters_.scale * (reading.position + q.normalized() * sensors_[sensor].offset);
}

void SensorAssembly::start(double stamp, double arrival) {
  pending_ = Pending{stamp, arrival, std::vector<std::optional<Eigen::Vector3d>>(sensors_.size()),
                     std::vector<bool>(sensors_.size(), false)};
}

bool SensorAssembly::complete() const {
  for (const bool seen : pending_->seen) {
    if (!seen) return false;
  }
  return true;
}

StampedTrackerFrame SensorAssembly::finish() {
  StampedTrackerFrame out;
  out.stamp = pending_->stamp;
  out.frame.positions =
      Eigen::VectorXd::Constant(3 * num_segments_, std::numeric_limits<double>::quiet_NaN());
  out.frame.valid.assign(num_segments_, false);
  bool missing = false;
  for (std::size_t i = 0; i < sensors_.size(); ++i) {
    const auto& tip = pending_->tips[i];
    missing = missing || !tip;
    if (!tip) continue;
    const int segment = sensors_[i].segment - 1;
    out.frame.positions.segment<3>(3 * segment) = *tip;
    out.frame.valid[segment] = true;
  }
  if (missing) ++incomplete_frames_;
  last_sent_ = out.stamp;
  pending_.reset();
  return out;
}

std::vector<StampedTrackerFrame> SensorAssembly::add(std::size_t sensor,
                                                     const SensorReading& reading,
                                                     double arrival) {
  std::vector<StampedTrackerFrame> out;
  if (sensor >= sensors_.size() || !std::isfinite(reading.stamp)) return out;
  const double tolerance = parameters_.sync_tolerance;
  // A new time line: forget the old one, as the estimator does.
  const double newest = pending_ ? pending_->stamp : last_sent_.value_or(reading.stamp);
  if (reading.stamp < newest - parameters_.time_jump_tolerance) {
    ++time_jumps_;
    pending_.reset();
    last_sent_.reset();
  }
  if (last_sent_ && reading.stamp <= *last_sent_ + tolerance) {
    ++late_readings_;
    return out;
  }
  if (pending_ && reading.stamp < pending_->stamp - tolerance) {
    ++late_readings_;
    return out;
  }
  // A newer frame, or this sensor's second reading in the pending one: the pending one is over.
  if (pending_ && (reading.stamp > pending_->stamp + tolerance || pending_->seen[sensor])) {
    out.push_back(finish());
  }
  if (!pending_) start(reading.stamp, arrival);
  pending_->seen[sensor] = true;
  pending_->tips[sensor] = tipOf(sensor, reading);
  if (!pending_->tips[sensor]) ++invalid_readings_;
  if (complete()) out.push_back(finish());
  return out;
}

std::optional<StampedTrackerFrame> SensorAssembly::flush(double now) {
  if (!pending_ || now - pending_->arrival <= parameters_.max_delay) return std::nullopt;
  return finish();
}

}  // namespace continuum_navigation
