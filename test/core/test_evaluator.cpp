// Batch evaluator: registry, parameters, determinism across thread counts, outputs, and the
// estimation goals on a small trial count (the full 1000-trial figures are in docs/estimation.md).
#include "continuum_navigation/simulation/evaluator.hpp"
#include "zero_input_batch.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

using namespace continuum_navigation;

namespace {
EvaluationResult run(const std::string& scenario_name, ActivationCriterion criterion, int trials,
                     int threads = 0, int timeseries_trial = -1, std::uint64_t seed = 1) {
  std::unique_ptr<Scenario> scenario = makeScenario(scenario_name);
  EvaluationConfig config;
  ParameterTable table;
  config.bind(&table);
  scenario->bindParameters(&table);
  config.estimator.activation = criterion;
  EvaluationOptions options;
  options.scenario_name = scenario_name;
  options.trials = trials;
  options.seed = seed;
  options.threads = threads;
  options.timeseries_trial = timeseries_trial;
  return runEvaluation(*scenario, config, options);
}

std::string csv(const EvaluationResult& r) {
  std::ostringstream os;
  writeCsv(r, os);
  return os.str();
}
}  // namespace

TEST(Evaluator, BuiltInScenariosAreRegistered) {
  const std::vector<std::string> names = registeredScenarios();
  EXPECT_NE(std::find(names.begin(), names.end(), "zero_input"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "circle"), names.end());
  EXPECT_FALSE(scenarioDescription("circle").empty());
  try {
    makeScenario("no_such_scenario");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("zero_input"), std::string::npos);
  }
}

TEST(Evaluator, ResultsDependOnlyOnTheSeedNotOnThreads) {
  const EvaluationResult one = run("zero_input", ActivationCriterion::kFilteredResidual, 6, 1);
  const EvaluationResult two = run("zero_input", ActivationCriterion::kFilteredResidual, 6, 2);
  EXPECT_EQ(csv(one), csv(two));
  const EvaluationResult other =
      run("zero_input", ActivationCriterion::kFilteredResidual, 6, 2, -1, 2);
  EXPECT_NE(csv(one), csv(other));
  EXPECT_NE(trialSeed(1, 0), trialSeed(1, 1));
  EXPECT_NE(trialSeed(1, 0), trialSeed(2, 0));
}

TEST(Evaluator, ATrialRerunAloneFromItsIndexRepeatsItsResult) {
  const EvaluationResult all = run("circle", ActivationCriterion::kFilteredResidual, 4, 2);
  std::unique_ptr<Scenario> scenario = makeScenario("circle");
  EvaluationConfig config;
  ParameterTable table;
  config.bind(&table);
  scenario->bindParameters(&table);
  config.estimator.activation = ActivationCriterion::kFilteredResidual;
  EvaluationOptions options;
  options.trials = 1;
  options.first_trial = 2;
  options.timeseries_trial = 2;
  const EvaluationResult alone = runEvaluation(*scenario, config, options);
  ASSERT_EQ(alone.trials.size(), 1u);
  EXPECT_EQ(alone.trials[0].index, 2);
  EXPECT_EQ(alone.trials[0].seed, all.trials[2].seed);
  EXPECT_NE(alone.trials[0].seed, all.trials[0].seed);
  for (const auto& [key, value] : all.trials[2].metrics.entries()) {
    const double again = alone.trials[0].metrics.get(key);
    EXPECT_TRUE(again == value || (std::isnan(again) && std::isnan(value))) << key;
  }
  EXPECT_FALSE(alone.timeseries.rows.empty());
  options.timeseries_trial = 0;  // not among the trials run
  EXPECT_THROW(runEvaluation(*scenario, config, options), std::invalid_argument);
}

TEST(Evaluator, StagedMeetsTheZeroInputGoals) {
  const EvaluationResult r = run("zero_input", ActivationCriterion::kFilteredResidual, 100);
  EXPECT_GE(r.summary.get("converged_fraction"), 0.99);
  EXPECT_LE(r.summary.get("tip_rmse"), 1.5e-3);  // >= 3x below the 5 mm sensor noise
  EXPECT_EQ(r.summary.get("fully_active_fraction"), 1.0);
  EXPECT_LT(r.summary.get("time_to_full_activation_p50"), 5.0);
  EXPECT_EQ(r.estimator, "staged");
}

