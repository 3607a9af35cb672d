#include "continuum_navigation/simulation/evaluator.hpp"

#include "continuum_navigation/simulation/cosserat_rod.hpp"
#include "continuum_navigation/simulation/trial_loop.hpp"

#include "continuum_navigation/chi_square.hpp"
#include "continuum_navigation/shared_quantities.hpp"
#include "continuum_navigation/validation.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iomanip>
#include <limits>
#include <map>
#include <mutex>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace continuum_navigation {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

// ---------------------------------------------------------------------------------------------
// Configuration and metrics

void EvaluationConfig::bind(ParameterTable* table) {
  table->bindFields(&manipulator);
  table->bindFields(&plant);
  table->bindFields(&cosserat);
  // Each trial seeds its own tracker (trialSeed), so tracker.seed is not a parameter here.
  table->bindFields(&tracker, {"seed"});
  table->bindFields(&estimator);
  table->bind("scenario.duration", &duration);
  table->bind("scenario.convergence_tolerance", &convergence_tolerance);
  table->bind("scenario.estimator_input", &estimator_input);
}

void EvaluationConfig::validate() const {
  manipulator.validate();
  plant.validate(manipulator.segment_length);
  cosserat.validate();
  tracker.validate();
  estimator.validate(manipulator.segment_length);
  requireSharedQuantitiesAgree(
      {sharedFields(manipulator), sharedFields(plant), sharedFields(estimator)});
  validation::requireInRange("scenario.duration", duration, 1e-6, 1e5);
  validation::requireInRange("scenario.convergence_tolerance", convergence_tolerance, 1e-12, 1.0);
  if (estimator_input != "command" && estimator_input != "measured_state") {
    throw std::invalid_argument("parameter 'scenario.estimator_input' = '" + estimator_input +
                                "' is not one of: command, measured_state");
  }
}

void Metrics::set(const std::string& key, double value) {
  for (auto& e : entries_) {
    if (e.first == key) {
      e.second = value;
      return;
    }
  }
  entries_.emplace_back(key, value);
}

bool Metrics::has(const std::string& key) const {
  for (const auto& e : entries_) {
    if (e.first == key) return true;
  }
  return false;
}

double Metrics::get(const std::string& key) const {
  for (const auto& e : entries_) {
    if (e.first == key) return e.second;
  }
  throw std::out_of_range("no metric '" + key + "'");
}

// ---------------------------------------------------------------------------------------------
// Scenario defaults

TrialSetup Scenario::setup(const EvaluationConfig& config, std::mt19937_64* rng) const {
  (void)rng;
  const int size = 3 * config.manipulator.num_segments;
  return TrialSetup{Eigen::VectorXd::Zero(size), Eigen::VectorXd::Zero(size)};
}

std::unique_ptr<ScenarioTrial> Scenario::startTrial(const EvaluationConfig& config,
                                                    const Kinematics& kinematics,
                                                    const TrialSetup& setup,
                                                    std::mt19937_64* rng) const {
  (void)config;
  (void)kinematics;
  (void)setup;
  (void)rng;
  throw std::logic_error("scenario does not implement startTrial()");
}

long ScenarioTrial::steps(const StepContext& ctx) const {
  return std::max(1L, std::lround(ctx.config->duration / ctx.config->plant.dt));
}

// ---------------------------------------------------------------------------------------------
// Registry

namespace {
struct RegistryEntry {
  std::string description;
  ScenarioFactory factory;
};

std::map<std::string, RegistryEntry>& registry() {
  static std::map<std::string, RegistryEntry> entries;
  return entries;
}

std::mutex& registryMutex() {
  static std::mutex mutex;
  return mutex;
}
}  // namespace

bool registerScenario(const std::string& name, const std::string& description,
                      ScenarioFactory factory) {
  std::lock_guard<std::mutex> lock(registryMutex());
  if (!registry().emplace(name, RegistryEntry{description, std::move(factory)}).second) {
    throw std::logic_error("scenario '" + name + "' is registered twice");
  }
  return true;
}

std::vector<std::string> registeredScenarios() {
  std::lock_guard<std::mutex> lock(registryMutex());
  std::vector<std::string> names;
  for (const auto& e : registry()) names.push_back(e.first);
  return names;
}

