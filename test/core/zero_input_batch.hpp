// A batch of zero_input trials for estimator tests: defaults (seed 1, 2 threads) changed by the
// caller, directly in the configuration or by key through the parameter table.
#pragma once

#include "continuum_navigation/simulation/evaluator.hpp"

#include <functional>
#include <memory>

namespace continuum_navigation {
namespace test {

inline EvaluationResult zeroInputBatch(
    int trials, const std::function<void(EvaluationConfig*, ParameterTable*)>& configure) {
  std::unique_ptr<Scenario> scenario = makeScenario("zero_input");
  EvaluationConfig config;
  ParameterTable table;
  config.bind(&table);
  scenario->bindParameters(&table);
  configure(&config, &table);
  EvaluationOptions options;
  options.scenario_name = "zero_input";
  options.trials = trials;
  options.threads = 2;
  return runEvaluation(*scenario, config, options);
}

}  // namespace test
}  // namespace continuum_navigation
