#include "continuum_navigation/ros/tracker_bridge.hpp"

#include "continuum_navigation/ros/conversions.hpp"
#include "continuum_navigation/ros/diagnostics.hpp"
#include "continuum_navigation/ros/parameters.hpp"
#include "continuum_navigation/validation.hpp"

#include <xmlrpcpp/XmlRpcValue.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace continuum_navigation {
namespace ros_glue {
namespace {

TrackerBridge::Input parseInput(const ParameterReader& reader, const std::string& text) {
  if (text == "tf") return TrackerBridge::Input::kTf;
  if (text == "pose") return TrackerBridge::Input::kPose;
  if (text == "transform") return TrackerBridge::Input::kTransform;
  if (text == "pose_array") return TrackerBridge::Input::kPoseArray;
  throw ParameterError("parameter " + reader.resolve("input") + " = '" + text +
                       "' is not one of 'tf', 'pose', 'transform', 'pose_array'");
}

double parseUnits(const ParameterReader& reader, const std::string& text) {
  if (text == "m") return 1.0;
  if (text == "mm") return 1e-3;
  throw ParameterError("parameter " + reader.resolve("units") + " = '" + text +
                       "' is not one of 'm', 'mm'");
}

/// A list of three numbers.
Eigen::Vector3d vector3(XmlRpc::XmlRpcValue& v, const std::string& name) {
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray || v.size() != 3) {
    throw ParameterError("parameter " + name + " = " + valueText(v) +
                         " is not a list of three numbers");
  }
  return Eigen::Vector3d(numberValue(v[0], name), numberValue(v[1], name),
                         numberValue(v[2], name));
}

SensorReading readingOf(const geometry_msgs::Pose& pose, const ros::Time& stamp) {
  SensorReading r;
  r.stamp = stamp.toSec();
  r.position = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  r.orientation = Eigen::Quaterniond(pose.orientation.w, pose.orientation.x, pose.orientation.y,
                                     pose.orientation.z);
  return r;
}

SensorReading readingOf(const geometry_msgs::Transform& t, const ros::Time& stamp) {
  SensorReading r;
  r.stamp = stamp.toSec();
  r.position = Eigen::Vector3d(t.translation.x, t.translation.y, t.translation.z);
  r.orientation = Eigen::Quaterniond(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z);
  return r;
}

}  // namespace

TrackerBridge::TrackerBridge(ros::NodeHandle node_handle, ros::NodeHandle private_node_handle)
    : node_handle_(node_handle),
      private_node_handle_(private_node_handle),
      updater_(node_handle, private_node_handle) {
  const ParameterReader reader(private_node_handle_);
  const ManipulatorParameters manipulator = loadManipulatorParameters(reader);
  std::string input = "tf";
  std::string units = "m";
  SensorAssemblyParameters assembly;
  reader.get("input", &input);
  reader.get("units", &units);
  reader.get("tracker_frame", &tracker_frame_);
  reader.get("pose_array_topic", &pose_array_topic_);
  reader.get("rate", &rate_);
  reader.get("reading_timeout", &reading_timeout_);
  reader.get("sync_tolerance", &assembly.sync_tolerance);
  reader.get("max_delay", &assembly.max_delay);
  reader.get("time_jump_tolerance", &assembly.time_jump_tolerance);
  input_ = parseInput(reader, input);
  assembly.scale = parseUnits(reader, units);
  validateParameters(reader, [&] {
    using namespace validation;
    if (tracker_frame_.empty()) {
      throw std::invalid_argument("parameter " + reader.resolve("tracker_frame") +
                                  " is empty: the driver's frame id is needed");
    }
    requireInRange(reader.resolve("rate"), rate_, 0.1, 10000.0);
    requirePositive(reader.resolve("reading_timeout"), reading_timeout_);
    requireNonNegative(reader.resolve("sync_tolerance"), assembly.sync_tolerance);
    requirePositive(reader.resolve("max_delay"), assembly.max_delay);
    requirePositive(reader.resolve("time_jump_tolerance"), assembly.time_jump_tolerance);
  });
  num_segments_ = manipulator.num_segments;
  loadSensors(reader, assembly);
  loadRegistration(reader);
  const std::uint32_t queue_size = loadQueueSize(reader);
  reader.declare("diagnostic_period");  // read by diagnostic_updater
  reader.refuseUnknown();

  segment_sensor_.assign(num_segments_, "");
  for (const TrackerSensor& sensor : assembly_->sensors()) {
    segment_sensor_[sensor.segment - 1] = sensor.source;
  }
  for (int i = 0; i < num_segments_; ++i) {
    if (segment_sensor_[i].empty()) {
      ROS_WARN("tracker bridge: segment %d has no sensor: its tip is always invalid, so the "
               "estimator never covers it", i + 1);
    }
  }
  tip_publisher_ = node_handle_.advertise<TipPositions>("tracker/tip_positions", queue_size);
  subscribe(queue_size);
  updater_.setHardwareID(tracker_frame_);
  updater_.add("tracker bridge", this, &TrackerBridge::diagnose);
  timer_ = node_handle_.createTimer(ros::Duration(0.5 * assembly.max_delay),
                                    &TrackerBridge::onTimer, this);
  ROS_INFO("tracker bridge: %zu sensors from %s input in %s, frame '%s'",
           assembly_->sensors().size(), input.c_str(), units.c_str(), tracker_frame_.c_str());
}