std::unique_ptr<Scenario> makeScenario(const std::string& name) {
  ScenarioFactory factory;
  {
    std::lock_guard<std::mutex> lock(registryMutex());
    const auto it = registry().find(name);
    if (it != registry().end()) factory = it->second.factory;
  }
  if (!factory) {
    std::string names;
    for (const std::string& n : registeredScenarios()) names += (names.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown scenario '" + name + "': expected one of " + names);
  }
  return factory();
}

std::string scenarioDescription(const std::string& name) {
  std::lock_guard<std::mutex> lock(registryMutex());
  const auto it = registry().find(name);
  return it == registry().end() ? std::string() : it->second.description;
}

std::string estimatorLabel(ActivationCriterion criterion) {
  switch (criterion) {
    case ActivationCriterion::kFilteredResidual:
      return "staged";
    case ActivationCriterion::kSingleSample:
      return "paper";
    case ActivationCriterion::kNormalisedInnovation:
      return "normalised_innovation";
    case ActivationCriterion::kAllSegments:
      return "standard";
  }
  return "unknown";
}

ActivationCriterion estimatorFromLabel(const std::string& label) {
  if (label == "staged") return ActivationCriterion::kFilteredResidual;
  try {
    return activationCriterionFromString(label);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("--estimator '" + label +
                                "' is not one of: staged, paper, normalised_innovation, standard");
  }
}

std::uint64_t trialSeed(std::uint64_t seed, int index) {
  auto splitmix = [](std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  };
  return splitmix(splitmix(seed) ^ static_cast<std::uint64_t>(index));
}

// ---------------------------------------------------------------------------------------------
// Batch run and summary

double sampleQuantile(std::vector<double> values, double q) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }),
               values.end());
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const double frac = pos - static_cast<double>(lo);
  if (frac == 0.0 || lo + 1 >= values.size()) return values[lo];
  if (std::isinf(values[lo + 1])) return values[lo + 1];
  return values[lo] + frac * (values[lo + 1] - values[lo]);
}

namespace {
std::vector<double> column(const std::vector<TrialResult>& trials, const std::string& key) {
  std::vector<double> v;
  v.reserve(trials.size());
  for (const TrialResult& t : trials) {
    if (t.metrics.has(key)) v.push_back(t.metrics.get(key));
  }
  return v;
}

double mean(const std::vector<double>& v) {
  double sum = 0.0;
  int count = 0;
  for (double x : v) {
    if (std::isnan(x)) continue;
    sum += x;
    ++count;
  }
  return count > 0 ? sum / count : kNaN;
}

double fraction(const std::vector<double>& v, const std::function<bool(double)>& predicate) {
  if (v.empty()) return kNaN;
  long count = 0;
  for (double x : v) count += predicate(x) ? 1 : 0;
  return static_cast<double>(count) / static_cast<double>(v.size());
}

/// The mean NEES over M trials with an honest covariance is chi^2(d M) / M: its two-sided 95 %
/// band, for the state (d = 3N) and for a tip (d = 3), with M the trials that have a value.
void setNeesBands(const std::vector<TrialResult>& trials, Metrics* s) {
  const auto band = [&](const std::string& key, double d, const std::string& prefix) {
    const std::vector<double> v = column(trials, key);
    const double m = static_cast<double>(
        std::count_if(v.begin(), v.end(), [](double x) { return std::isfinite(x); }));
    if (m == 0.0) return;
    s->set(prefix + "_band_lo", chiSquareQuantile(d * m, 0.025) / m);
    s->set(prefix + "_band_hi", chiSquareQuantile(d * m, 0.975) / m);
  };
  const int state_size = static_cast<int>(std::count_if(
      trials.front().metrics.entries().begin(), trials.front().metrics.entries().end(),
      [](const std::pair<std::string, double>& e) { return e.first.rfind("nees_tip_", 0) == 0; }));
  band("nees_state", 3.0 * state_size, "nees_state");
  band("nees_tip_1", 3.0, "nees_tip");
}

Metrics summarize(const Scenario& scenario, const std::vector<TrialResult>& trials) {
  Metrics s;
  s.set("trials", static_cast<double>(trials.size()));
  auto has = [&](const std::string& key) {
    return !trials.empty() && trials.front().metrics.has(key);
  };
  if (has("converged")) {
    s.set("converged_fraction",
          fraction(column(trials, "converged"), [](double v) { return v > 0.5; }));
  }
  if (has("state_error_max")) {
    const std::vector<double> e = column(trials, "state_error_max");
    s.set("state_error_max_p50", sampleQuantile(e, 0.5));
    s.set("state_error_max_p95", sampleQuantile(e, 0.95));
  }
  if (has("tip_rmse")) {
    double sum = 0.0;
    long samples = 0;
    for (const TrialResult& t : trials) {
      sum += t.tip_squared_error_sum;
      samples += t.tip_error_samples;
    }
    s.set("tip_rmse", samples > 0 ? std::sqrt(sum / samples) : kNaN);
  }
  if (has("time_to_full_activation")) {
    const std::vector<double> t = column(trials, "time_to_full_activation");
    s.set("time_to_full_activation_p50", sampleQuantile(t, 0.5));
    s.set("fully_active_fraction", fraction(t, [](double v) { return std::isfinite(v); }));
  }
  if (has("impossible_state")) {
    s.set("impossible_state_fraction",
          fraction(column(trials, "impossible_state"), [](double v) { return v > 0.5; }));
  }
  if (has("tip_converged") && has("converged")) {
    const std::vector<double> tip = column(trials, "tip_converged");
    const std::vector<double> state = column(trials, "converged");
    s.set("tip_converged_fraction", fraction(tip, [](double v) { return v > 0.5; }));
    long wrong = 0;
    for (std::size_t i = 0; i < tip.size() && i < state.size(); ++i) {
      wrong += (tip[i] > 0.5 && state[i] < 0.5) ? 1 : 0;
    }
    s.set("wrong_state_converged_tip_fraction", static_cast<double>(wrong) / tip.size());
  }
  if (has("premature_activations")) {
    s.set("premature_activation_fraction",
          fraction(column(trials, "premature_activations"), [](double v) { return v > 0.0; }));
  }
  if (has("nees_state")) setNeesBands(trials, &s);
  static const std::set<std::string> standard = {"converged",        "state_error_max",
                                                 "tip_rmse",         "time_to_full_activation",
                                                 "impossible_state", "premature_activations"};
  if (!trials.empty()) {
    for (const auto& entry : trials.front().metrics.entries()) {
      if (standard.count(entry.first) != 0) continue;
      const std::vector<double> v = column(trials, entry.first);
      s.set(entry.first + "_mean", mean(v));
      s.set(entry.first + "_p50", sampleQuantile(v, 0.5));
      s.set(entry.first + "_p95", sampleQuantile(v, 0.95));
    }
  }
  scenario.summarize(trials, &s);
  return s;
}
}  // namespace

