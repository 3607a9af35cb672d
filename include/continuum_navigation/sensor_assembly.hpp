/**
 * @file sensor_assembly.hpp
 * @brief Tracker frames (one position per segment tip, Eq. 7) assembled from the readings of
 *        individual sensors as a tracker's driver publishes them: in its own units, one message
 *        or tf frame per sensor, a sensor at an offset from the tip, a sensor that drops out.
 *
 * Readings whose stamps lie within `sync_tolerance` of the first reading of a frame belong to
 * that frame, which keeps the first reading's stamp (the driver's). A frame goes out as soon as
 * every sensor has a reading in it, or, with sensors missing, when a newer reading starts the
 * next frame or flush() finds that its first reading arrived more than `max_delay` ago; a missing
 * sensor is invalid in it. A reading older than the frame last sent is late and dropped; one more
 * than `time_jump_tolerance` older starts a new time line (a looping bag, a restarted driver).
 */
#pragma once

#include "continuum_navigation/tracker_frame.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>
#include <string>
#include <vector>

namespace continuum_navigation {

/// One sensor of the tracker, as the bridge's configuration gives it.
struct TrackerSensor {
  std::string source;  ///< the driver's name for it: tf frame, topic or array index
  int segment = 1;     ///< segment whose tip it marks, 1 = the bottom segment
  /// The segment tip in the sensor's own frame, in the driver's units (zero: sensor at the tip).
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};

struct SensorAssemblyParameters {
  double scale = 1.0;                ///< metres per driver unit (1e-3 for millimetres), > 0
  double sync_tolerance = 0.005;     ///< readings this close belong to one frame [s], >= 0
  double max_delay = 0.05;  ///< an incomplete frame goes out this long after it began [s], > 0
  double time_jump_tolerance = 0.5;  ///< a reading this much older restarts the time line [s]

  /// @throws std::invalid_argument naming the parameter, its value and range.
  void validate() const;
};

/// One sensor reading: the sensor's pose in the tracker's frame, in the driver's units.
struct SensorReading {
  double stamp = 0.0;  ///< [s]
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

/// A tracker frame with its stamp [s].
struct StampedTrackerFrame {
  double stamp = 0.0;
  TrackerFrame frame;
};

class SensorAssembly {
 public:
  /**
   * @param sensors at most one per segment; segments without a sensor are always invalid.
   * @param num_segments N [-].
   * @throws std::invalid_argument on a segment outside [1, N], two sensors on one segment, a
   *         non-finite offset or invalid parameters.
   */
  SensorAssembly(std::vector<TrackerSensor> sensors, int num_segments,
                 const SensorAssemblyParameters& parameters);

  /**
   * @brief Adds a reading of sensors()[sensor]. A reading whose position or orientation is not
   *        finite, or whose orientation is not a unit quaternion (a driver's "missing" or "out
   *        of volume"), counts as the sensor missing from its frame.
   * @param arrival when the reading arrived, on the clock that flush() is given [s].
   * @return the frames this reading completes (none, one, or two when it both ends the
   *         previous incomplete frame and completes its own), oldest first.
   */
  std::vector<StampedTrackerFrame> add(std::size_t sensor, const SensorReading& reading,
                                       double arrival);
  /// The pending frame if its first reading arrived more than max_delay before `now` [s].
  std::optional<StampedTrackerFrame> flush(double now);

  const std::vector<TrackerSensor>& sensors() const { return sensors_; }
  long lateReadings() const { return late_readings_; }
  long invalidReadings() const { return invalid_readings_; }
  long timeJumps() const { return time_jumps_; }
  /// Frames sent with at least one configured sensor missing.
  long incompleteFrames() const { return incomplete_frames_; }

 private:
  struct Pending {
    double stamp = 0.0;    // of its first reading [s]
    double arrival = 0.0;  // when its first reading arrived [s]
    std::vector<std::optional<Eigen::Vector3d>> tips;  // per sensor, in the tracker frame [m]
    std::vector<bool> seen;                            // per sensor: a reading arrived
  };

  StampedTrackerFrame finish();
  void start(double stamp, double arrival);
  bool complete() const;
  /// The segment tip [m] of a reading, or nothing if the reading marks the sensor missing.
  std::optional<Eigen::Vector3d> tipOf(std::size_t sensor, const SensorReading& reading) const;

  std::vector<TrackerSensor> sensors_;
  int num_segments_;
  SensorAssemblyParameters parameters_;
  std::optional<Pending> pending_;
  std::optional<double> last_sent_;  // stamp of the last frame sent [s]
  long late_readings_ = 0;
  long invalid_readings_ = 0;
  long time_jumps_ = 0;
  long incomplete_frames_ = 0;
};

}  // namespace continuum_navigation
