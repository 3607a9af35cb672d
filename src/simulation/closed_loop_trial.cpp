#include "continuum_navigation/simulation/closed_loop_trial.hpp"

#include "continuum_navigation/avoidance_controller.hpp"
#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/shared_quantities.hpp"
#include "continuum_navigation/simulation/true_body.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace continuum_navigation {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// One closed-loop trial (Fig. 2): the controller on the estimate, obstacles there from the start
/// or placed relative to the TRUE body at their spawn times, metrics on the TRUE body. Obstacle
/// slots: the fixed obstacles first, then the aims.
class ClosedLoopTrial : public ScenarioTrial {
 public:
  ClosedLoopTrial(const Kinematics& kinematics, const AvoidanceParameters& avoidance,
                  const TrialSetup& setup, ClosedLoopTask task, double dt)
      : kinematics_(&kinematics),
        task_(std::move(task)),
        avoidance_(avoidance),
        controller_(kinematics, avoidance),
        true_world_(kinematics, avoidance.body_radius),
        true_chain_(kinematics, setup.true_state),
        dt_(dt),
        placed_(task_.task.obstacles),
        spawned_(task_.aims.size(), false) {
    const std::size_t fixed = placed_.size(), slots = fixed + task_.aims.size();
    for (std::size_t i = 0; i < fixed; ++i) placed_slot_.push_back(i);
    obstacle_min_clearance_.assign(slots, kInf);
    centres_.assign(slots, Eigen::Vector3d::Constant(kNaN));
    clearances_.assign(slots, kNaN);
    steps_ = task_.task.duration > 0.0 ? std::max(1L, std::lround(task_.task.duration / dt)) : 1;
    if (!task_.aims.empty()) {
      const ObstacleScenarioParameters& s = task_.placement;
      double end_time = 0.0;
      for (const ObstacleAim& aim : task_.aims) {
        end_time = std::max(end_time, aim.spawn_time + 2.0 * s.approach_distance / aim.speed);
      }
      end_time += s.settle_time;
      steps_ = std::max(steps_, static_cast<long>(std::ceil(end_time / dt)));
    }
  }

  long steps(const StepContext&) const override { return steps_; }

  Eigen::VectorXd command(const StepContext& ctx) override {
    spawnDue(ctx);
    Eigen::Vector3d target_velocity;
    if (!task_.task.targetAt(ctx.time, &target_, &target_velocity)) {
      diag_ = AvoidanceDiagnostics{};
      return Eigen::VectorXd::Zero(kinematics_->stateSize());
    }
    // Fig. 2: the controller sees the estimate and the obstacles, never the true state.
    const MultiStageEkf& estimator = *ctx.estimator;
    obstaclesAt(placed_, ctx.time, &moved_);
    const Eigen::VectorXd u =
        controller_.step(estimator.state(), estimator.covariance(), *ctx.true_state,
                         estimator.estimationError(), target_, target_velocity, moved_, &diag_);
    if (diag_.gate > 0.0 && std::isnan(gate_open_time_)) gate_open_time_ = ctx.time;
    if (diag_.limits.length_limited > 0 || diag_.limits.velocity_scale < 1.0 ||
        diag_.limits.velocity_limited > 0 || diag_.limits.saturated > 0) {
      ++limit_steps_;
    }
    if (diag_.escape_searched) ++escape_search_steps_;
    if (diag_.escaping) ++escape_steps_;
    countReversal(u);
    return u;
  }

  /// A full-speed reversal: the command turned by more than 120 degrees from the last one, both
  /// at least a tenth of the velocity limit on some tendon (what a motor cannot follow).
  void countReversal(const Eigen::VectorXd& u) {
    const double floor = 0.1 * controller_.parameters().tendon_velocity_max;
    if (u.cwiseAbs().maxCoeff() < floor) {
      previous_fast_u_.resize(0);
      return;
    }
    if (previous_fast_u_.size() == u.size() &&
        u.dot(previous_fast_u_) < -0.5 * u.norm() * previous_fast_u_.norm()) {
      ++command_reversals_;
    }
    previous_fast_u_ = u;
  }

