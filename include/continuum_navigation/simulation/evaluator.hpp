/**
 * @file evaluator.hpp
 * @brief Batch evaluation of the estimator (and of anything driven by it) over many random
 *        trials: simulated plant (Eq. 6), EM tracker (Eq. 7 + noise), MultiStageEkf, and a
 *        scenario that commands the plant from the ESTIMATED state. ROS-free; the CLI is
 *        src/tools/evaluate.cpp (`rosrun continuum_navigation evaluate --help`).
 *
 * Determinism: trial i draws everything (initial states, tracker noise, scenario randomness)
 * from trialSeed(seed, i), and trials share no mutable state, so the results depend only on
 * --seed and --trials, never on the number of threads.
 *
 * ## How to add a scenario
 *
 * 1. Create src/simulation/scenario_<name>.cpp (the simulation library globs every source in
 *    src/simulation).
 * 2. Derive from Scenario: setup() draws the initial true state and InitState, startTrial()
 *    returns a ScenarioTrial whose command() is the per-step controller hook (u, 3N [m/s], from
 *    ctx.estimator -- the ESTIMATED state; ctx.true_state is there for metrics only). Every
 *    scenario runs in the one trial loop of trial_loop.hpp,
 *      u = command(ctx); plant.step(u); frame = tracker.measure(x); estimator.step(u, frame);
 *      observe(ctx)
 *    for ScenarioTrial::steps() samples (default config.duration / dt), which fills the
 *    estimation metrics and time-series columns every scenario shares. Use the generator given
 *    to setup() and startTrial() for every random draw.
 * 3. Scenario-specific parameters: bind them in bindParameters() as "scenario.<field>" (or any
 *    other group, e.g. "avoidance.<field>"); they become settable from --config YAML and
 *    --set key=value. Check them in validate(). A YAML key that belongs to another registered
 *    scenario is ignored; an unknown key is an error.
 * 4. Extra per-trial metrics: ScenarioTrial::finish() adds them to
 *    TrialResult::metrics; each becomes a CSV column, and the JSON summary gets
 *    <key>_mean, <key>_p50 and <key>_p95 automatically. Extra summary keys (fractions, pooled
 *    values): override summarize(). Extra time-series columns: timeseriesColumns() and
 *    timeseriesValues().
 * 5. Register it with one line at the end of the file:
 *      CONTINUUM_NAVIGATION_REGISTER_SCENARIO(MyScenario, "my_name", "one-line description");
 *    (the simulation library is a shared library, so every registration runs when it is
 *    loaded; the test
 *    test_evaluator checks that the built-in ones are present).
 */
#pragma once

#include "continuum_navigation/simulation/cosserat_rod.hpp"
#include "continuum_navigation/simulation/em_tracker.hpp"
#include "continuum_navigation/estimator_parameters.hpp"
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/manipulator_parameters.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/simulation/parameter_table.hpp"
#include "continuum_navigation/simulation/plant.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace continuum_navigation {

class TrueBody;

/// Everything shared by the trials of one evaluation (read-only while trials run).
struct EvaluationConfig {
  ManipulatorParameters manipulator;
  PlantParameters plant;
  CosseratRodParameters cosserat;  ///< the true body with plant.model: cosserat
  TrackerParameters tracker;  ///< its seed is replaced per trial
  EstimatorParameters estimator;
  double duration = 10.0;  ///< scenario.duration: simulated time per trial [s], (0, 1e5]
  /// scenario.convergence_tolerance: a trial converged if max |x_hat - x| over all tendons is
  /// below this at the end [m] (2 mm), > 0.
  double convergence_tolerance = 2e-3;
  /// scenario.estimator_input: what the estimator's prediction (Eq. 6) integrates, as the pose
  /// estimator node's ~input: "command" (the commanded rates, the paper) or "measured_state"
  /// (the rates the actuators achieved, as encoders give them: zero at a stop the plant holds).
  std::string estimator_input = "command";

  /// Binds manipulator.*, plant.*, cosserat.*, tracker.* (not seed), estimator.*,
  /// scenario.duration, scenario.convergence_tolerance and scenario.estimator_input. The struct
  /// must outlive the table.
  void bind(ParameterTable* table);
  /// @throws std::invalid_argument naming the first parameter out of range.
  void validate() const;
};

/// Named values in insertion order: JSON keys and CSV columns. Non-finite values print as null.
class Metrics {
 public:
  void set(const std::string& key, double value);  ///< adds or replaces
  bool has(const std::string& key) const;
  /// @throws std::out_of_range for an unknown key.
  double get(const std::string& key) const;
  const std::vector<std::pair<std::string, double>>& entries() const { return entries_; }

