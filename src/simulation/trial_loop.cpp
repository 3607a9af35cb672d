#include "continuum_navigation/simulation/trial_loop.hpp"

#include "continuum_navigation/simulation/true_body.hpp"
#include "continuum_navigation/validation.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace continuum_navigation {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string tendonName(const char* prefix, int index) {
  return std::string(prefix) + "_" + std::to_string(index / 3 + 1) + "_" +
         std::to_string(index % 3 + 1);
}

std::string tipName(const char* prefix, int index) {
  static const char* axes[] = {"x", "y", "z"};
  return std::string(prefix) + "_" + std::to_string(index / 3 + 1) + "_" + axes[index % 3];
}

/// The columns every scenario shares (see runTrial()), then the scenario's.
std::vector<std::string> timeseriesColumns(int big_n, const std::vector<std::string>& extra) {
  const int size = 3 * big_n;
  std::vector<std::string> c = {"t", "active_segments", "estimation_error"};
  for (int i = 0; i < size; ++i) c.push_back(tendonName("x_true", i));
  for (int i = 0; i < size; ++i) c.push_back(tendonName("x_hat", i));
  for (int i = 0; i < size; ++i) c.push_back(tendonName("u", i));
  for (int i = 0; i < size; ++i) c.push_back(tipName("y_meas", i));
  for (int i = 0; i < size; ++i) c.push_back(tipName("y_hat", i));
  for (int i = 0; i < size; ++i) c.push_back(tipName("y_true", i));
  for (int i = 0; i < big_n; ++i) c.push_back("tip_std_" + std::to_string(i + 1));
  c.insert(c.end(), extra.begin(), extra.end());
  return c;
}

/// Normalised estimation error squared at the end of a trial (fully active estimate only, else
/// NaN): nees_state = e^T P^-1 e (e = x_hat - x, 3N; chi^2(3N) for an honest covariance) and
/// nees_tip_<i> = e_i^T Sigma_i^-1 e_i of each tip (Sigma_i = tipCovariance(i); chi^2(3)).
/// @param true_tips the true body's tips [m].
void setNees(const MultiStageEkf& estimator, const Eigen::VectorXd& x,
             const Eigen::VectorXd& true_tips, Metrics* m) {
  const bool full = estimator.fullyActive();
  const Eigen::VectorXd e = estimator.fullState() - x;
  m->set("nees_state", full ? e.dot(estimator.covariance().ldlt().solve(e)) : kNaN);
  for (int i = 0; i < estimator.numSegments(); ++i) {
    const Eigen::Vector3d e_i =
        estimator.tipPositions().segment<3>(3 * i) - true_tips.segment<3>(3 * i);
    m->set("nees_tip_" + std::to_string(i + 1),
           full ? e_i.dot(estimator.tipCovariance(i).ldlt().solve(e_i)) : kNaN);
  }
}

/// Accumulates the estimation metrics every scenario reports over a trial.
class EstimationMetrics {
 public:
  EstimationMetrics(const Kinematics& kinematics, const EvaluationConfig& config)
      : config_(&config), big_n_(kinematics.numSegments()), estimate_(kinematics) {}

  /// After the estimator processed a step; n_before: active segments before it; body: the true
  /// body at the true state x.
  void add(const MultiStageEkf& estimator, const Eigen::VectorXd& x, const TrueBody& body,
           int n_before) {
    if (estimator.activeSegments() > n_before) {
      const Eigen::Index m = 3 * n_before;
      if ((estimator.state().head(m) - x.head(m)).cwiseAbs().maxCoeff() >
          config_->convergence_tolerance) {
        ++premature_;
      }
    }
    const Eigen::VectorXd& x_hat = estimator.state();
    if (x_hat.maxCoeff() > config_->plant.tendon_max ||
        x_hat.minCoeff() < config_->plant.tendon_min) {
      impossible_ = true;
    }
    // After full activation: from the first update that used all N segments (the step that
    // activates the last segment still outputs its InitState()).
    if (n_before == big_n_) {
      sq_sum_ += (estimator.tipPositions() - body.tipPositions()).squaredNorm();
      sq_samples_ += big_n_;
    }
  }

