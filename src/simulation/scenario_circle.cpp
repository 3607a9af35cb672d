// Scenario circle (Fig. 5): the tip follows a horizontal circle, u = J^+ p_dot (Eq. 3), with J
// and the tip position taken from the ESTIMATED state.
//
// Every trial starts like zero_input (true state and InitState uniform in +-20 mm). The input
// stays 0 until the estimator has all N segments active and circle_settle_time more seconds
// have passed (the controller must not act on an unconverged estimate, cf. the weight w of
// Eq. 15). Then the desired tip position p_d moves on a horizontal circle (normal = world z) of
// radius circle_radius and period circle_period, counter-clockwise seen from above, starting at
// the estimated tip position p_hat (centre p_hat - r e_x), and
//   u = J(x_hat)^+ (p_d_dot + circle_gain (p_d - p_hat)),   J^+ = J^T (J J^T)^-1 (LDLT solve).
// With the default 15 mm radius every tendon stays well inside the +-30 mm plant limits from any
// start in +-20 mm (limit_steps counts the steps at which a limit cut the command).
#include "continuum_navigation/simulation/evaluator.hpp"
#include "continuum_navigation/validation.hpp"

#include <Eigen/Cholesky>

#include <cmath>

namespace continuum_navigation {
namespace {

struct CircleParameters {
  double radius = 0.015;     ///< scenario.circle_radius [m], in (0, 0.1]
  double period = 5.0;       ///< scenario.circle_period [s], in [0.1, 1000]
  double gain = 2.0;         ///< scenario.circle_gain: c of Eq. 12 (Table I: 2) [1/s], >= 0
  double settle_time = 1.0;  ///< scenario.circle_settle_time after full activation [s], >= 0
};

class CircleTrial : public ScenarioTrial {
 public:
  CircleTrial(const Kinematics& kinematics, const CircleParameters& p)
      : kinematics_(&kinematics), p_(p), estimate_(kinematics), truth_(kinematics) {}

  Eigen::VectorXd command(const StepContext& ctx) override {
    const MultiStageEkf& est = *ctx.estimator;
    const int big_n = kinematics_->numSegments();
    Eigen::VectorXd u = Eigen::VectorXd::Zero(3 * big_n);
    if (!tracking_) {
      if (!est.fullyActive()) return u;
      const double full_time = est.activationStep(big_n - 1) * ctx.config->plant.dt;
      if (ctx.time < full_time + p_.settle_time) return u;
      tracking_ = true;
      start_time_ = ctx.time;
      centre_ = est.tipPositions().tail<3>() - Eigen::Vector3d(p_.radius, 0.0, 0.0);
    }
    Eigen::Vector3d p_d, p_d_dot;
    desired(ctx.time, &p_d, &p_d_dot);
    estimate_.update(est.fullState());
    const Eigen::Matrix3Xd j = estimate_.jacobian(tipOf(big_n - 1));
    const Eigen::Vector3d p_hat = est.tipPositions().tail<3>();
    const Eigen::Vector3d v = p_d_dot + p_.gain * (p_d - p_hat);
    const Eigen::Matrix3d jjt = j * j.transpose();
    u = j.transpose() * jjt.ldlt().solve(v);  // Eq. 3
    return u;
  }

  void observe(const StepContext& ctx) override {
    if (!tracking_) return;
    Eigen::Vector3d p_d, p_d_dot;
    desired(ctx.time, &p_d, &p_d_dot);
    truth_.update(*ctx.true_state);
    const Eigen::VectorXd y = truth_.tipPositions();
    tracking_sq_ += (y.tail<3>() - p_d).squaredNorm();
    estimation_sq_ += (ctx.estimator->tipPositions() - y).squaredNorm();
    samples_ += 1;
    tips_ += kinematics_->numSegments();
  }

  void finish(const StepContext& ctx, Metrics* metrics) override {
    const double nan = std::nan("");
    metrics->set("tracking_time", samples_ * ctx.config->plant.dt);
    metrics->set("tracking_rmse", samples_ > 0 ? std::sqrt(tracking_sq_ / samples_) : nan);
    metrics->set("tip_rmse_tracking", tips_ > 0 ? std::sqrt(estimation_sq_ / tips_) : nan);
  }