EvaluationResult runEvaluation(const Scenario& scenario, const EvaluationConfig& config,
                               const EvaluationOptions& options) {
  config.validate();
  scenario.validate(config);
  validation::requireIntInRange("--trials", options.trials, 1, 10000000);
  validation::requireIntInRange("--threads", options.threads, 0, 4096);
  validation::requireIntInRange("--first-trial", options.first_trial, 0, 10000000);
  if (options.timeseries_trial != -1) {
    validation::requireIntInRange("timeseries trial", options.timeseries_trial,
                                  options.first_trial, options.first_trial + options.trials - 1);
  }
  const Kinematics kinematics(config.manipulator);
  int threads =
      options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, options.trials);

  EvaluationResult result;
  result.scenario = options.scenario_name;
  result.estimator = estimatorLabel(config.estimator.activation);
  result.trials.resize(options.trials);

  const auto start = std::chrono::steady_clock::now();
  std::atomic<int> next{0};
  std::atomic<int> done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    while (!failed) {
      const int k = next++;
      if (k >= options.trials) return;
      const int i = options.first_trial + k;
      try {
        TrialInput input;
        input.index = i;
        input.seed = trialSeed(options.seed, i);
        input.kinematics = &kinematics;
        input.config = &config;
        TrialResult& r = result.trials[k];
        r.index = i;
        r.seed = input.seed;
        try {
          runTrial(scenario, input, &r,
                   i == options.timeseries_trial ? &result.timeseries : nullptr);
        } catch (const RodSolveError& e) {
          // A plant without an equilibrium ends its trial, not the run: the rest still measure.
          r.metrics = Metrics();
          r.plant_failed = true;
          r.plant_error = e.what();
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
      ++done;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  while (done < options.trials && !failed) {
    if (options.progress) options.progress(done, options.trials);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  if (options.progress) options.progress(options.trials, options.trials);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::vector<TrialResult> completed;
  for (const TrialResult& t : result.trials) {
    if (!t.plant_failed) completed.push_back(t);
  }
  result.summary = summarize(scenario, completed);
  // The fractions and quantiles are over the completed trials; "trials" counts all of them.
  result.summary.set("trials", static_cast<double>(result.trials.size()));
  result.summary.set("plant_failed_trials",
                     static_cast<double>(result.trials.size() - completed.size()));
  result.summary.set("wall_time_s", wall);
  result.summary.set("seed", static_cast<double>(options.seed));
  result.summary.set("duration_s", config.duration);
  result.summary.set("threads", threads);
  return result;
}

// ---------------------------------------------------------------------------------------------
// Output

namespace {
std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.10g", v);
  return buffer;
}

std::string csvNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.10g", v);
  return buffer;
}

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}
}  // namespace