void TrackerBridge::loadSensors(const ParameterReader& reader,
                                const SensorAssemblyParameters& parameters) {
  XmlRpc::XmlRpcValue raw;
  if (!reader.getRaw("sensors", &raw) || raw.getType() != XmlRpc::XmlRpcValue::TypeArray ||
      raw.size() == 0) {
    throw ParameterError("parameter " + reader.resolve("sensors") +
                         " must be a list of sensors ({source: ..., segment: ...}); see "
                         "config/tracker_bridge_aurora.yaml");
  }
  std::vector<TrackerSensor> sensors;
  for (int i = 0; i < raw.size(); ++i) {
    const std::string name = reader.resolve("sensors") + "[" + std::to_string(i) + "]";
    XmlRpc::XmlRpcValue& entry = raw[i];
    if (entry.getType() != XmlRpc::XmlRpcValue::TypeStruct || !entry.hasMember("source") ||
        !entry.hasMember("segment")) {
      throw ParameterError("parameter " + name + " = " + valueText(entry) +
                           " needs 'source' and 'segment'");
    }
    TrackerSensor sensor;
    XmlRpc::XmlRpcValue& source = entry["source"];
    const bool index = input_ == Input::kPoseArray;
    if (index ? source.getType() != XmlRpc::XmlRpcValue::TypeInt
              : source.getType() != XmlRpc::XmlRpcValue::TypeString) {
      throw ParameterError("parameter " + name + "/source = " + valueText(source) + " must be " +
                           (index ? "the sensor's index in the pose array"
                                  : input_ == Input::kTf ? "the sensor's tf frame"
                                                         : "the sensor's topic"));
    }
    sensor.source = index ? std::to_string(static_cast<int>(source))
                          : static_cast<std::string>(source);
    if (index && static_cast<int>(source) < 0) {
      throw ParameterError("parameter " + name + "/source = " + sensor.source +
                           " is not an index (>= 0)");
    }
    if (entry["segment"].getType() != XmlRpc::XmlRpcValue::TypeInt) {
      throw ParameterError("parameter " + name + "/segment = " + valueText(entry["segment"]) +
                           " is not an integer (1 = the bottom segment)");
    }
    sensor.segment = static_cast<int>(entry["segment"]);
    if (entry.hasMember("offset")) sensor.offset = vector3(entry["offset"], name + "/offset");
    for (auto it = entry.begin(); it != entry.end(); ++it) {
      if (it->first != "source" && it->first != "segment" && it->first != "offset") {
        throw ParameterError("parameter " + name + "/" + it->first +
                             " is unknown: a sensor has 'source', 'segment' and 'offset'");
      }
    }
    sensors.push_back(sensor);
  }
  try {
    assembly_ = std::make_unique<SensorAssembly>(sensors, num_segments_, parameters);
  } catch (const std::invalid_argument& e) {
    throw ParameterError(listEntryMessage(reader, "sensors", e.what()));
  }
}

