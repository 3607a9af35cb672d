/**
 * @file obstacle_scenario.hpp
 * @brief Closed-loop obstacle-avoidance trials (Sec. IV-B, Fig. 6): true plant (Eq. 6), simulated
 *        EM tracker, multi-stage EKF (Algorithm 1) and the avoidance controller on the ESTIMATED
 *        state (Fig. 2), with spheres moving at constant speed past the body.
 *
 * Every trial: the true state starts at a random value, the estimator at its InitState; the
 * controller is gated (Eq. 15) until the estimate has converged and then drives the tip to a
 * static target. At a random spawn time each obstacle is aimed at a random point of its segment
 * of the TRUE body (the scenario knows the truth, the controller never does): its straight path
 * passes that point with a random lateral miss distance smaller than r_obstacle + body_radius, so
 * a body that did not move would be hit. It starts approach_distance before the closest approach
 * (further back along its path if the body, moved by earlier dodges, is within rho0 of that point,
 * so that it never appears inside the range of influence) and moves at constant velocity
 * (random horizontal direction, random speed). The trial ends settle_time after every obstacle
 * has left again. Metrics are measured on the TRUE body.
 *
 * The evaluator's scenarios obstacle_bottom, obstacle_middle and obstacles_multi are
 * ObstacleScenario; their trials run in the evaluator's one trial loop (trial_loop.hpp).
 */
#pragma once

#include "continuum_navigation/avoidance_controller.hpp"
#include "continuum_navigation/simulation/em_tracker.hpp"
#include "continuum_navigation/estimator_parameters.hpp"
#include "continuum_navigation/simulation/evaluator.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/obstacle.hpp"
#include "continuum_navigation/simulation/plant.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace continuum_navigation {

/// Which segments the obstacles of a trial are aimed at.
enum class ObstacleScenarioKind {
  kBottom,  ///< obstacle_bottom (Fig. 6a): one sphere past segment 1 (index 0)
  kMiddle,  ///< obstacle_middle (Fig. 6b): one sphere past segment 2 (index 1)
  kMulti    ///< obstacles_multi: three spheres at once, one past each of segments 1, 2, 3
};

/// "obstacle_bottom", "obstacle_middle", "obstacles_multi".
const char* scenarioName(ObstacleScenarioKind kind);

/**
 * @brief Ranges of the random trial parameters (group `scenario`). Every trial draws uniformly
 *        within them; see docs/avoidance.md.
 */
struct ObstacleScenarioParameters {
  double initial_state_range = 0.01;      ///< true l_ij uniform in +-range at t = 0 [m]
  double initial_estimate_range = 0.0;    ///< InitState l_ij uniform in +-range [m] (0: straight)
  Eigen::Vector3d target{0.0, 0.0, 0.0};  ///< p_d, world [m]; zero = defaultTarget()
  double obstacle_radius = 0.01;          ///< sphere radius [m] (Sec. IV: 1 cm)
  double spawn_time_min = 8.0;            ///< earliest time an obstacle is aimed and placed [s]
  double spawn_time_max = 12.0;           ///< latest [s]
  double speed_min = 0.01;                ///< obstacle speed [m/s]
  double speed_max = 0.03;                ///< [m/s]
  /// Where on its segment an obstacle is aimed, as backbone fraction xi_i [-], per kind.
  double bottom_fraction_min = 0.65, bottom_fraction_max = 0.95;
  double middle_fraction_min = 0.2, middle_fraction_max = 0.9;
  double top_fraction_min = 0.2, top_fraction_max = 0.8;  ///< obstacles_multi, segment 3
  double miss_max = 0.02;           ///< |lateral miss distance| of the path [m], < r_o + r_body
  double elevation_max = 0.3;       ///< |angle of the path above the horizontal plane| [rad]
  double approach_distance = 0.11;  ///< path length before and after closest approach [m]
  double settle_time = 4.0;         ///< trial continues this long after the last pass [s]
  /// Length of the base axis (from the base, along its z) kept clear of paths [m], in [0, 10]
  /// (0: no rule). A sphere whose centre passes within r_o + r_body of it would touch the body
  /// whatever the tendons do (the backbone's first base_keepout stays within 2 mm of it over
  /// the whole tendon range, test_obstacle_scenario); such a path is turned about the vertical
  /// through its aim point (ObstacleAim::turns).
  double base_keepout = 0.01;
  double target_tolerance = 0.005;  ///< time_to_target: first time |p_tip - p_d| below [m]

  /// @throws std::invalid_argument naming `scenario.<field>`, its value and the allowed range.
  void validate() const;
};

/// The scenarios' static target: tip of the state l = defaultTargetState() [m].
Eigen::Vector3d defaultTarget(const Kinematics& kinematics);
/// A moderately bent reachable configuration, 3 N deviations [m].
Eigen::VectorXd defaultTargetState(const Kinematics& kinematics);

