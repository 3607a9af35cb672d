/**
 * @file closed_loop_trial.hpp
 * @brief The closed loop of Fig. 2 as an evaluator trial: the avoidance controller drives the
 *        arm on the ESTIMATED state toward the task's target (static, or the moving circle with
 *        its velocity as feed-forward; none in zero mode: u = 0) past obstacles that are either
 *        there from the start (a fixed scenario) or placed at their spawn times relative to the
 *        TRUE body (the random obstacle scenarios). Metrics are measured on the TRUE body.
 */
#pragma once

#include "continuum_navigation/avoidance_parameters.hpp"
#include "continuum_navigation/simulation/evaluator.hpp"
#include "continuum_navigation/simulation/fixed_scenario.hpp"
#include "continuum_navigation/simulation/obstacle_scenario.hpp"

#include <memory>
#include <vector>

namespace continuum_navigation {

/// What one closed-loop trial does, besides its initial states.
struct ClosedLoopTask {
  /// Mode, target, circle and the obstacles present from the start; duration: the trial's
  /// length [s] (random scenarios: 0, they end settle_time after the last pass).
  FixedScenario task;
  std::vector<ObstacleAim> aims;         ///< obstacles placed at their spawn times
  ObstacleScenarioParameters placement;  ///< how aims are placed (approach, settle time, ...)
};

/**
 * @brief A closed-loop trial (one per call of Scenario::startTrial()).
 *
 * Per-trial metrics: collision (0/1), min_clearance [m] (+inf without obstacles),
 * final_tip_error [m] (to the target at the end), time_to_target [s] (first |p_tip - p_d| below
 * placement.target_tolerance; NaN if never), gate_open_time [s], gate_open_at_spawn (0/1),
 * limit_steps, escape_search_steps, escape_steps (AvoidanceDiagnostics), command_reversals
 * (steps whose command turned by more than 120 degrees from the last one, both at least a tenth
 * of the velocity limit on some tendon), control_steps,
 * duration [s], starts_moved_back, paths_turned (aims moved or turned at placement),
 * min_clearance_<k> per obstacle (fixed ones first, then the aims); in circle mode also
 * tracking_rmse [m] (true tip to p_d over the steps with the gate open). Time-series columns:
 * see ObstacleScenario.
 */
std::unique_ptr<ScenarioTrial> makeClosedLoopTrial(const Kinematics& kinematics,
                                                   const AvoidanceParameters& avoidance,
                                                   const TrialSetup& setup, ClosedLoopTask task,
                                                   double dt);

/**
 * @brief Summary keys of closed-loop trials: collisions (count), collision_fraction,
 *        min_clearance_p5, min_clearance_min [m], target_not_reached (count),
 *        escape_search_step_fraction (escape-search steps over all control steps),
 *        command_reversal_step_fraction (command_reversals over all control steps).
 */
void summarizeClosedLoop(const std::vector<TrialResult>& trials, Metrics* summary);

/**
 * @brief A fixed scenario (a file of config/scenarios/) as an evaluator scenario: every trial
 *        starts from its initial state with InitState() = estimator.init_state and runs its task
 *        for its duration; trials differ only in the tracker's noise. Parameters: avoidance.*.
 */
std::unique_ptr<Scenario> makeFixedScenarioEvaluation(const FixedScenario& scenario);

}  // namespace continuum_navigation