  std::vector<std::string> timeseriesColumns() const override {
    return {"tracking", "p_d_x", "p_d_y", "p_d_z"};
  }

  void timeseriesValues(const StepContext& ctx, std::vector<double>* values) const override {
    Eigen::Vector3d p_d = Eigen::Vector3d::Constant(std::nan("")), p_d_dot;
    if (tracking_) desired(ctx.time, &p_d, &p_d_dot);
    *values = {tracking_ ? 1.0 : 0.0, p_d.x(), p_d.y(), p_d.z()};
  }

 private:
  void desired(double t, Eigen::Vector3d* p, Eigen::Vector3d* p_dot) const {
    const double w = 2.0 * M_PI / p_.period;
    const double a = w * (t - start_time_);
    *p = centre_ + p_.radius * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    *p_dot = p_.radius * w * Eigen::Vector3d(-std::sin(a), std::cos(a), 0.0);
  }

  const Kinematics* kinematics_;
  CircleParameters p_;
  ChainState estimate_;
  ChainState truth_;
  bool tracking_ = false;
  double start_time_ = 0.0;
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  double tracking_sq_ = 0.0;
  double estimation_sq_ = 0.0;
  long samples_ = 0;
  long tips_ = 0;
};

class CircleScenario : public Scenario {
 public:
  void bindParameters(ParameterTable* table) override {
    start_.bind(table);
    table->bind("scenario.circle_radius", &p_.radius);
    table->bind("scenario.circle_period", &p_.period);
    table->bind("scenario.circle_gain", &p_.gain);
    table->bind("scenario.circle_settle_time", &p_.settle_time);
  }

  void validate(const EvaluationConfig& config) const override {
    start_.validate(config);
    validation::requireInRange("scenario.circle_radius", p_.radius, 1e-6, 0.1);
    validation::requireInRange("scenario.circle_period", p_.period, 0.1, 1000.0);
    validation::requireInRange("scenario.circle_gain", p_.gain, 0.0, 1000.0);
    validation::requireInRange("scenario.circle_settle_time", p_.settle_time, 0.0, 1e5);
  }

  TrialSetup setup(const EvaluationConfig& config, std::mt19937_64* rng) const override {
    return start_.draw(config, rng);
  }

  std::unique_ptr<ScenarioTrial> startTrial(const EvaluationConfig&, const Kinematics& kinematics,
                                            const TrialSetup&, std::mt19937_64*) const override {
    return std::make_unique<CircleTrial>(kinematics, p_);
  }

  /// Pooled over trials (weighted by tracking time): RMS estimation and tracking errors.
  void summarize(const std::vector<TrialResult>& trials, Metrics* summary) const override {
    double est = 0.0, track = 0.0, time = 0.0;
    int tracked = 0;
    for (const TrialResult& t : trials) {
      const double ti = t.metrics.get("tracking_time");
      if (ti <= 0.0) continue;
      est += ti * std::pow(t.metrics.get("tip_rmse_tracking"), 2);
      track += ti * std::pow(t.metrics.get("tracking_rmse"), 2);
      time += ti;
      ++tracked;
    }
    const double nan = std::nan("");
    summary->set("tracked_fraction", trials.empty() ? nan : double(tracked) / trials.size());
    summary->set("tip_rmse_tracking", time > 0 ? std::sqrt(est / time) : nan);
    summary->set("tracking_rmse", time > 0 ? std::sqrt(track / time) : nan);
  }

 private:
  UniformStart start_;
  CircleParameters p_;
};

}  // namespace
}  // namespace continuum_navigation

using continuum_navigation::CircleScenario;
CONTINUUM_NAVIGATION_REGISTER_SCENARIO(CircleScenario, "circle",
                                       "Fig. 5: tip follows a horizontal circle, u = J^+ p_dot "
                                       "from the estimated state")