 private:
  std::vector<std::pair<std::string, double>> entries_;
};

/// One trial's time series: a header and one row per step.
struct Timeseries {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};

/// What a scenario sees at a step (after the estimator processed the step's frame).
struct StepContext {
  int step = 0;       ///< samples done, k
  double time = 0.0;  ///< k dt [s]
  const Kinematics* kinematics = nullptr;
  const EvaluationConfig* config = nullptr;
  const MultiStageEkf* estimator = nullptr;     ///< the estimate a controller must use
  const Eigen::VectorXd* true_state = nullptr;  ///< 3N [m]: for metrics only, never for control
  /// The true body at true_state (the chain or the Cosserat rod): for metrics and for placing
  /// obstacles relative to it, never for control. nullptr outside the evaluator's trial loop.
  const TrueBody* true_body = nullptr;
  const TrackerFrame* frame = nullptr;          ///< latest frame; nullptr before the first
};

/// State of one trial of a scenario (used by one thread only).
class ScenarioTrial {
 public:
  virtual ~ScenarioTrial() = default;
  /// Controller hook: command u_k, 3N [m/s], from the ESTIMATED state in ctx.estimator.
  virtual Eigen::VectorXd command(const StepContext& ctx) = 0;
  /// Called after the plant, tracker and estimator advanced (for scenario metrics).
  virtual void observe(const StepContext& ctx) { (void)ctx; }
  /// Adds the scenario's per-trial metrics at the end of the trial.
  virtual void finish(const StepContext& ctx, Metrics* metrics) {
    (void)ctx;
    (void)metrics;
  }
  /// Number of samples of the trial, asked before every step (so that a trial can lengthen
  /// itself, e.g. until its obstacles have passed); default config.duration / plant.dt, >= 1.
  virtual long steps(const StepContext& ctx) const;
  /// Names of extra time-series columns (asked once) and their values at every step.
  virtual std::vector<std::string> timeseriesColumns() const { return {}; }
  virtual void timeseriesValues(const StepContext& ctx, std::vector<double>* values) const {
    (void)ctx;
    (void)values;
  }
};

/// Initial conditions of one trial.
struct TrialSetup {
  Eigen::VectorXd true_state;        ///< 3N initial true tendon deviations [m]
  Eigen::VectorXd initial_estimate;  ///< 3N InitState() of the estimator [m]
};

/// Input of one trial.
struct TrialInput {
  int index = 0;           ///< trial index in [first_trial, first_trial + trials)
  std::uint64_t seed = 0;  ///< trialSeed(evaluation seed, index): the only source of randomness
  const Kinematics* kinematics = nullptr;
  const EvaluationConfig* config = nullptr;
};

/// Outcome of one trial.
struct TrialResult {
  int index = 0;
  std::uint64_t seed = 0;
  Metrics metrics;  ///< estimation metrics of the trial loop (runTrial()) and the scenario's
  /// Pooled tip-error accumulators for the summary's tip_rmse (after full activation).
  double tip_squared_error_sum = 0.0;  ///< sum over samples and tips of |y_hat_i - p_i(x)|^2 [m^2]
  long tip_error_samples = 0;          ///< number of (sample, tip) pairs in the sum
  /// The plant found no equilibrium during the trial (RodSolveError, plant.model: cosserat): the
  /// trial stopped there; its metrics are left out of the summary and it is counted in
  /// plant_failed_trials.
  bool plant_failed = false;
  std::string plant_error;  ///< what the plant said, when plant_failed
};

class Scenario {
 public:
  virtual ~Scenario() = default;
  /// Binds the scenario's own parameters (see the file comment). The scenario outlives the table.
  virtual void bindParameters(ParameterTable* table) { (void)table; }
  /// @throws std::invalid_argument naming the first scenario parameter out of range.
  virtual void validate(const EvaluationConfig& config) const { (void)config; }
  /// Initial true state and InitState of a trial (default: both 0).
  virtual TrialSetup setup(const EvaluationConfig& config, std::mt19937_64* rng) const;
  /// Per-trial state for the trial loop (trial_loop.hpp); rng: the trial's generator, after
  /// setup() drew from it.
  virtual std::unique_ptr<ScenarioTrial> startTrial(const EvaluationConfig& config,
                                                    const Kinematics& kinematics,
                                                    const TrialSetup& setup,
                                                    std::mt19937_64* rng) const;
  /// Extra summary keys over all trials (after the standard ones and the automatic
  /// <key>_mean/_p50/_p95 of extra per-trial metrics).
  virtual void summarize(const std::vector<TrialResult>& trials, Metrics* summary) const {
    (void)trials;
    (void)summary;
  }
};