void TrackerBridge::loadRegistration(const ParameterReader& reader) {
  XmlRpc::XmlRpcValue raw;
  if (!reader.getRaw("registration", &raw)) return;  // the driver's frame is registered elsewhere
  const std::string name = reader.resolve("registration");
  if (raw.getType() != XmlRpc::XmlRpcValue::TypeStruct || !raw.hasMember("parent_frame") ||
      !raw.hasMember("translation") || !raw.hasMember("rotation")) {
    throw ParameterError("parameter " + name + " = " + valueText(raw) +
                         " needs parent_frame, translation [m] and rotation [x, y, z, w], as "
                         "calibrate_registration writes it");
  }
  const Eigen::Vector3d translation = vector3(raw["translation"], name + "/translation");
  XmlRpc::XmlRpcValue& rotation = raw["rotation"];
  if (rotation.getType() != XmlRpc::XmlRpcValue::TypeArray || rotation.size() != 4) {
    throw ParameterError("parameter " + name + "/rotation = " + valueText(rotation) +
                         " is not a quaternion [x, y, z, w]");
  }
  Eigen::Quaterniond q(numberValue(rotation[3], name), numberValue(rotation[0], name),
                       numberValue(rotation[1], name), numberValue(rotation[2], name));
  if (!translation.allFinite() || !q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 1e-3) {
    throw ParameterError("parameter " + name + " = " + valueText(raw) +
                         ": translation must be finite and rotation a unit quaternion");
  }
  if (raw.hasMember("child_frame") &&
      static_cast<std::string>(raw["child_frame"]) != tracker_frame_) {
    throw ParameterError("parameter " + name + "/child_frame = '" +
                         static_cast<std::string>(raw["child_frame"]) + "' differs from " +
                         reader.resolve("tracker_frame") + " = '" + tracker_frame_ +
                         "': the registration was made for another tracker frame");
  }
  q.normalize();
  geometry_msgs::TransformStamped t;
  t.header.stamp = ros::Time::now();
  t.header.frame_id = static_cast<std::string>(raw["parent_frame"]);
  t.child_frame_id = tracker_frame_;
  t.transform.translation = toVector3(translation);
  t.transform.rotation.x = q.x();
  t.transform.rotation.y = q.y();
  t.transform.rotation.z = q.z();
  t.transform.rotation.w = q.w();
  static_broadcaster_ = std::make_unique<tf2_ros::StaticTransformBroadcaster>();
  static_broadcaster_->sendTransform(t);
  ROS_INFO("tracker bridge: registration %s <- %s published on /tf_static",
           t.header.frame_id.c_str(), tracker_frame_.c_str());
}

void TrackerBridge::subscribe(std::uint32_t queue_size) {
  const auto hints = ros::TransportHints().tcpNoDelay();
  // Per-sensor topics: one message per sensor per frame, so the queue holds all of a frame's.
  const std::uint32_t depth = std::max<std::uint32_t>(queue_size, assembly_->sensors().size());
  for (std::size_t i = 0; i < assembly_->sensors().size(); ++i) {
    const std::string& topic = assembly_->sensors()[i].source;
    if (input_ == Input::kPose) {
      subscribers_.push_back(node_handle_.subscribe<geometry_msgs::PoseStamped>(
          topic, depth, [this, i](const geometry_msgs::PoseStamped::ConstPtr& m) { onPose(m, i); },
          ros::VoidConstPtr(), hints));
    } else if (input_ == Input::kTransform) {
      subscribers_.push_back(node_handle_.subscribe<geometry_msgs::TransformStamped>(
          topic, depth,
          [this, i](const geometry_msgs::TransformStamped::ConstPtr& m) { onTransform(m, i); },
          ros::VoidConstPtr(), hints));
    }
  }
  if (input_ == Input::kPoseArray) {
    subscribers_.push_back(node_handle_.subscribe(pose_array_topic_, queue_size,
                                                  &TrackerBridge::onPoseArray, this, hints));
  }
  if (input_ == Input::kTf) {
    buffer_ = std::make_unique<tf2_ros::Buffer>();
    listener_ = std::make_unique<tf2_ros::TransformListener>(*buffer_);
    polled_stamps_.assign(assembly_->sensors().size(), -1.0);
    // Wall time: the driver publishes in real time, and a lock-step simulation's clock waits
    // for the frame that this poll produces.
    poll_timer_ = node_handle_.createWallTimer(ros::WallDuration(1.0 / rate_),
                                               &TrackerBridge::onPollTimer, this);
  }
}

bool TrackerBridge::inTrackerFrame(const std::string& frame_id) {
  if (frame_id.empty() || frame_id == tracker_frame_) return true;
  ++wrong_frame_messages_;
  wrong_frame_ = frame_id;
  wrong_frame_time_ = ros::Time::now();
  ROS_ERROR_THROTTLE(1.0,
                     "tracker bridge: ignoring a reading in frame '%s', not ~tracker_frame '%s' "
                     "(%ld so far)",
                     frame_id.c_str(), tracker_frame_.c_str(), wrong_frame_messages_);
  return false;
}

void TrackerBridge::onPose(const geometry_msgs::PoseStamped::ConstPtr& msg, std::size_t sensor) {
  if (inTrackerFrame(msg->header.frame_id)) add(sensor, readingOf(msg->pose, msg->header.stamp));
}

void TrackerBridge::onTransform(const geometry_msgs::TransformStamped::ConstPtr& msg,
                                std::size_t sensor) {
  if (inTrackerFrame(msg->header.frame_id)) {
    add(sensor, readingOf(msg->transform, msg->header.stamp));
  }
}

void TrackerBridge::onPoseArray(const geometry_msgs::PoseArray::ConstPtr& msg) {
  if (!inTrackerFrame(msg->header.frame_id)) return;
  for (std::size_t i = 0; i < assembly_->sensors().size(); ++i) {
    const std::size_t index = std::stoul(assembly_->sensors()[i].source);
    SensorReading reading;
    reading.stamp = msg->header.stamp.toSec();
    // A shorter array than the configuration: that sensor is missing from this frame.
    reading.position.setConstant(std::numeric_limits<double>::quiet_NaN());
    if (index < msg->poses.size()) reading = readingOf(msg->poses[index], msg->header.stamp);
    add(i, reading);
  }
}