TEST(Evaluator, StandardEkfEndsInWrongStatesOften) {
  // Sec. IV-A: all segments from the start often converge to a wrong or impossible state.
  const EvaluationResult r = run("zero_input", ActivationCriterion::kAllSegments, 50);
  EXPECT_LT(r.summary.get("converged_fraction"), 0.9);
  EXPECT_GT(r.summary.get("impossible_state_fraction"), 0.2);
  EXPECT_EQ(r.summary.get("time_to_full_activation_p50"), 0.0);
  EXPECT_EQ(r.estimator, "standard");
}

TEST(Evaluator, PaperCriterionFiresPrematurely) {
  const EvaluationResult paper = run("zero_input", ActivationCriterion::kSingleSample, 30);
  const EvaluationResult staged = run("zero_input", ActivationCriterion::kFilteredResidual, 30);
  EXPECT_GT(paper.summary.get("premature_activation_fraction"), 0.8);
  EXPECT_LT(staged.summary.get("premature_activation_fraction"),
            paper.summary.get("premature_activation_fraction"));
}

TEST(Evaluator, CircleMeetsTheTrackingGoal) {
  const EvaluationResult r = run("circle", ActivationCriterion::kFilteredResidual, 20, 0, 0);
  EXPECT_EQ(r.summary.get("tracked_fraction"), 1.0);
  EXPECT_LE(r.summary.get("tip_rmse_tracking"), 2e-3);
  EXPECT_LT(r.summary.get("tracking_rmse"), 5e-3);
  // The time series holds the scenario's extra columns.
  const Timeseries& ts = r.timeseries;
  ASSERT_FALSE(ts.rows.empty());
  EXPECT_EQ(ts.rows.size(), 400u);
  EXPECT_EQ(ts.columns.back(), "p_d_z");
  for (const auto& row : ts.rows) ASSERT_EQ(row.size(), ts.columns.size());
}

TEST(Evaluator, JsonHasTheDocumentedKeys) {
  const EvaluationResult r = run("zero_input", ActivationCriterion::kFilteredResidual, 3);
  std::ostringstream os;
  writeJson(r, os);
  for (const char* key :
       {"\"scenario\": \"zero_input\"", "\"estimator\": \"staged\"", "\"trials\": 3",
        "\"converged_fraction\"", "\"state_error_max_p50\"", "\"state_error_max_p95\"",
        "\"tip_rmse\"", "\"time_to_full_activation_p50\"", "\"impossible_state_fraction\"",
        "\"wall_time_s\""}) {
    EXPECT_NE(os.str().find(key), std::string::npos) << key;
  }
  EXPECT_EQ(os.str().find("nan"), std::string::npos);
  EXPECT_EQ(csv(r).substr(0, 26), "trial,seed,state_error_max");
}

TEST(Evaluator, ReportsTheNeesOfStateAndTipsWithTheirChiSquareBands) {
  const EvaluationResult r = run("zero_input", ActivationCriterion::kFilteredResidual, 100);
  // The mean of 100 chi^2(9) values is chi^2(900) / 100; its 2.5 % and 97.5 % quantiles
  // (tables, or k + z sqrt(2 k) + 2 (z^2 - 1) / 3): [8.187, 9.851]; for a tip, chi^2(300) / 100:
  // [2.539, 3.499].
  EXPECT_NEAR(r.summary.get("nees_state_band_lo"), 8.187, 0.005);
  EXPECT_NEAR(r.summary.get("nees_state_band_hi"), 9.851, 0.005);
  EXPECT_NEAR(r.summary.get("nees_tip_band_lo"), 2.539, 0.005);
  EXPECT_NEAR(r.summary.get("nees_tip_band_hi"), 3.499, 0.005);
  // Measured: the covariance at the end is conservative (NEES below the band), never
  // overconfident (docs/estimation.md).
  EXPECT_GT(r.summary.get("nees_state_mean"), 0.0);
  EXPECT_LT(r.summary.get("nees_state_mean"), r.summary.get("nees_state_band_hi"));
  for (const char* tip : {"nees_tip_1_mean", "nees_tip_2_mean", "nees_tip_3_mean"}) {
    EXPECT_LT(r.summary.get(tip), r.summary.get("nees_tip_band_hi")) << tip;
  }
}

