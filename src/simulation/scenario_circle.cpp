// Scenario circle (Fig. 5): the tip follows a horizontal circle under the avoidance controller
// on the ESTIMATED state, with the circle's velocity as a feed-forward (AvoidanceController::step
// with a moving target, the law the ROS nodes use too): u from w (p_dot_d + c (p_d - p_hat)).
//
// Every trial starts like zero_input (true state and InitState uniform in +-20 mm). The input
// stays 0 until the estimator has all N segments active and circle_settle_time more seconds
// have passed (the controller must not act on an unconverged estimate, cf. the weight w of
// Eq. 15). Then the desired tip position p_d moves on a horizontal circle (normal = world z) of
// radius circle_radius and period circle_period, counter-clockwise seen from above, starting at
// the estimated tip position p_hat (centre p_hat - r e_x). With the default 15 mm radius every
// tendon stays well inside the +-30 mm limits from any start in +-20 mm.
#include "continuum_navigation/avoidance_controller.hpp"
#include "continuum_navigation/shared_quantities.hpp"
#include "continuum_navigation/simulation/evaluator.hpp"
#include "continuum_navigation/simulation/fixed_scenario.hpp"
#include "continuum_navigation/validation.hpp"

#include <cmath>

namespace continuum_navigation {
namespace {

struct CircleParameters {
  double radius = 0.015;     ///< scenario.circle_radius [m], in (0, 0.1]
  double period = 5.0;       ///< scenario.circle_period [s], in [0.1, 1000]
  double settle_time = 1.0;  ///< scenario.circle_settle_time after full activation [s], >= 0
};

class CircleTrial : public ScenarioTrial {
 public:
  CircleTrial(const Kinematics& kinematics, const CircleParameters& p,
              const AvoidanceParameters& avoidance)
      : kinematics_(&kinematics), p_(p), controller_(kinematics, avoidance), truth_(kinematics) {}

  Eigen::VectorXd command(const StepContext& ctx) override {
    const MultiStageEkf& est = *ctx.estimator;
    const int big_n = kinematics_->numSegments();
    if (!tracking_) {
      if (!est.fullyActive()) return Eigen::VectorXd::Zero(3 * big_n);
      const double full_time = est.activationStep(big_n - 1) * ctx.config->plant.dt;
      if (ctx.time < full_time + p_.settle_time) return Eigen::VectorXd::Zero(3 * big_n);
      tracking_ = true;
      circle_.radius = p_.radius;
      circle_.period = p_.period;
      circle_.start_time = ctx.time;
      circle_.centre = est.tipPositions().tail<3>() - Eigen::Vector3d(p_.radius, 0.0, 0.0);
    }
    return controller_.step(est.state(), est.estimationError(), circle_.position(ctx.time),
                            circle_.velocity(ctx.time), {});
  }

  void observe(const StepContext& ctx) override {
    if (!tracking_) return;
    const Eigen::Vector3d p_d = circle_.position(ctx.time);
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
    const Eigen::Vector3d p_d =
        tracking_ ? circle_.position(ctx.time) : Eigen::Vector3d::Constant(std::nan(""));
    *values = {tracking_ ? 1.0 : 0.0, p_d.x(), p_d.y(), p_d.z()};
  }

 private:
  const Kinematics* kinematics_;
  CircleParameters p_;
  AvoidanceController controller_;
  ChainState truth_;
  bool tracking_ = false;
  CircleTrajectory circle_;  // p_d(t), from the estimated tip when tracking starts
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
    table->bind("scenario.circle_settle_time", &p_.settle_time);
    table->bindFields(&avoidance_);
  }

  void validate(const EvaluationConfig& config) const override {
    start_.validate(config);
    validation::requireInRange("scenario.circle_radius", p_.radius, 1e-6, 0.1);
    validation::requireInRange("scenario.circle_period", p_.period, 0.1, 1000.0);
    validation::requireInRange("scenario.circle_settle_time", p_.settle_time, 0.0, 1e5);
    avoidance_.validate();
    requireSharedQuantitiesAgree({sharedFields(config.manipulator), sharedFields(avoidance_)});
  }

  TrialSetup setup(const EvaluationConfig& config, std::mt19937_64* rng) const override {
    return start_.draw(config, rng);
  }

  std::unique_ptr<ScenarioTrial> startTrial(const EvaluationConfig&, const Kinematics& kinematics,
                                            const TrialSetup&, std::mt19937_64*) const override {
    return std::make_unique<CircleTrial>(kinematics, p_, avoidance_);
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
  AvoidanceParameters avoidance_;  // the controller (c of Eq. 12, limits, combination)
};

}  // namespace
}  // namespace continuum_navigation

using continuum_navigation::CircleScenario;
CONTINUUM_NAVIGATION_REGISTER_SCENARIO(CircleScenario, "circle",
                                       "Fig. 5: tip follows a horizontal circle, the avoidance "
                                       "controller on the estimated state with the circle's "
                                       "velocity as feed-forward")