void TrackerBridge::onPollTimer(const ros::WallTimerEvent&) {
  for (std::size_t i = 0; i < assembly_->sensors().size(); ++i) {
    const std::string& frame = assembly_->sensors()[i].source;
    // Never waits: a sensor tf does not have (yet) is missing from the frame.
    if (!buffer_->canTransform(tracker_frame_, frame, ros::Time(0))) continue;
    try {
      const geometry_msgs::TransformStamped t =
          buffer_->lookupTransform(tracker_frame_, frame, ros::Time(0));
      // Polled faster than the driver publishes: a reading seen before is no new reading.
      if (t.header.stamp.toSec() == polled_stamps_[i]) continue;
      polled_stamps_[i] = t.header.stamp.toSec();
      add(i, readingOf(t.transform, t.header.stamp));
    } catch (const tf2::TransformException& e) {
      ROS_WARN_THROTTLE(1.0, "tracker bridge: sensor '%s': %s", frame.c_str(), e.what());
    }
  }
}

void TrackerBridge::add(std::size_t sensor, const SensorReading& reading) {
  for (const StampedTrackerFrame& frame :
       assembly_->add(sensor, reading, ros::Time::now().toSec())) {
    publish(frame);
  }
}

void TrackerBridge::onTimer(const ros::TimerEvent&) {
  const ros::Time now = ros::Time::now();
  if (const auto frame = assembly_->flush(now.toSec())) publish(*frame);
  const double silent = frame_time_.isZero() ? 0.0 : secondsBetween(now, frame_time_);
  const int silence = silent > 10.0 * reading_timeout_ ? 2 : silent > reading_timeout_ ? 1 : 0;
  int invalid = 0;
  for (const bool valid : last_valid_) invalid += valid ? 0 : 1;
  updateDiagnostics(updater_, std::make_tuple(silence, invalid, wrongFrameRecently(now)),
                    &reported_);
}

bool TrackerBridge::wrongFrameRecently(const ros::Time& now) const {
  return !wrong_frame_time_.isZero() && secondsBetween(now, wrong_frame_time_) < 1.0;
}

void TrackerBridge::publish(const StampedTrackerFrame& frame) {
  std_msgs::Header header;
  header.stamp.fromSec(frame.stamp);
  header.frame_id = tracker_frame_;
  tip_publisher_.publish(toMsg(frame.frame, header));
  frame_time_ = ros::Time::now();
  last_valid_ = frame.frame.valid;
  ++frames_;
}

void TrackerBridge::diagnose(diagnostic_updater::DiagnosticStatusWrapper& status) {
  const ros::Time now = ros::Time::now();
  std::string missing;
  for (int i = 0; i < num_segments_ && !last_valid_.empty(); ++i) {
    if (last_valid_[i]) continue;
    missing += (missing.empty() ? "" : ", ") +
               (segment_sensor_[i].empty() ? "segment " + std::to_string(i + 1) + " (no sensor)"
                                           : "'" + segment_sensor_[i] + "'");
  }
  char text[300];
  if (frame_time_.isZero()) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no reading from the driver yet");
  } else if (secondsBetween(now, frame_time_) > reading_timeout_) {
    std::snprintf(text, sizeof(text), "no reading from the driver for %.2f s",
                  secondsBetween(now, frame_time_));
    const bool long_silence = secondsBetween(now, frame_time_) > 10.0 * reading_timeout_;
    status.summary(long_silence ? diagnostic_msgs::DiagnosticStatus::ERROR
                                : diagnostic_msgs::DiagnosticStatus::WARN,
                   text);
  } else if (!missing.empty()) {
    status.summary(diagnostic_msgs::DiagnosticStatus::WARN,
                   "sensors missing in the last frame: " + missing);
  } else {
    status.summary(diagnostic_msgs::DiagnosticStatus::OK, "every sensor tracked");
  }
  if (wrongFrameRecently(now)) {
    status.mergeSummary(diagnostic_msgs::DiagnosticStatus::ERROR,
                        "readings in frame '" + wrong_frame_ + "' ignored");
  }
  status.add("frames sent", frames_);
  status.add("frames with a sensor missing", assembly_->incompleteFrames());
  status.add("invalid readings (missing, out of volume)", assembly_->invalidReadings());
  status.add("late readings dropped", assembly_->lateReadings());
  status.add("time jumps", assembly_->timeJumps());
  status.add("readings in another frame", wrong_frame_messages_);
  status.add("tracker frame", tracker_frame_);
}

}  // namespace ros_glue
}  // namespace continuum_navigation