  void observe(const StepContext& ctx) override {
    true_chain_.updatePose(*ctx.true_state);  // for spawnDue on the constant-curvature plant
    const TrueBody& body = *ctx.true_body;
    body.samplePositions(&true_samples_);
    true_world_.updateBody(true_samples_);
    const Eigen::Vector3d tip = body.tipPositions().tail<3>();
    obstaclesAt(placed_, ctx.time, &moved_);
    const std::vector<Obstacle>& next = moved_;
    true_world_.setObstacles(next);
    Eigen::Vector3d target = target_, velocity;
    if (task_.task.mode == ScenarioMode::kCircle) {
      task_.task.targetAt(ctx.time, &target, &velocity);
      if (diag_.gate > 0.0) {
        tracking_sq_ += (tip - target).squaredNorm();
        ++tracking_samples_;
      }
    }
    tip_error_ = (tip - target).norm();
    if (std::isnan(time_to_target_) && tip_error_ < task_.placement.target_tolerance) {
      time_to_target_ = ctx.time;
    }
    for (std::size_t i = 0; i < next.size(); ++i) {
      const double clearance = true_world_.clearance(i);
      min_clearance_ = std::min(min_clearance_, clearance);
      if (clearance <= 0.0) collision_ = true;
      // Obstacles are placed in spawn order, which need not be the order of their slots.
      const std::size_t a = placed_slot_[i];
      obstacle_min_clearance_[a] = std::min(obstacle_min_clearance_[a], clearance);
      centres_[a] = next[i].pose.translation();
      clearances_[a] = clearance;
    }
  }

  void finish(const StepContext& ctx, Metrics* m) override {
    m->set("collision", collision_ ? 1.0 : 0.0);
    m->set("min_clearance", min_clearance_);
    m->set("final_tip_error", tip_error_);
    m->set("time_to_target", time_to_target_);
    m->set("gate_open_time", gate_open_time_);
    m->set("gate_open_at_spawn", gate_open_at_spawn_ ? 1.0 : 0.0);
    m->set("limit_steps", limit_steps_);
    m->set("escape_search_steps", escape_search_steps_);
    m->set("escape_steps", escape_steps_);
    m->set("command_reversals", command_reversals_);
    m->set("control_steps", ctx.step);
    m->set("duration", ctx.step * dt_);
    int moved = 0, turned = 0;
    for (const ObstacleAim& aim : task_.aims) {
      moved += aim.extension > 0.0 ? 1 : 0;
      turned += aim.turns > 0 ? 1 : 0;
    }
    m->set("starts_moved_back", moved);
    m->set("paths_turned", turned);
    for (std::size_t a = 0; a < obstacle_min_clearance_.size(); ++a) {
      m->set("min_clearance_" + std::to_string(a), obstacle_min_clearance_[a]);
    }
    if (task_.task.mode == ScenarioMode::kCircle) {
      m->set("tracking_rmse",
             tracking_samples_ > 0 ? std::sqrt(tracking_sq_ / tracking_samples_) : kNaN);
    }
  }

  std::vector<std::string> timeseriesColumns() const override {
    const char* xyz[] = {"x", "y", "z"};
    std::vector<std::string> c = {"gate", "escape_searched", "escaping", "body_speed_scale"};
    for (const char* a : xyz) c.push_back(std::string("target_") + a);
    for (std::size_t k = 0; k < obstacle_min_clearance_.size(); ++k) {
      const std::string o = "obstacle_" + std::to_string(k) + "_";
      for (const char* a : xyz) c.push_back(o + a);
      c.push_back(o + "clearance");
      c.push_back(o + "rho_hat");
      c.push_back(o + "psp");
    }
    const std::size_t body = kinematics_->backboneSamples().size();
    for (const char* prefix : {"body_", "body_hat_"}) {
      for (std::size_t k = 0; k < body; ++k) {
        for (const char* a : xyz) c.push_back(prefix + std::to_string(k) + "_" + a);
      }
    }
    return c;
  }