  void finish(const MultiStageEkf& estimator, const Eigen::VectorXd& x, const TrueBody& body,
              int limit_steps, TrialResult* result) {
    const double dt = config_->plant.dt;
    const double tol = config_->convergence_tolerance;
    const double state_error_max = (estimator.fullState() - x).cwiseAbs().maxCoeff();
    Metrics& m = result->metrics;
    m.set("state_error_max", state_error_max);
    m.set("converged", state_error_max < tol ? 1.0 : 0.0);
    m.set("tip_rmse", sq_samples_ > 0 ? std::sqrt(sq_sum_ / sq_samples_) : kNaN);
    const long full_step = estimator.activationStep(big_n_ - 1);
    m.set("time_to_full_activation", full_step >= 0 ? full_step * dt : kInf);
    m.set("impossible_state", impossible_ ? 1.0 : 0.0);
    m.set("premature_activations", premature_);
    for (int i = 1; i < big_n_; ++i) {
      const long s = estimator.activationStep(i);
      m.set("activation_time_" + std::to_string(i + 1), s >= 0 ? s * dt : kInf);
    }
    m.set("final_estimation_error", estimator.estimationError());
    double tip_max = 0.0;
    for (int i = 0; i < big_n_; ++i) {
      const double tip_error = (estimator.tipPositions().segment<3>(3 * i) -
                                body.tipPositions().segment<3>(3 * i))
                                   .norm();
      m.set("final_tip_error_" + std::to_string(i + 1), tip_error);
      tip_max = std::max(tip_max, tip_error);
    }
    m.set("final_tip_error_max", tip_max);
    setNees(estimator, x, body.tipPositions(), &m);
    // Sec. IV-A's failure mode: every tip estimate within tolerance, the state not.
    m.set("tip_converged", tip_max < tol ? 1.0 : 0.0);
    m.set("rejected_measurements", static_cast<double>(estimator.rejectedMeasurements()));
    m.set("limit_steps", limit_steps);
    result->tip_squared_error_sum = sq_sum_;
    result->tip_error_samples = sq_samples_;
    estimate_.update(estimator.fullState());
    m.set("final_shape_error", body.shapeError(estimate_));
    if (body.rod() != nullptr) {
      // Steps whose rod stopped within kLengthResolution of the commanded tendon lengths.
      m.set("rod_approximate_solves", static_cast<double>(body.rod()->approximateSolves()));
    }
  }

 private:
  const EvaluationConfig* config_;
  int big_n_;
  ChainState estimate_;
  bool impossible_ = false;
  int premature_ = 0;
  double sq_sum_ = 0.0;
  long sq_samples_ = 0;
};

/// Whether the tracker's last frame held an outlier.
bool hasOutlier(const EmTracker& tracker) {
  const std::vector<bool>& outliers = tracker.lastOutliers();
  return std::find(outliers.begin(), outliers.end(), true) != outliers.end();
}

/// The largest move of an estimated tip from tips_before, once the estimate has settled (fully
/// active for activation_window samples), else 0 [m]. (Before, the estimate moves by
/// centimetres as it converges, outlier or not.)
double settledTipJump(const Eigen::VectorXd& tips_before, const MultiStageEkf& estimator) {
  const long full = estimator.activationStep(estimator.numSegments() - 1);
  if (full < 0 ||
      static_cast<long>(estimator.steps()) - full <= estimator.parameters().activation_window) {
    return 0.0;
  }
  double jump = 0.0;
  for (Eigen::Index i = 0; i < tips_before.size() / 3; ++i) {
    jump = std::max(jump, (estimator.tipPositions().segment<3>(3 * i) -
                           tips_before.segment<3>(3 * i)).norm());
  }
  return jump;
}

/// One time-series row: the shared columns, then the scenario's values.
std::vector<double> timeseriesRow(const StepContext& ctx, const Eigen::VectorXd& u,
                                  const Eigen::VectorXd& y_true, const ScenarioTrial& trial,
                                  std::size_t extra_columns) {
  const MultiStageEkf& estimator = *ctx.estimator;
  const Eigen::VectorXd& x = *ctx.true_state;
  const Eigen::Index size = x.size();
  std::vector<double> row = {ctx.time, static_cast<double>(estimator.activeSegments()),
                             estimator.estimationError()};
  const Eigen::VectorXd x_full = estimator.fullState();
  row.insert(row.end(), x.data(), x.data() + size);
  row.insert(row.end(), x_full.data(), x_full.data() + size);
  row.insert(row.end(), u.data(), u.data() + size);
  row.insert(row.end(), ctx.frame->positions.data(), ctx.frame->positions.data() + size);
  row.insert(row.end(), estimator.tipPositions().data(), estimator.tipPositions().data() + size);
  row.insert(row.end(), y_true.data(), y_true.data() + size);
  for (Eigen::Index i = 0; i < size / 3; ++i) {
    row.push_back(std::sqrt(estimator.tipCovariance(static_cast<int>(i)).trace() / 3.0));
  }
  std::vector<double> extra;
  trial.timeseriesValues(ctx, &extra);
  if (extra.size() != extra_columns) {
    throw std::logic_error("scenario gave " + std::to_string(extra.size()) +
                           " time-series values for " + std::to_string(extra_columns) +
                           " columns");
  }
  row.insert(row.end(), extra.begin(), extra.end());
  return row;
}
}  // namespace

