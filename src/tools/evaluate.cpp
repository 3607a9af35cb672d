// Batch evaluator of the pose estimator and the avoidance controller. Run `evaluate --help`.
#include "continuum_navigation/simulation/closed_loop_trial.hpp"
#include "continuum_navigation/simulation/evaluator.hpp"
#include "continuum_navigation/simulation/fixed_scenario.hpp"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <set>
#include <string>
#include <vector>

using namespace continuum_navigation;

namespace {
const char* kUsage =
    "usage: evaluate [options]\n"
    "  --scenario NAME      scenario (default zero_input); --list shows all\n"
    "  --scenario-file FILE a fixed scenario, e.g. config/scenarios/obstacle_middle.yaml (the\n"
    "                       plant simulator's): every trial runs it, with other tracker noise\n"
    "  --workspace FILE     with --scenario-file: also the static obstacles of a workspace file,\n"
    "                       e.g. config/workspace.yaml (a mounting plate), avoided and counted\n"
    "  --estimator NAME     normalised_innovation (scale-free chi-square test, the default of\n"
    "                       estimator.activation) | staged (filtered-residual activation) |\n"
    "                       paper (Algorithm 1's single-sample test) | standard (all segments\n"
    "                       from the start)\n"
    "  --trials N           number of trials (default 100)\n"
    "  --first-trial I      index of the first trial (default 0): trials I .. I+N-1 run, each\n"
    "                       with the seed it has in a run from 0, e.g. to rerun one trial alone\n"
    "  --seed S             base seed (default 1); trial i uses trialSeed(S, i)\n"
    "  --duration T         simulated time per trial [s] (= --set scenario.duration=T)\n"
    "  --config FILE        YAML file of group: {field: value} (repeatable, later wins)\n"
    "  --set KEY=VALUE      override one parameter, e.g. tracker.noise_stddev=0.003 (repeatable)\n"
    "  --json FILE          summary as JSON\n"
    "  --csv FILE           one row per trial\n"
    "  --timeseries FILE    every step of one trial as CSV (see --timeseries-trial)\n"
    "  --timeseries-trial I trial recorded by --timeseries (default: the first)\n"
    "  --threads N          worker threads (default: all cores); results do not depend on it\n"
    "  --quiet              no progress bar\n"
    "  --list               list scenarios and exit\n"
    "  --list-parameters    list every parameter of the scenario with its value and exit\n"
    "Flags are applied after --config and --set. The control period, tendon\n"
    "and velocity limits and body radius have one home, manipulator.<field>; a copy such as\n"
    "plant.dt or avoidance.body_radius may be set instead, and sets them all.\n";

[[noreturn]] void usageError(const std::string& message) {
  std::fprintf(stderr, "evaluate: %s\n%s", message.c_str(), kUsage);
  std::exit(2);
}

long parseLong(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0') usageError(flag + " expects an integer, got '" + text + "'");
  return v;
}

void progressBar(int done, int total) {
  const int width = 40;
  const int filled = total > 0 ? static_cast<int>(static_cast<long>(width) * done / total) : width;
  std::fprintf(stderr, "\r[%s%s] %d/%d", std::string(filled, '#').c_str(),
               std::string(width - filled, '.').c_str(), done, total);
  if (done >= total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

/// A trial whose plant found no equilibrium is left out of the summary: say so, and why.
void reportPlantFailures(const EvaluationResult& result) {
  int failed = 0;
  const TrialResult* first = nullptr;
  for (const TrialResult& t : result.trials) {
    if (!t.plant_failed) continue;
    ++failed;
    if (!first) first = &t;
  }
  if (failed == 0) return;
  std::fprintf(stderr,
               "evaluate: %d of %zu trials stopped where the plant found no equilibrium and are "
               "left out of the summary (plant_failed_trials); first: trial %d: %s\n",
               failed, result.trials.size(), first->index, first->plant_error.c_str());
}

void writeFile(const std::string& path, const std::function<void(std::ostream&)>& write) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
  write(out);
  if (!out) throw std::runtime_error("error writing '" + path + "'");
}
}  // namespace

int main(int argc, char** argv) {
  std::string scenario_name = "zero_input";
  std::string scenario_file, workspace_file, estimator, json, csv, timeseries;
  std::vector<std::string> configs, sets;
  EvaluationOptions options;
  bool have_timeseries_trial = false;
  bool quiet = false, list = false, list_parameters = false, have_duration = false;
  double duration = 0.0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usageError(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (arg == "--scenario") {
      scenario_name = value();
    } else if (arg == "--scenario-file") {
      scenario_file = value();
    } else if (arg == "--workspace") {
      workspace_file = value();
    } else if (arg == "--estimator") {
      estimator = value();
    } else if (arg == "--trials") {
      options.trials = static_cast<int>(parseLong(arg, value()));
    } else if (arg == "--first-trial") {
      options.first_trial = static_cast<int>(parseLong(arg, value()));
    } else if (arg == "--seed") {
      const std::string v = value();
      char* end = nullptr;
      options.seed = std::strtoull(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || v[0] == '-')
        usageError("--seed expects a non-negative integer");
    } else if (arg == "--duration") {
      const std::string v = value();
      char* end = nullptr;
      duration = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0') usageError("--duration expects a number of seconds");
      have_duration = true;
    } else if (arg == "--config") {
      configs.push_back(value());
    } else if (arg == "--set") {
      sets.push_back(value());
    } else if (arg == "--json") {
      json = value();
    } else if (arg == "--csv") {
      csv = value();
    } else if (arg == "--timeseries") {
      timeseries = value();
    } else if (arg == "--timeseries-trial") {
      options.timeseries_trial = static_cast<int>(parseLong(arg, value()));
      have_timeseries_trial = true;
    } else if (arg == "--threads") {
      options.threads = static_cast<int>(parseLong(arg, value()));
    } else if (arg == "--quiet") {
      quiet = true;
    } else if (arg == "--list") {
      list = true;
    } else if (arg == "--list-parameters") {
      list_parameters = true;
    } else {
      usageError("unknown argument '" + arg + "'");
    }
  }

  try {
    if (list) {
      for (const std::string& name : registeredScenarios()) {
        std::printf("%-18s %s\n", name.c_str(), scenarioDescription(name).c_str());
      }
      return 0;
    }
    // A fixed scenario's size checks wait for manipulator.num_segments (Scenario::validate).
    FixedScenario fixed;
    if (!workspace_file.empty() && scenario_file.empty()) {
      usageError("--workspace needs --scenario-file");
    }
    if (!scenario_file.empty()) {
      fixed = readFixedScenario(scenario_file, 0);
      if (!workspace_file.empty()) {
        const std::vector<Obstacle> workspace = readWorkspace(workspace_file);
        fixed.obstacles.insert(fixed.obstacles.end(), workspace.begin(), workspace.end());
      }
      if (have_duration) fixed.duration = duration;
      scenario_name = "file:" + fixed.name;
    }
    std::unique_ptr<Scenario> scenario = scenario_file.empty()
                                             ? makeScenario(scenario_name)
                                             : makeFixedScenarioEvaluation(fixed);
    EvaluationConfig config;
    ParameterTable table;
    config.bind(&table);
    scenario->bindParameters(&table);
    // Keys of the other scenarios: skipped in YAML files, a clear error in --set.
    std::set<std::string> others;
    for (const std::string& name : registeredScenarios()) {
      if (name == scenario_name) continue;  // (a file scenario's name starts with "file:")
      std::unique_ptr<Scenario> other = makeScenario(name);
      EvaluationConfig other_config;
      ParameterTable other_table;
      other_config.bind(&other_table);
      other->bindParameters(&other_table);
      for (const std::string& key : other_table.keys()) {
        if (!table.has(key)) others.insert(key);
      }
    }
    for (const std::string& file : configs) table.loadYaml(file, others);
    for (const std::string& s : sets) {
      const std::size_t eq = s.find('=');
      if (eq == std::string::npos || eq == 0)
        usageError("--set expects KEY=VALUE, got '" + s + "'");
      const std::string key = s.substr(0, eq);
      if (!table.has(key) && others.count(key) != 0) {
        throw std::invalid_argument("parameter '" + key + "' is not used by scenario '" +
                                    scenario_name + "'");
      }
      table.set(key, s.substr(eq + 1));
    }
    if (!estimator.empty()) config.estimator.activation = estimatorFromLabel(estimator);
    if (have_duration) config.duration = duration;
    table.resolveSharedQuantities();
    if (list_parameters) {
      for (const std::string& key : table.keys()) {
        std::printf("%-40s %s\n", key.c_str(), table.get(key).c_str());
      }
      return 0;
    }
    if (timeseries.empty()) {
      options.timeseries_trial = -1;
    } else if (!have_timeseries_trial) {
      options.timeseries_trial = options.first_trial;
    }
    options.scenario_name = scenario_name;
    if (!quiet) options.progress = progressBar;
    const EvaluationResult result = runEvaluation(*scenario, config, options);
    reportPlantFailures(result);
    printSummary(result, std::cout);
    if (!json.empty()) writeFile(json, [&](std::ostream& o) { writeJson(result, o); });
    if (!csv.empty()) writeFile(csv, [&](std::ostream& o) { writeCsv(result, o); });
    if (!timeseries.empty()) {
      writeFile(timeseries, [&](std::ostream& o) { writeTimeseries(result.timeseries, o); });
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "evaluate: %s\n", e.what());
    return 1;
  }
}