void writeJson(const EvaluationResult& result, std::ostream& out) {
  out << "{\n  \"scenario\": " << jsonString(result.scenario)
      << ",\n  \"estimator\": " << jsonString(result.estimator);
  for (const auto& e : result.summary.entries()) {
    out << ",\n  " << jsonString(e.first) << ": " << number(e.second);
  }
  out << "\n}\n";
}

void writeCsv(const EvaluationResult& result, std::ostream& out) {
  std::vector<std::string> keys;
  for (const TrialResult& t : result.trials) {
    for (const auto& e : t.metrics.entries()) {
      if (std::find(keys.begin(), keys.end(), e.first) == keys.end()) keys.push_back(e.first);
    }
  }
  const bool any_failed = std::any_of(result.trials.begin(), result.trials.end(),
                                      [](const TrialResult& t) { return t.plant_failed; });
  out << "trial,seed";
  for (const std::string& k : keys) out << "," << k;
  if (any_failed) out << ",plant_failed";
  out << "\n";
  for (const TrialResult& t : result.trials) {
    out << t.index << "," << t.seed;
    for (const std::string& k : keys)
      out << "," << (t.metrics.has(k) ? csvNumber(t.metrics.get(k)) : "");
    if (any_failed) out << "," << (t.plant_failed ? 1 : 0);
    out << "\n";
  }
}

void writeTimeseries(const Timeseries& timeseries, std::ostream& out) {
  for (std::size_t i = 0; i < timeseries.columns.size(); ++i) {
    out << (i ? "," : "") << timeseries.columns[i];
  }
  out << "\n";
  for (const std::vector<double>& row : timeseries.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << csvNumber(row[i]);
    out << "\n";
  }
}

void printSummary(const EvaluationResult& result, std::ostream& out) {
  std::size_t width = 9;
  for (const auto& e : result.summary.entries()) width = std::max(width, e.first.size());
  out << std::left << std::setw(static_cast<int>(width)) << "scenario"
      << "  " << result.scenario << "\n"
      << std::setw(static_cast<int>(width)) << "estimator"
      << "  " << result.estimator << "\n";
  for (const auto& e : result.summary.entries()) {
    out << std::setw(static_cast<int>(width)) << e.first << "  " << csvNumber(e.second) << "\n";
  }
}

}  // namespace continuum_navigation

namespace continuum_navigation {

void UniformStart::bind(ParameterTable* table) {
  table->bind("scenario.initial_state_range", &initial_state_range);
  table->bind("scenario.initial_estimate_range", &initial_estimate_range);
}

void UniformStart::validate(const EvaluationConfig& config) const {
  const double plant_range = std::min(-config.plant.tendon_min, config.plant.tendon_max);
  validation::requireInRange("scenario.initial_state_range", initial_state_range, 0.0, plant_range);
  const double bound = config.estimator.state_bound_fraction * config.manipulator.segment_length;
  validation::requireInRange("scenario.initial_estimate_range", initial_estimate_range, 0.0, bound);
}

TrialSetup UniformStart::draw(const EvaluationConfig& config, std::mt19937_64* rng) const {
  const int size = 3 * config.manipulator.num_segments;
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  TrialSetup setup;
  setup.true_state.resize(size);
  setup.initial_estimate.resize(size);
  for (int i = 0; i < size; ++i) setup.true_state[i] = initial_state_range * unit(*rng);
  for (int i = 0; i < size; ++i) setup.initial_estimate[i] = initial_estimate_range * unit(*rng);
  return setup;
}

}  // namespace continuum_navigation