/**
 * @brief Uniform random initial conditions, shared by scenarios that want them
 *        (scenario.initial_state_range, scenario.initial_estimate_range).
 */
struct UniformStart {
  double initial_state_range = 0.02;     ///< true l_ij uniform in +-range [m] (20 mm)
  double initial_estimate_range = 0.02;  ///< InitState l_ij uniform in +-range [m]

  void bind(ParameterTable* table);
  /// Both ranges >= 0; the true state inside the plant limits, the estimate inside its bound.
  void validate(const EvaluationConfig& config) const;
  /// Draws the true state, then the initial estimate, from rng.
  TrialSetup draw(const EvaluationConfig& config, std::mt19937_64* rng) const;
};

/// Factory of a registered scenario.
using ScenarioFactory = std::function<std::unique_ptr<Scenario>()>;

/// Registers a scenario under name; returns true (for static initialisation).
/// @throws std::logic_error if the name is taken.
bool registerScenario(const std::string& name, const std::string& description,
                      ScenarioFactory factory);
/// Registered names, sorted.
std::vector<std::string> registeredScenarios();
/// @throws std::invalid_argument listing the registered names if name is unknown.
std::unique_ptr<Scenario> makeScenario(const std::string& name);
std::string scenarioDescription(const std::string& name);

#define CONTINUUM_NAVIGATION_REGISTER_SCENARIO(Type, name, description)             \
  namespace {                                                                       \
  const bool registered_scenario_##Type = ::continuum_navigation::registerScenario( \
      name, description,                                                            \
      [] { return std::unique_ptr<::continuum_navigation::Scenario>(new Type); });  \
  }

/// Estimator label used by --estimator and the JSON key `estimator`:
/// staged (filtered_residual), paper (single_sample), standard (all_segments).
std::string estimatorLabel(ActivationCriterion criterion);
/// Inverse of estimatorLabel(); also accepts the criterion names of estimator.activation.
ActivationCriterion estimatorFromLabel(const std::string& label);

/// Seed of trial index (splitmix64 of both), independent of threads and of the other trials.
std::uint64_t trialSeed(std::uint64_t seed, int index);

struct EvaluationOptions {
  std::string scenario_name;  ///< for the JSON key `scenario`
  int trials = 100;           ///< [1, 10^7]
  /// Index of the first trial: trials first_trial .. first_trial + trials - 1 run, each with
  /// trialSeed(seed, index), so one trial of a large run can be rerun alone. [0, 10^7]
  int first_trial = 0;
  std::uint64_t seed = 1;
  int threads = 0;            ///< 0 = all hardware threads
  int timeseries_trial = -1;  ///< index of the trial whose time series is recorded; -1 = none
  /// Called from the calling thread about every 0.1 s and at the end: (done, total).
  std::function<void(int, int)> progress;
};

struct EvaluationResult {
  std::string scenario;
  std::string estimator;
  Metrics summary;  ///< JSON keys besides scenario and estimator
  std::vector<TrialResult> trials;
  Timeseries timeseries;  ///< empty unless options.timeseries_trial >= 0
};

/**
 * @brief Runs options.trials trials on options.threads threads and summarises them.
 *
 * Summary keys: trials, converged_fraction, state_error_max_p50, state_error_max_p95, tip_rmse
 * (pooled over trials, all tips, after full activation) [m], time_to_full_activation_p50 [s],
 * impossible_state_fraction, premature_activation_fraction (trials with at least one),
 * tip_converged_fraction, wrong_state_converged_tip_fraction (tips converged, state not),
 * fully_active_fraction, wall_time_s, seed, duration_s, threads; for every other per-trial
 * metric <key>_mean, <key>_p50, <key>_p95; then Scenario::summarize(). Standard keys whose
 * per-trial metric a scenario does not produce are left out.
 * @throws std::invalid_argument on invalid parameters or options (before any trial runs).
 */
EvaluationResult runEvaluation(const Scenario& scenario, const EvaluationConfig& config,
                               const EvaluationOptions& options);

/// Linear-interpolation quantile (q in [0, 1]) of values; +inf sorts last; NaN entries are
/// skipped; NaN if no entry is left.
double sampleQuantile(std::vector<double> values, double q);

void writeJson(const EvaluationResult& result, std::ostream& out);
/// Header: trial, seed, then every per-trial metric.
void writeCsv(const EvaluationResult& result, std::ostream& out);
void writeTimeseries(const Timeseries& timeseries, std::ostream& out);
/// Human-readable summary table.
void printSummary(const EvaluationResult& result, std::ostream& out);

}  // namespace continuum_navigation
