/**
 * @file topics.hpp
 * @brief Queue sizes shared by the nodes' publishers and subscribers (topic names: docs/ros.md).
 */
#pragma once

#include <cstdint>

namespace continuum_navigation {
namespace ros_glue {

/**
 * @brief Queue of every data stream, per subscriber. In lock step the pipeline runs many times
 *        faster than real time and waits only for its own nodes; a slower observer (rosbag,
 *        a Python monitor or test) then lags behind, and roscpp drops the oldest messages of a
 *        full queue. 10000 messages are 250 s of a 40 Hz stream: an observer may fall far behind
 *        without losing anything.
 */
constexpr std::uint32_t kStreamQueueSize = 10000;

}  // namespace ros_glue
}  // namespace continuum_navigation