TEST(Evaluator, TheCovarianceIsHonestWhereThePlantHasTheNoiseQDescribes) {
  // The plant walks randomly with variance Q per sample, as the filter's model says: the mean
  // NEES of state and tips lies in its 95 % band. On the exact plant of Eq. 6 (no walk) the
  // filter's Q still widens P: conservative, below the band.
  const auto batch = [](double walk) {
    return test::zeroInputBatch(300, [&](EvaluationConfig* config, ParameterTable*) {
      config->plant.process_noise = walk;
    });
  };
  const EvaluationResult honest = batch(EstimatorParameters{}.process_noise);
  const double lo = honest.summary.get("nees_state_band_lo");
  const double hi = honest.summary.get("nees_state_band_hi");
  EXPECT_GT(honest.summary.get("nees_state_mean"), lo);
  EXPECT_LT(honest.summary.get("nees_state_mean"), hi);
  for (const char* tip : {"nees_tip_1_mean", "nees_tip_2_mean", "nees_tip_3_mean"}) {
    EXPECT_GT(honest.summary.get(tip), honest.summary.get("nees_tip_band_lo")) << tip;
    EXPECT_LT(honest.summary.get(tip), honest.summary.get("nees_tip_band_hi")) << tip;
  }
  EXPECT_GE(honest.summary.get("converged_fraction"), 0.99);
  EXPECT_LT(batch(0.0).summary.get("nees_state_mean"), lo);
}

TEST(TrialLoop, EveryScenarioWritesTheSharedColumnsFirst) {
  std::vector<std::string> shared;
  for (const std::string& name : registeredScenarios()) {
    const EvaluationResult r =
        run(name, ActivationCriterion::kFilteredResidual, 1, 1, /*timeseries_trial=*/0);
    const std::vector<std::string>& c = r.timeseries.columns;
    ASSERT_FALSE(r.timeseries.rows.empty()) << name;
    // t, active_segments, estimation_error, 9 x 3 state/command columns, 9 x 3 tip columns, 3 tip
    // standard deviations for N = 3.
    ASSERT_GE(c.size(), 3u + 27u + 27u + 3u) << name;
    const std::vector<std::string> head(c.begin(), c.begin() + 60);
    if (shared.empty()) shared = head;
    EXPECT_EQ(head, shared) << name;
    EXPECT_EQ(head.front(), "t") << name;
    EXPECT_EQ(head.back(), "tip_std_3") << name;
    EXPECT_TRUE(r.trials[0].metrics.has("state_error_max")) << name;
  }
}

TEST(Evaluator, RejectsBadOptionsBeforeRunning) {
  std::unique_ptr<Scenario> scenario = makeScenario("zero_input");
  EvaluationConfig config;
  EvaluationOptions options;
  options.trials = 0;
  EXPECT_THROW(runEvaluation(*scenario, config, options), std::invalid_argument);
  options.trials = 2;
  config.duration = -1.0;
  EXPECT_THROW(runEvaluation(*scenario, config, options), std::invalid_argument);
  config.duration = 1.0;
  config.tracker.noise_stddev = -1.0;
  EXPECT_THROW(runEvaluation(*scenario, config, options), std::invalid_argument);
}

TEST(Evaluator, AMeasuredStateInputGivesThePredictionWhatThePlantDid) {
  // A plant that walks (plant.process_noise) moves without being commanded: the commanded input
  // never sees the walk, the actuators' measured rates do, so the estimate (Q of Table I)
  // follows it.
  auto state_error = [](const std::string& input) {
    std::unique_ptr<Scenario> scenario = makeScenario("zero_input");
    EvaluationConfig config;
    config.plant.process_noise = 1e-8;
    config.estimator_input = input;
    EvaluationOptions options;
    options.trials = 8;
    return runEvaluation(*scenario, config, options).summary.get("state_error_max_p50");
  };
  const double commanded = state_error("command");
  const double measured = state_error("measured_state");
  EXPECT_LT(measured, 0.5 * commanded);
  RecordProperty("state_error_commanded_mm", std::to_string(1e3 * commanded));
  RecordProperty("state_error_measured_mm", std::to_string(1e3 * measured));
  std::unique_ptr<Scenario> scenario = makeScenario("zero_input");
  EvaluationConfig config;
  config.estimator_input = "encoders";
  try {
    runEvaluation(*scenario, config, EvaluationOptions{});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("scenario.estimator_input"), std::string::npos);
  }
}