  void timeseriesValues(const StepContext& ctx, std::vector<double>* row) const override {
    *row = {diag_.gate, diag_.escape_searched ? 1.0 : 0.0, diag_.escaping ? 1.0 : 0.0,
            diag_.limits.body_speed_scale};
    for (int a = 0; a < 3; ++a) row->push_back(target_[a]);
    for (std::size_t k = 0; k < obstacle_min_clearance_.size(); ++k) {
      for (int a = 0; a < 3; ++a) row->push_back(centres_[k][a]);
      row->push_back(clearances_[k]);
      // The controller's view, of the obstacles placed when it ran (NaN before).
      const int i = placedIndex(k);
      const bool seen = i >= 0 && static_cast<std::size_t>(i) < diag_.obstacles.size() &&
                        !diag_.obstacles[i].culled;
      row->push_back(seen ? diag_.obstacles[i].rho : kNaN);
      row->push_back(seen ? double(diag_.obstacles[i].psp_index) : kNaN);
    }
    for (const Eigen::Vector3d& p : true_world_.samplePositions()) {
      row->insert(row->end(), p.data(), p.data() + 3);
    }
    const ChainState estimated_chain(*kinematics_, ctx.estimator->fullState());
    for (const BackbonePoint& point : kinematics_->backboneSamples()) {
      const Eigen::Vector3d p = estimated_chain.position(point);
      row->insert(row->end(), p.data(), p.data() + 3);
    }
  }

 private:
  /// Places every aimed obstacle whose spawn time has come, relative to the TRUE body at t.
  void spawnDue(const StepContext& ctx) {
    const double t = ctx.time;
    const ObstacleScenarioParameters& s = task_.placement;
    const std::size_t fixed = task_.task.obstacles.size();
    for (std::size_t a = 0; a < task_.aims.size(); ++a) {
      ObstacleAim& aim = task_.aims[a];
      if (spawned_[a] || t < aim.spawn_time) continue;
      spawned_[a] = true;
      placed_.push_back(rod(ctx) ? placeObstacle(&aim, *ctx.true_body, s, avoidance_.rho0,
                                                 avoidance_.body_radius, static_cast<int>(a))
                                 : placeObstacle(&aim, true_chain_, s, avoidance_.rho0,
                                                 avoidance_.body_radius, static_cast<int>(a)));
      // A start moved back delays the pass: the trial still ends settle_time after it.
      steps_ = std::max(
          steps_,
          static_cast<long>(std::ceil(
              (aim.spawn_time + (2.0 * s.approach_distance + aim.extension) / aim.speed +
               s.settle_time) /
              dt_)));
      placed_slot_.push_back(fixed + a);
      if (first_spawn_) gate_open_at_spawn_ = std::isfinite(gate_open_time_);
      first_spawn_ = false;
    }
  }

  /// The true body is a Cosserat rod: clearances and placement on its backbone, not the chain's.
  static bool rod(const StepContext& ctx) {
    return ctx.true_body != nullptr && ctx.true_body->isCosserat();
  }

  /// Index in placed_ of the obstacle of slot k, -1 if not placed.
  int placedIndex(std::size_t k) const {
    for (std::size_t i = 0; i < placed_slot_.size(); ++i) {
      if (placed_slot_[i] == k) return static_cast<int>(i);
    }
    return -1;
  }

  const Kinematics* kinematics_;
  ClosedLoopTask task_;
  AvoidanceParameters avoidance_;
  AvoidanceController controller_;
  CollisionWorld true_world_;
  ChainState true_chain_;
  std::vector<Eigen::Vector3d> true_samples_;  // the true body's collision samples [m]
  std::vector<Obstacle> moved_;  // placed_ moved to the step's time
  AvoidanceDiagnostics diag_;
  Eigen::Vector3d target_ = Eigen::Vector3d::Constant(kNaN);  // p_d of the last command
  double dt_;
  long steps_ = 1;
  std::vector<Obstacle> placed_;
  std::vector<std::size_t> placed_slot_;  // slot of each placed obstacle
  std::vector<bool> spawned_;
  bool first_spawn_ = true;
  // Metrics, on the TRUE body.
  bool collision_ = false;
  double min_clearance_ = kInf;
  double tip_error_ = kNaN;
  double time_to_target_ = kNaN;
  double gate_open_time_ = kNaN;
  bool gate_open_at_spawn_ = false;
  int limit_steps_ = 0;
  int escape_search_steps_ = 0;
  int escape_steps_ = 0;
  int command_reversals_ = 0;
  Eigen::VectorXd previous_fast_u_;  // the last command, if it was fast (else empty)
  double tracking_sq_ = 0.0;
  long tracking_samples_ = 0;
  std::vector<double> obstacle_min_clearance_;
  // This step's per-slot values, for the time series.
  std::vector<Eigen::Vector3d> centres_;
  std::vector<double> clearances_;
};

