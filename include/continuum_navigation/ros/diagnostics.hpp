/**
 * @file diagnostics.hpp
 * @brief Diagnostics that keep coming when a node's input stops: published from a timer, and at
 *        once when the node's input faults change.
 */
#pragma once

#include <diagnostic_updater/diagnostic_updater.h>

namespace continuum_navigation {
namespace ros_glue {

/**
 * @brief Publishes the updater's diagnostics now if `faults` differs from `*reported` (and
 *        remembers it), else when its `diagnostic_period` [s] is due.
 * @tparam Faults anything comparable with ==, e.g. an enum or a struct of them.
 */
template <typename Faults>
void updateDiagnostics(diagnostic_updater::Updater& updater, const Faults& faults,
                       Faults* reported) {
  if (faults == *reported) {
    updater.update();
  } else {
    *reported = faults;
    updater.force_update();
  }
}

}  // namespace ros_glue
}  // namespace continuum_navigation
