/**
 * @file trial_loop.hpp
 * @brief The one trial loop of every evaluator scenario: simulated plant (Eq. 6), EM tracker
 *        (Eq. 7 + noise) and multi-stage EKF, commanded by the scenario from the ESTIMATED state.
 */
#pragma once

#include "continuum_navigation/simulation/evaluator.hpp"

namespace continuum_navigation {

/**
 * @brief Runs one trial of a scenario.
 *
 * Set-up, all from one generator seeded with input.seed (so a trial depends on its seed only):
 * scenario.setup() draws the initial true state and InitState, scenario.startTrial() the
 * scenario's own randomness, then the tracker's seed is drawn. Then, for ScenarioTrial::steps()
 * samples (re-read every step, so that a trial may lengthen itself):
 *   u = command(ctx); plant.step(u); body.update(x); frame = tracker.measureAt(body sensors);
 *   estimator.step(u, frame); observe(ctx)
 * with ctx.time the time of the state the command acts on before, and of the new state after,
 * and body the true body of plant.model (TrueBody: the constant-curvature chain, or the
 * Cosserat rod); p_i(x) below is its tip i.
 *
 * Per-trial metrics of every scenario (SI units): state_error_max (final max |x_hat - x| over all
 * 3N tendons, with inactive segments at their placeholder), converged (0/1), tip_rmse (RMS over
 * all tips and samples of the Euclidean error |y_hat_i - p_i(x)|, from the first update with all
 * N segments active; NaN if never fully active), time_to_full_activation [s] (+inf if never),
 * impossible_state (0/1: the active estimate ever left [plant.tendon_min, plant.tendon_max]),
 * premature_activations (activations at which an already active segment's max tendon error
 * exceeded convergence_tolerance), activation_time_<i> [s] for segments i = 2..N,
 * final_estimation_error (epsilon of Eq. 15 at the end, measured tips) [m],
 * final_tip_error_max (max over tips of |y_hat_i - p_i(x)| at the end) [m], final_shape_error
 * (TrueBody::shapeError of the final estimate) [m], tip_converged (0/1:
 * final_tip_error_max below convergence_tolerance), rejected_measurements, limit_steps (steps at
 * which a tendon limit stopped the plant), outliers (tracker readings displaced by
 * tracker.outlier_magnitude), gated_measurements and reacquisitions (the estimator's outlier
 * gate), outlier_tip_jump_max (the largest move of an estimated tip in a step whose frame held
 * an outlier, once the estimate has settled: fully active for estimator.activation_window
 * samples) [m]; then ScenarioTrial::finish() adds or replaces its own.
 *
 * Time-series columns of every scenario: t [s], active_segments, estimation_error (epsilon)
 * [m], x_true_<i>_<j>, x_hat_<i>_<j> (MultiStageEkf::fullState()), u_<i>_<j> [m/s],
 * y_meas_<i>_<x|y|z>, y_hat_<i>_<axis>, y_true_<i>_<axis> [m], tip_std_<i> [m]; then the
 * scenario's ScenarioTrial::timeseriesColumns().
 *
 * @param timeseries nullptr unless this trial's time series is wanted.
 * @throws std::invalid_argument on a command of the wrong size; std::logic_error on a scenario
 *         that gives the wrong number of time-series values.
 */
void runTrial(const Scenario& scenario, const TrialInput& input, TrialResult* result,
              Timeseries* timeseries);

}  // namespace continuum_navigation