void runTrial(const Scenario& scenario, const TrialInput& input, TrialResult* result,
              Timeseries* timeseries) {
  const EvaluationConfig& config = *input.config;
  const Kinematics& kinematics = *input.kinematics;
  const int size = kinematics.stateSize();

  // Set-up: every random draw from the trial's seed, in a fixed order.
  std::mt19937_64 rng(input.seed);
  const TrialSetup setup = scenario.setup(config, &rng);
  std::unique_ptr<ScenarioTrial> trial = scenario.startTrial(config, kinematics, setup, &rng);
  TrackerParameters tracker_parameters = config.tracker;
  tracker_parameters.seed = rng();

  Plant plant(config.plant, config.manipulator.segment_length, setup.true_state,
              plantNoiseSeed(tracker_parameters.seed));
  EmTracker tracker(kinematics, tracker_parameters);
  TrueBody body(kinematics, config.plant, config.cosserat);
  MultiStageEkf estimator(kinematics, config.estimator);
  estimator.reset(setup.initial_estimate);
  EstimationMetrics metrics(kinematics, config);
  TrackerFrame frame;

  StepContext ctx;
  ctx.kinematics = &kinematics;
  ctx.config = &config;
  ctx.estimator = &estimator;
  ctx.true_state = &plant.state();
  ctx.true_body = &body;

  const std::vector<std::string> extra = trial->timeseriesColumns();
  if (timeseries != nullptr) {
    timeseries->columns = timeseriesColumns(kinematics.numSegments(), extra);
    timeseries->rows.clear();
  }

  int limit_steps = 0;
  const bool measured_input = config.estimator_input == "measured_state";
  Eigen::VectorXd previous_state, measured_rate;
  double outlier_jump = 0.0;  // largest move of an estimated tip in a step with an outlier [m]
  for (long k = 1; k <= trial->steps(ctx); ++k) {
    // Control on the estimate, then the plant, the tracker and the estimator advance one step.
    const Eigen::VectorXd u = trial->command(ctx);
    validation::requireSize("scenario command", u.size(), size);
    if (measured_input) previous_state = plant.state();
    if (plant.step(u)) ++limit_steps;
    body.update(plant.state());
    frame = tracker.measureAt(body.sensorPositions());
    const int n_before = estimator.activeSegments();
    // The prediction integrates the command, or what the actuators did with it (encoders).
    if (measured_input) measured_rate = (plant.state() - previous_state) / config.plant.dt;
    const Eigen::VectorXd& u_estimator = measured_input ? measured_rate : u;
    if (hasOutlier(tracker)) {
      const Eigen::VectorXd tips_before = estimator.tipPositions();
      estimator.step(u_estimator, frame);
      outlier_jump = std::max(outlier_jump, settledTipJump(tips_before, estimator));
    } else {
      estimator.step(u_estimator, frame);
    }
    ctx.step = static_cast<int>(k);
    ctx.time = k * config.plant.dt;
    ctx.frame = &frame;

    metrics.add(estimator, plant.state(), body, n_before);
    trial->observe(ctx);
    if (timeseries != nullptr) {
      timeseries->rows.push_back(
          timeseriesRow(ctx, u, body.tipPositions(), *trial, extra.size()));
    }
  }
  metrics.finish(estimator, plant.state(), body, limit_steps, result);
  Metrics& m = result->metrics;
  m.set("outliers", static_cast<double>(tracker.outliers()));
  m.set("gated_measurements", static_cast<double>(estimator.gatedMeasurements()));
  m.set("reacquisitions", static_cast<double>(estimator.reacquisitions()));
  m.set("outlier_tip_jump_max", outlier_jump);
  trial->finish(ctx, &result->metrics);
}

}  // namespace continuum_navigation