/// A fixed scenario in the evaluator.
class FixedScenarioEvaluation : public Scenario {
 public:
  explicit FixedScenarioEvaluation(FixedScenario scenario) : scenario_(std::move(scenario)) {}

  void bindParameters(ParameterTable* table) override { table->bindFields(&avoidance_); }

  void validate(const EvaluationConfig& config) const override {
    avoidance_.validate();
    requireSharedQuantitiesAgree({sharedFields(config.manipulator), sharedFields(avoidance_)});
    if (!(scenario_.duration > 0.0)) {
      throw std::invalid_argument("scenario '" + scenario_.name +
                                  "': the evaluator needs a duration > 0");
    }
    const Eigen::Index size = 3 * config.manipulator.num_segments;
    if (scenario_.initial_state.size() != 0 && scenario_.initial_state.size() != size) {
      throw std::invalid_argument("scenario '" + scenario_.name + "': initial_state has " +
                                  std::to_string(scenario_.initial_state.size()) +
                                  " entries, expected " + std::to_string(size));
    }
  }

  TrialSetup setup(const EvaluationConfig& config, std::mt19937_64*) const override {
    const Eigen::Index size = 3 * config.manipulator.num_segments;
    TrialSetup setup;
    setup.true_state = scenario_.initial_state.size() == size ? scenario_.initial_state
                                                              : Eigen::VectorXd::Zero(size);
    setup.initial_estimate = Eigen::VectorXd::Constant(size, config.estimator.init_state);
    return setup;
  }

  std::unique_ptr<ScenarioTrial> startTrial(const EvaluationConfig& config,
                                            const Kinematics& kinematics, const TrialSetup& setup,
                                            std::mt19937_64*) const override {
    ClosedLoopTask task;
    task.task = scenario_;
    return makeClosedLoopTrial(kinematics, avoidance_, setup, std::move(task), config.plant.dt);
  }

  void summarize(const std::vector<TrialResult>& trials, Metrics* summary) const override {
    summarizeClosedLoop(trials, summary);
  }

 private:
  FixedScenario scenario_;
  AvoidanceParameters avoidance_;
};
}  // namespace

std::unique_ptr<ScenarioTrial> makeClosedLoopTrial(const Kinematics& kinematics,
                                                   const AvoidanceParameters& avoidance,
                                                   const TrialSetup& setup, ClosedLoopTask task,
                                                   double dt) {
  return std::make_unique<ClosedLoopTrial>(kinematics, avoidance, setup, std::move(task), dt);
}

void summarizeClosedLoop(const std::vector<TrialResult>& trials, Metrics* summary) {
  std::vector<double> clearance;
  int collisions = 0, not_reached = 0;
  double search_steps = 0.0, steps = 0.0, reversals = 0.0;
  for (const TrialResult& t : trials) {
    if (t.metrics.get("collision") > 0.0) ++collisions;
    if (std::isnan(t.metrics.get("time_to_target"))) ++not_reached;
    clearance.push_back(t.metrics.get("min_clearance"));
    search_steps += t.metrics.get("escape_search_steps");
    reversals += t.metrics.get("command_reversals");
    steps += t.metrics.get("control_steps");
  }
  summary->set("collisions", collisions);
  summary->set("collision_fraction", trials.empty() ? kNaN : double(collisions) / trials.size());
  summary->set("min_clearance_p5", sampleQuantile(clearance, 0.05));
  summary->set("min_clearance_min", sampleQuantile(clearance, 0.0));
  summary->set("target_not_reached", not_reached);
  summary->set("escape_search_step_fraction", steps > 0.0 ? search_steps / steps : kNaN);
  summary->set("command_reversal_step_fraction", steps > 0.0 ? reversals / steps : kNaN);
}

std::unique_ptr<Scenario> makeFixedScenarioEvaluation(const FixedScenario& scenario) {
  return std::make_unique<FixedScenarioEvaluation>(scenario);
}

}  // namespace continuum_navigation