/// How one obstacle of a trial is aimed (drawn at the start, placed at spawn_time).
struct ObstacleAim {
  int segment = 0;          ///< segment index it is aimed at
  double fraction = 0.5;    ///< backbone fraction aimed at [-]
  double spawn_time = 0.0;  ///< [s]
  double speed = 0.0;       ///< [m/s]
  double azimuth = 0.0;     ///< direction of motion about world z [rad]
  double elevation = 0.0;   ///< above the horizontal plane [rad]
  double miss = 0.0;        ///< signed lateral miss distance of the path [m]
  double extension = 0.0;   ///< extra path length before approach_distance, so that the start
                            ///< is outside rho0 of the true body at spawn time [m] (set then)
  int turns = 0;            ///< 30 degree turns of the azimuth that took the path clear of the base
                            ///< (ObstacleScenarioParameters::base_keepout; set at spawn time)
};

/**
 * @brief Places an aimed obstacle relative to the TRUE body at its spawn time: a sphere of
 *        s.obstacle_radius that passes the backbone point aimed at with the aim's miss distance.
 *        It starts s.approach_distance before that point, or further back along its path if the
 *        body (moved by earlier dodges) is within rho0 of there (aim->extension), so that it never
 *        appears inside the range of influence. If its path (from the start to where it is
 *        settle_time after the pass) comes within r_o + body_radius of the first s.base_keepout
 *        of the base axis, the azimuth is turned by 30 degrees until it does not (aim->turns; at
 *        most 11 turns, then the last one is kept).
 * @param index obstacle id suffix ("obstacle_<index>").
 */
Obstacle placeObstacle(ObstacleAim* aim, const ChainState& true_chain,
                       const ObstacleScenarioParameters& s, double rho0, double body_radius,
                       int index);

/// The same relative to the true body of another model (the Cosserat rod: its backbone, not the
/// constant-curvature chain of its tendon lengths).
Obstacle placeObstacle(ObstacleAim* aim, const TrueBody& true_body,
                       const ObstacleScenarioParameters& s, double rho0, double body_radius,
                       int index);

/**
 * @brief The evaluator scenarios obstacle_bottom, obstacle_middle, obstacles_multi (registered in
 *        src/simulation/scenario_<name>.cpp). Parameters: scenario.* of ObstacleScenarioParameters
 *        (target as scenario.target_x/_y/_z) and avoidance.* of AvoidanceParameters (defaults from
 *        config/avoidance.yaml's values), e.g. --set avoidance.eta=0 disables avoidance.
 *
 * Per-trial metrics: collision (0/1), min_clearance [m], final_tip_error [m], time_to_target [s]
 * (NaN if never), gate_open_time [s], gate_open_at_spawn (0/1), limit_steps,
 * escape_search_steps, escape_steps (see AvoidanceDiagnostics), control_steps, duration [s],
 * starts_moved_back (obstacles whose start was moved back out of rho0 of the body),
 * min_clearance_<k> per obstacle. Summary keys added: collisions (count), collision_fraction,
 * min_clearance_p5, min_clearance_min [m], target_not_reached (count),
 * escape_search_step_fraction (escape-search steps over all control steps); final_tip_error_p95 and
 * time_to_target_p50 come from the evaluator's automatic percentiles. Besides the trial loop's
 * time-series columns: gate, escape_searched, escaping (0/1), target_<x|y|z> [m], per obstacle k
 * (aim order; NaN before it is placed) obstacle_<k>_<x|y|z> (centre) [m], obstacle_<k>_clearance
 * (to the TRUE body) [m], obstacle_<k>_rho_hat (the controller's rho on the estimate) [m],
 * obstacle_<k>_psp (the controller's closest PSP), then the backbone samples of the true body,
 * body_<s>_<axis>, and of the estimate, body_hat_<s>_<axis> [m].
 */
class ObstacleScenario : public Scenario {
 public:
  explicit ObstacleScenario(ObstacleScenarioKind kind) : kind_(kind) {}
  void bindParameters(ParameterTable* table) override;
  void validate(const EvaluationConfig& config) const override;
  /// The true state uniform in +-initial_state_range (inside the plant limits), InitState
  /// uniform in +-initial_estimate_range.
  TrialSetup setup(const EvaluationConfig& config, std::mt19937_64* rng) const override;
  /// Draws the aims of the trial's obstacles; the trial places them at their spawn times.
  std::unique_ptr<ScenarioTrial> startTrial(const EvaluationConfig& config,
                                            const Kinematics& kinematics, const TrialSetup& setup,
                                            std::mt19937_64* rng) const override;
  void summarize(const std::vector<TrialResult>& trials, Metrics* summary) const override;

 private:
  ObstacleScenarioKind kind_;
  ObstacleScenarioParameters scenario_;
  AvoidanceParameters avoidance_;
};

}  // namespace continuum_navigation
