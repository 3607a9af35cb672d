/**
 * @file parameters.hpp
 * @brief Loading the core parameter structs from the ROS parameter server.
 *
 * Every struct field is read from the node's private namespace as `~group/field` (for example
 * `~manipulator/segment_length`), which is what `<rosparam file="config/manipulator.yaml"/>`
 * inside a `<node>` tag produces from the same YAML files the ROS-free evaluator reads. A missing
 * parameter keeps the struct's in-class default (Table I). Every value is echoed once at start.
 * A parameter of the wrong type, or one that the struct's validate() rejects, becomes one
 * ParameterError that names the ROS parameter, its value and the allowed range.
 */
#pragma once

#include "continuum_navigation/simulation/cosserat_rod.hpp"
#include "continuum_navigation/simulation/em_tracker.hpp"
#include "continuum_navigation/estimator_parameters.hpp"
#include "continuum_navigation/following_check.hpp"
#include "continuum_navigation/manipulator_parameters.hpp"
#include "continuum_navigation/simulation/plant.hpp"
#include "continuum_navigation/potential_field.hpp"

#include <ros/node_handle.h>
#include <xmlrpcpp/XmlRpcValue.h>
#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

/// A parameter that is missing a required value, has the wrong type or is out of range.
class ParameterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/**
 * @brief Reads `group/field` parameters from one node handle, echoing each value once.
 */
class ParameterReader {
 public:
  /// @param node_handle usually the private handle ("~") of the node.
  explicit ParameterReader(const ros::NodeHandle& node_handle);

  /// Each get() leaves *value untouched when the parameter is absent (the struct default).
  /// @throws ParameterError if the parameter exists with an incompatible type.
  void get(const std::string& name, double* value) const;
  void get(const std::string& name, int* value) const;
  void get(const std::string& name, bool* value) const;
  void get(const std::string& name, std::string* value) const;
  /// Non-negative integer (seeds); rosparam integers are 32-bit.
  void get(const std::string& name, std::uint64_t* value) const;
  void get(const std::string& name, std::vector<double>* value) const;
  /// A list of exactly three numbers, e.g. a position [m].
  void get(const std::string& name, Eigen::Vector3d* value) const;

  /// The raw value, for structured parameters; @return false if absent (nothing echoed).
  bool getRaw(const std::string& name, XmlRpc::XmlRpcValue* value) const;

  /// Resolved name for messages, e.g. "/plant_simulator/manipulator/segment_length".
  std::string resolve(const std::string& name) const;

  /// Marks a private parameter as known that another part of the node reads itself (e.g.
  /// `diagnostic_period`, read by diagnostic_updater).
  void declare(const std::string& name) const;

  /**
   * @brief Refuses the private parameters that no get()/getRaw()/declare() asked for, as the
   *        YAML loader refuses unknown keys: a misspelt `~avoidance/etaa` would otherwise be
   *        ignored silently. Call once every parameter has been read.
   * @throws ParameterError naming every unknown parameter (with the closest known name).
   */
  void refuseUnknown() const;

 private:
  ros::NodeHandle node_handle_;
  mutable std::set<std::string> asked_;  // resolved names of every parameter asked for
};

/**
 * @brief Runs a struct's validate() and turns its std::invalid_argument into a ParameterError
 *        whose text names the ROS parameter (`group.field` becomes `~group/field`).
 */
void validateParameters(const ParameterReader& reader, const std::function<void()>& validate);

/// Rewrites the dotted core name (`'group.field'`, or `group.field` at the start) of a validation
/// message into the resolved ROS name, keeping value and range; exposed for tests.
std::string rosParameterMessage(const ParameterReader& reader, const std::string& core_message);

/// Rewrites a core message naming an entry of a list parameter (`'list[i].field'`, quoted or
/// not) into the resolved ROS name (`/node/list[i]/field`), keeping the rest.
std::string listEntryMessage(const ParameterReader& reader, const std::string& list,
                             const std::string& core_message);

/// An int or double inside a structured parameter (read with getRaw) as a double.
/// @param name the value's resolved name, for the message. @throws ParameterError otherwise.
double numberValue(XmlRpc::XmlRpcValue& value, const std::string& name);

/// A parameter value as a user would write it in YAML (strings quoted), for messages.
std::string valueText(const XmlRpc::XmlRpcValue& value);
/// A parameter value as exact YAML flow text (doubles to 17 digits), for the YAML parsers.
std::string yamlText(const XmlRpc::XmlRpcValue& value);

/// A dotted core key (`group.field`, `obstacles[0].velocity`) as a ROS parameter path
/// (`group/field`, `obstacles[0]/velocity`).
std::string rosParameterPath(const std::string& key);

/**
 * @brief Queue depth of the node's data streams, `~queue_size` [messages], in [1, 100000].
 *        Default 1: the newest message wins, so a late node works on current data instead of a
 *        backlog. The launch files set a deep queue in lock step, where every message counts
 *        and a slower observer (rosbag, a monitor) may fall far behind.
 * @throws ParameterError out of range.
 */
std::uint32_t loadQueueSize(const ParameterReader& reader);

/// Loaders: read every field, then validate. @throws ParameterError.
ManipulatorParameters loadManipulatorParameters(const ParameterReader& reader);
PlantParameters loadPlantParameters(const ParameterReader& reader, double segment_length);
CosseratRodParameters loadCosseratRodParameters(const ParameterReader& reader);
TrackerParameters loadTrackerParameters(const ParameterReader& reader);
/// Also checks estimator.init_state against segment_length [m].
EstimatorParameters loadEstimatorParameters(const ParameterReader& reader, double segment_length);
AvoidanceParameters loadAvoidanceParameters(const ParameterReader& reader);
/// The pose estimator's commanded-vs-observed check, `~following_check/<field>`.
FollowingCheckParameters loadFollowingCheckParameters(const ParameterReader& reader);

}  // namespace ros_glue
}  // namespace continuum_navigation
