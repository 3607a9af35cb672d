/**
 * @file records.hpp
 * @brief The input format of the message-handling fuzz target: a sequence of records, each one
 *        type byte followed by a message serialised as on the wire (ros::serialization).
 *
 * The type byte is taken modulo kRecordTypes, so every byte value names a record. The two reset
 * records carry no message: they start the pipelines anew, cold (n = 1, no target) or warm (all
 * segments estimated, a target set), so that an input can bring its own history.
 */
#pragma once

#include <ros/serialization.h>

#include <cstdint>
#include <vector>

namespace continuum_navigation {
namespace fuzz {

enum class RecordType : std::uint8_t {
  kTipPositions = 0,  ///< continuum_navigation/TipPositions: the estimator's tracker input
  kTendonVelocity,    ///< continuum_navigation/TendonVelocity: the estimator's command input
  kTendonState,       ///< continuum_navigation/TendonState: the controller's estimate input
  kObstacleArray,     ///< continuum_navigation/ObstacleArray: the controller's obstacles
  kTargetState,       ///< continuum_navigation/TargetState: a moving target
  kPointStamped,      ///< geometry_msgs/PointStamped: a static target
  kResetCold,         ///< no message: fresh estimator and controller
  kResetWarm,         ///< no message: all segments estimated at the straight pose, a target
};
constexpr int kRecordTypes = 8;

/// Appends one record (type byte + serialised message) to bytes.
template <typename Message>
void appendRecord(RecordType type, const Message& message, std::vector<std::uint8_t>* bytes) {
  const std::uint32_t length = ros::serialization::serializationLength(message);
  const std::size_t start = bytes->size();
  bytes->resize(start + 1 + length);
  (*bytes)[start] = static_cast<std::uint8_t>(type);
  ros::serialization::OStream stream(bytes->data() + start + 1, length);
  ros::serialization::serialize(stream, message);
}

/// Appends a record without a message (the resets).
inline void appendRecord(RecordType type, std::vector<std::uint8_t>* bytes) {
  bytes->push_back(static_cast<std::uint8_t>(type));
}

}  // namespace fuzz
}  // namespace continuum_navigation