TEST(ParameterTable, SetsAndReportsBoundFields) {
  EvaluationConfig config;
  ParameterTable table;
  config.bind(&table);
  table.set("tracker.noise_stddev", "0.003");
  table.set("estimator.activation", "paper");
  table.set("manipulator.num_segments", "2");
  EXPECT_EQ(config.tracker.noise_stddev, 0.003);
  EXPECT_EQ(config.estimator.activation, ActivationCriterion::kSingleSample);
  EXPECT_EQ(config.manipulator.num_segments, 2);
  EXPECT_EQ(table.get("estimator.activation"), "single_sample");
  EXPECT_TRUE(table.isSet("tracker.noise_stddev"));
  EXPECT_FALSE(table.isSet("plant.dt"));
  EXPECT_THROW(table.set("tracker.noise", "1"), std::invalid_argument);
  EXPECT_THROW(table.set("tracker.noise_stddev", "5mm"), std::invalid_argument);
  EXPECT_THROW(table.set("manipulator.num_segments", "2.5"), std::invalid_argument);
  EXPECT_THROW(table.set("estimator.activation", "sometimes"), std::invalid_argument);
  double twice = 0.0;
  EXPECT_THROW(table.bind("plant.dt", &twice), std::logic_error);
}

TEST(ParameterTable, LoadsTheShippedConfigFiles) {
  EvaluationConfig config;
  ParameterTable table;
  config.bind(&table);
  std::unique_ptr<Scenario> circle = makeScenario("circle");
  circle->bindParameters(&table);
  table.loadYaml("config/estimator.yaml");
  table.loadYaml("config/evaluation.yaml");
  table.loadYaml("config/manipulator.yaml");
  table.loadYaml("config/tracker.yaml");
  EXPECT_EQ(config.estimator.process_noise, 1e-10);
  EXPECT_EQ(config.tracker.noise_stddev, 5e-3);
  EXPECT_EQ(config.estimator.activation, ActivationCriterion::kNormalisedInnovation);
  EXPECT_EQ(config.estimator.outlier_gate_confidence, 0.9999);
  EXPECT_EQ(table.get("scenario.circle_radius"), "0.015");
  EXPECT_NO_THROW(config.validate());

  // Another scenario's keys are skipped only when listed as ignored.
  EvaluationConfig zero_config;
  ParameterTable zero;
  zero_config.bind(&zero);
  std::unique_ptr<Scenario> zero_input = makeScenario("zero_input");
  zero_input->bindParameters(&zero);
  EXPECT_THROW(zero.loadYaml("config/evaluation.yaml"), std::invalid_argument);
  EXPECT_NO_THROW(zero.loadYaml("config/evaluation.yaml",
                                {"scenario.circle_radius", "scenario.circle_period",
                                 "scenario.circle_settle_time"}));
  EXPECT_THROW(zero.loadYaml("config/no_such_file.yaml"), std::invalid_argument);
}

TEST(Evaluator, SampleQuantileInterpolatesAndHandlesInfinity) {
  EXPECT_DOUBLE_EQ(sampleQuantile({3.0, 1.0, 2.0}, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(sampleQuantile({1.0, 2.0}, 0.25), 1.25);
  EXPECT_DOUBLE_EQ(sampleQuantile({1.0, std::nan(""), 2.0}, 1.0), 2.0);
  EXPECT_TRUE(std::isinf(sampleQuantile({1.0, INFINITY}, 0.75)));
  EXPECT_TRUE(std::isnan(sampleQuantile({}, 0.5)));
}
