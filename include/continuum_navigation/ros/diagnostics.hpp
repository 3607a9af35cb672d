/**
 * @file diagnostics.hpp
 * @brief Diagnostics that keep coming when a node's input stops: published from a timer, and at
 *        once when the node's input faults change.
 */
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>

#include <algorithm>

namespace continuum_navigation {
namespace ros_glue {

/**
 * @brief Period [s] of the timer that watches an input for silence: twice per `timeout` [s], so
 *        a silence shows at most half a timeout late, never faster than the input's own period
 *        `dt` [s] (each wake-up of a ROS timer costs two thread switches), and at least every
 *        0.25 s, so that the diagnostics keep their period.
 */
inline double silenceCheckPeriod(double dt, double timeout) {
  return std::min(std::max(dt, 0.5 * timeout), 0.25);
}

/**
 * @brief Publishes the updater's diagnostics now if `faults` differs from `*reported` (and
 *        remembers it) or the ROS time went back, else when its `diagnostic_period` [s] is due.
 * @param time_went_back the updater's schedule is in the old time line, where it would stay
 *        silent until the clock caught up: publishing now restarts it in the new one.
 * @tparam Faults anything comparable with ==, e.g. an enum or a struct of them.
 */
template <typename Faults>
void updateDiagnostics(diagnostic_updater::Updater& updater, const Faults& faults,
                       Faults* reported, bool time_went_back = false) {
  if (faults == *reported && !time_went_back) {
    updater.update();
  } else {
    *reported = faults;
    updater.force_update();
  }
}

}  // namespace ros_glue
}  // namespace continuum_navigation
