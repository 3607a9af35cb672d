/**
 * @file live_tuning.hpp
 * @brief dynamic_reconfigure for the live fields of a parameter struct (S::visitLiveFields),
 *        built from the struct itself: no .cfg file, so the names, the defaults (Table I) and the
 *        validation stay where the struct keeps them (docs/live_tuning.md).
 *
 * The node offers the standard interface under its private namespace: the service
 * `~set_parameters` (dynamic_reconfigure/Reconfigure) and the latched topics
 * `~parameter_descriptions` and `~parameter_updates`, so that `dynparam` and rqt_reconfigure
 * work. A request is applied as a whole or not at all: the node validates it as at start-up
 * (the struct's validate() and the component's own checks), and a refused request leaves every
 * value as it was, is logged with the reason and is counted in the diagnostics. The values in
 * force are written back to `~<group>/<field>` on the parameter server, so that `rosparam get`
 * and a restarted node see them.
 */
#pragma once

#include "continuum_navigation/parameter_fields.hpp"

#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <dynamic_reconfigure/Config.h>
#include <dynamic_reconfigure/ConfigDescription.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <ros/ros.h>

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

/// Calls a FieldVisitor with the fields of one parameter struct.
using FieldVisit = std::function<void(FieldVisitor&)>;

/// The descriptions of the fields `running` visits (types, defaults from `defaults`, limits of
/// their types: the ranges are checked on a request, by the struct's validate()).
dynamic_reconfigure::ConfigDescription describeFields(const std::string& group,
                                                      const FieldVisit& running,
                                                      const FieldVisit& defaults);
/// The values of the fields `visit` sees, as a dynamic_reconfigure Config.
dynamic_reconfigure::Config fieldConfig(const std::string& group, const FieldVisit& visit);
/**
 * @brief Sets the fields `visit` sees from the values a request names (a double field also
 *        takes an int).
 * @return the names set.
 * @throws std::invalid_argument naming `<group>.<field>` on a value of the wrong type or an int
 *         out of range, and naming the live fields on a name that is not one of them (a start-up
 *         field, a misspelling).
 */
std::vector<std::string> setFields(const dynamic_reconfigure::Config& request,
                                   const std::string& group, const FieldVisit& visit);
/// Writes the fields `visit` sees to `<group>/<field>` under the node handle.
void writeFields(const ros::NodeHandle& node_handle, const std::string& group,
                 const FieldVisit& visit);

/**
 * @brief The dynamic_reconfigure server of one parameter struct S (kGroup, visitLiveFields,
 *        visitFields). Single-threaded: the request is served in the node's spin, between two
 *        messages, so a change takes effect at the next message.
 */
template <typename S>
class LiveTuning {
 public:
  /// Validates and applies a requested struct; throws std::invalid_argument to refuse it, and
  /// then must have changed nothing.
  using Apply = std::function<void(const S&)>;

  /// @param running the values in force (as loaded at start-up).
  LiveTuning(ros::NodeHandle private_node_handle, const S& running, Apply apply)
      : node_handle_(std::move(private_node_handle)), running_(running), apply_(std::move(apply)) {
    S defaults;
    descriptions_ = node_handle_.advertise<dynamic_reconfigure::ConfigDescription>(
        "parameter_descriptions", 1, true);
    updates_ = node_handle_.advertise<dynamic_reconfigure::Config>("parameter_updates", 1, true);
    descriptions_.publish(describeFields(S::kGroup, live(&running_), live(&defaults)));
    updates_.publish(fieldConfig(S::kGroup, live(&running_)));
    service_ = node_handle_.advertiseService("set_parameters", &LiveTuning::onRequest, this);
  }

  const S& running() const { return running_; }
  std::uint64_t changes() const { return changes_; }    ///< requests applied [-]
  std::uint64_t refusals() const { return refusals_; }  ///< requests refused [-]
  /// Why the last refused request was refused ("" before the first).
  const std::string& lastRefusal() const { return last_refusal_; }
  /// The counts and the last refusal as diagnostic values.
  void report(diagnostic_updater::DiagnosticStatusWrapper& status) const {
    status.add("live tuning changes", changes_);
    status.add("live tuning refusals", refusals_);
    status.add("last refused live tuning", last_refusal_);
  }

 private:
  static FieldVisit live(S* s) {
    return [s](FieldVisitor& v) { s->visitLiveFields(v); };
  }

  bool onRequest(dynamic_reconfigure::Reconfigure::Request& request,
                 dynamic_reconfigure::Reconfigure::Response& response) {
    S candidate = running_;
    try {
      const std::vector<std::string> names = setFields(request.config, S::kGroup, live(&candidate));
      apply_(candidate);
      running_ = candidate;
      ++changes_;
      writeFields(node_handle_, S::kGroup, live(&running_));
      updates_.publish(fieldConfig(S::kGroup, live(&running_)));
      logChange(names);
    } catch (const std::exception& e) {
      ++refusals_;
      last_refusal_ = e.what();
      ROS_ERROR("live tuning: change refused, every value stays as it was: %s", e.what());
    }
    response.config = fieldConfig(S::kGroup, live(&running_));
    return true;
  }

  void logChange(const std::vector<std::string>& names) {
    const auto texts = fieldTexts(live(&running_));
    std::string changed;
    for (const std::string& name : names) {
      changed += (changed.empty() ? "" : ", ") + std::string(S::kGroup) + "." + name + " = " +
                 texts.at(name);
    }
    ROS_INFO("live tuning: %s", changed.empty() ? "no field named" : changed.c_str());
  }

  ros::NodeHandle node_handle_;
  S running_;
  Apply apply_;
  ros::Publisher descriptions_;
  ros::Publisher updates_;
  ros::ServiceServer service_;
  std::uint64_t changes_ = 0;
  std::uint64_t refusals_ = 0;
  std::string last_refusal_;
};

}  // namespace ros_glue
}  // namespace continuum_navigation
