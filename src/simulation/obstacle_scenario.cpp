#include "continuum_navigation/simulation/obstacle_scenario.hpp"

#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/segment_kinematics.hpp"
#include "continuum_navigation/shared_quantities.hpp"
#include "continuum_navigation/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <utility>

namespace continuum_navigation {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

void requireRange(const std::string& group, double lo, double hi, double min, double max) {
  validation::requireInRange("scenario." + group + "_min", lo, min, max);
  validation::requireInRange("scenario." + group + "_max", hi, lo, max);
}

/// Segments and fraction ranges of the obstacles of a kind.
struct AimRange {
  int segment;
  double fraction_min;
  double fraction_max;
};

std::vector<AimRange> aimRanges(ObstacleScenarioKind kind, const ObstacleScenarioParameters& s) {
  const AimRange bottom{0, s.bottom_fraction_min, s.bottom_fraction_max};
  const AimRange middle{1, s.middle_fraction_min, s.middle_fraction_max};
  const AimRange top{2, s.top_fraction_min, s.top_fraction_max};
  switch (kind) {
    case ObstacleScenarioKind::kBottom:
      return {bottom};
    case ObstacleScenarioKind::kMiddle:
      return {middle};
    case ObstacleScenarioKind::kMulti:
      return {bottom, middle, top};
  }
  return {};
}

/// Smallest distance from a point to the TRUE backbone (sampled finely) [m].
double backboneDistance(const ChainState& chain, const Eigen::Vector3d& point) {
  constexpr int kSamples = 60;  // per segment: < 2 mm apart for 0.12 m segments
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < chain.numSegments(); ++i) {
    for (int k = 0; k <= kSamples; ++k) {
      best =
          std::min(best, (chain.position({i, static_cast<double>(k) / kSamples}) - point).norm());
    }
  }
  return best;
}

}  // namespace

Obstacle placeObstacle(ObstacleAim* aim, const ChainState& true_chain,
                       const ObstacleScenarioParameters& s, double rho0, double body_radius,
                       int index) {
  const Eigen::Isometry3d pose = true_chain.pose({aim->segment, aim->fraction});
  const Eigen::Vector3d b = pose.translation();
  const Eigen::Vector3d tangent = pose.linear().col(2);
  // The first base_keepout of the base axis: the body near its fixed base hugs it in any pose.
  const Eigen::Isometry3d& base = true_chain.segmentBase(0);
  const Eigen::Vector3d base0 = base.translation();
  const Eigen::Vector3d base1 = base0 + s.base_keepout * base.linear().col(2);
  constexpr double kStep = 0.005, kMaxExtension = 1.0;  // [m]
  constexpr int kMaxTurns = 11;
  Eigen::Vector3d start, dir;
  for (aim->turns = 0;; ++aim->turns) {
    const double azimuth = aim->azimuth + aim->turns * M_PI / 6.0;
    dir = Eigen::Vector3d(std::cos(aim->elevation) * std::cos(azimuth),
                          std::cos(aim->elevation) * std::sin(azimuth), std::sin(aim->elevation));
    // Offset perpendicular to both the path and the backbone: the miss distance is then the
    // distance between the path and the backbone near b.
    Eigen::Vector3d side = dir.cross(tangent);
    if (side.norm() < 1e-6) side = dir.cross(Eigen::Vector3d::UnitX());
    side.normalize();
    start = b + aim->miss * side - s.approach_distance * dir;
    aim->extension = 0.0;
    while (backboneDistance(true_chain, start) - s.obstacle_radius - body_radius < rho0 &&
           aim->extension < kMaxExtension) {
      start -= kStep * dir;
      aim->extension += kStep;
    }
    if (s.base_keepout <= 0.0 || aim->turns == kMaxTurns) break;
    const Eigen::Vector3d end =
        start + (2.0 * s.approach_distance + aim->extension + aim->speed * s.settle_time) * dir;
    if (segmentDistance(start, end, base0, base1) >= s.obstacle_radius + body_radius) break;
  }
  return Obstacle::sphere("obstacle_" + std::to_string(index), s.obstacle_radius, start,
                          aim->speed * dir, aim->spawn_time);
}

const char* scenarioName(ObstacleScenarioKind kind) {
  switch (kind) {
    case ObstacleScenarioKind::kBottom:
      return "obstacle_bottom";
    case ObstacleScenarioKind::kMiddle:
      return "obstacle_middle";
    case ObstacleScenarioKind::kMulti:
      return "obstacles_multi";
  }
  return "unknown";
}

void ObstacleScenarioParameters::validate() const {
  using namespace validation;
  requireInRange("scenario.initial_state_range", initial_state_range, 0.0, 0.1);
  requireInRange("scenario.initial_estimate_range", initial_estimate_range, 0.0, 0.1);
  requireFinite("scenario.target", target);
  requireInRange("scenario.obstacle_radius", obstacle_radius, 1e-4, 1.0);
  requireRange("spawn_time", spawn_time_min, spawn_time_max, 0.0, 1e4);
  requireRange("speed", speed_min, speed_max, 1e-4, 10.0);
  requireRange("bottom_fraction", bottom_fraction_min, bottom_fraction_max, 0.0, 1.0);
  requireRange("middle_fraction", middle_fraction_min, middle_fraction_max, 0.0, 1.0);
  requireRange("top_fraction", top_fraction_min, top_fraction_max, 0.0, 1.0);
  requireInRange("scenario.miss_max", miss_max, 0.0, 1.0);
  requireInRange("scenario.elevation_max", elevation_max, 0.0, 1.2);
  requireInRange("scenario.approach_distance", approach_distance, 1e-3, 10.0);
  requireInRange("scenario.settle_time", settle_time, 0.0, 1e4);
  requireInRange("scenario.base_keepout", base_keepout, 0.0, 10.0);
  requireInRange("scenario.target_tolerance", target_tolerance, 1e-6, 1.0);
}

Eigen::VectorXd defaultTargetState(const Kinematics& kinematics) {
  const ManipulatorParameters& m = kinematics.parameters();
  Eigen::VectorXd q(kinematics.stateSize());
  for (int i = 0; i < m.num_segments; ++i) {
    // An S-shaped arm: bottom bent toward +x, middle back, top sideways.
    SegmentConfiguration c;
    c.kappa = (i % 3 == 1) ? 4.0 : 3.0;
    c.phi = (i % 3 == 0) ? 0.0 : (i % 3 == 1 ? M_PI : M_PI / 2);
    c.length = m.segment_length;
    q.segment<3>(3 * i) = segment::configurationToTendon(c, m.segment_length, m.tendon_radius);
  }
  return q;
}

Eigen::Vector3d defaultTarget(const Kinematics& kinematics) {
  return ChainState(kinematics, defaultTargetState(kinematics))
      .position(tipOf(kinematics.numSegments() - 1));
}

namespace {
/// A draw uniform in [lo, hi) from the trial's generator.
double uniform(std::mt19937_64* rng, double lo, double hi) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  return lo + (hi - lo) * unit(*rng);
}

/// One closed-loop trial (Fig. 2): the controller on the estimate, obstacles placed relative to
/// the TRUE body at their spawn times, metrics on the TRUE body.
class ObstacleTrial : public ScenarioTrial {
 public:
  ObstacleTrial(const Kinematics& kinematics, const ObstacleScenarioParameters& s,
                const AvoidanceParameters& avoidance, const TrialSetup& setup,
                std::vector<ObstacleAim> aims, double dt)
      : kinematics_(&kinematics),
        s_(s),
        avoidance_(avoidance),
        aims_(std::move(aims)),
        target_(s.target.isZero() ? defaultTarget(kinematics) : s.target),
        controller_(kinematics, avoidance),
        true_world_(kinematics, avoidance.body_radius),
        true_chain_(kinematics, setup.true_state),
        spawned_(aims_.size(), false),
        obstacle_min_clearance_(aims_.size(), kInf),
        centres_(aims_.size(), Eigen::Vector3d::Constant(kNaN)),
        clearances_(aims_.size(), kNaN) {
    double end_time = 0.0;
    for (const ObstacleAim& aim : aims_) {
      end_time = std::max(end_time, aim.spawn_time + 2.0 * s.approach_distance / aim.speed);
    }
    end_time += s.settle_time;
    dt_ = dt;
    steps_ = static_cast<long>(std::ceil(end_time / dt));
  }

  long steps(const StepContext&) const override { return steps_; }

  Eigen::VectorXd command(const StepContext& ctx) override {
    spawnDue(ctx.time);
    // Fig. 2: the controller sees the estimate and the obstacles, never the true state.
    const MultiStageEkf& estimator = *ctx.estimator;
    const std::vector<Obstacle> now = obstaclesAt(placed_, ctx.time);
    const Eigen::VectorXd u =
        controller_.step(estimator.state(), estimator.estimationError(), target_, now, &diag_);
    if (diag_.gate > 0.0 && std::isnan(gate_open_time_)) gate_open_time_ = ctx.time;
    if (diag_.limits.length_limited > 0 || diag_.limits.velocity_scale < 1.0 ||
        diag_.limits.velocity_limited > 0 || diag_.limits.saturated > 0) {
      ++limit_steps_;
    }
    if (diag_.escape_searched) ++escape_search_steps_;
    if (diag_.escaping) ++escape_steps_;
    return u;
  }

  void observe(const StepContext& ctx) override {
    true_chain_.update(*ctx.true_state);
    true_world_.updateBody(true_chain_);
    const std::vector<Obstacle> next = obstaclesAt(placed_, ctx.time);
    true_world_.setObstacles(next);
    const Eigen::Vector3d tip = true_chain_.position(tipOf(kinematics_->numSegments() - 1));
    tip_error_ = (tip - target_).norm();
    if (std::isnan(time_to_target_) && tip_error_ < s_.target_tolerance) {
      time_to_target_ = ctx.time;
    }
    for (std::size_t i = 0; i < next.size(); ++i) {
      const double clearance = true_world_.clearance(i);
      min_clearance_ = std::min(min_clearance_, clearance);
      if (clearance <= 0.0) collision_ = true;
      // Obstacles are placed in spawn order, which need not be the order of the aims.
      const std::size_t a = placed_aim_[i];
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
    m->set("control_steps", ctx.step);
    m->set("duration", ctx.step * dt_);
    int moved = 0, turned = 0;
    for (const ObstacleAim& aim : aims_) {
      moved += aim.extension > 0.0 ? 1 : 0;
      turned += aim.turns > 0 ? 1 : 0;
    }
    m->set("starts_moved_back", moved);
    m->set("paths_turned", turned);
    for (std::size_t a = 0; a < aims_.size(); ++a) {
      m->set("min_clearance_" + std::to_string(a), obstacle_min_clearance_[a]);
    }
  }

  std::vector<std::string> timeseriesColumns() const override {
    const char* xyz[] = {"x", "y", "z"};
    std::vector<std::string> c = {"gate", "escape_searched", "escaping"};
    for (const char* a : xyz) c.push_back(std::string("target_") + a);
    for (std::size_t k = 0; k < aims_.size(); ++k) {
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
    *row = {diag_.gate, diag_.escape_searched ? 1.0 : 0.0, diag_.escaping ? 1.0 : 0.0};
    for (int a = 0; a < 3; ++a) row->push_back(target_[a]);
    for (std::size_t k = 0; k < aims_.size(); ++k) {
      for (int a = 0; a < 3; ++a) row->push_back(centres_[k][a]);
      row->push_back(clearances_[k]);
      // The controller's view, of the obstacles placed when it ran (NaN / -1 before).
      const int i = placedIndex(k);
      const bool seen = i >= 0 && static_cast<std::size_t>(i) < diag_.obstacles.size();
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
  /// Places every obstacle whose spawn time has come, relative to the TRUE body at time t.
  void spawnDue(double t) {
    for (std::size_t a = 0; a < aims_.size(); ++a) {
      if (spawned_[a] || t < aims_[a].spawn_time) continue;
      spawned_[a] = true;
      placed_.push_back(placeObstacle(&aims_[a], true_chain_, s_, avoidance_.rho0,
                                      avoidance_.body_radius, static_cast<int>(a)));
      // A start moved back delays the pass: the trial still ends settle_time after it.
      const ObstacleAim& aim = aims_[a];
      steps_ = std::max(
          steps_,
          static_cast<long>(std::ceil(
              (aim.spawn_time + (2.0 * s_.approach_distance + aim.extension) / aim.speed +
               s_.settle_time) /
              dt_)));
      placed_aim_.push_back(a);
      if (first_spawn_) gate_open_at_spawn_ = std::isfinite(gate_open_time_);
      first_spawn_ = false;
    }
  }

  /// Index in placed_ of the obstacle of aim k, -1 if not placed.
  int placedIndex(std::size_t k) const {
    for (std::size_t i = 0; i < placed_aim_.size(); ++i) {
      if (placed_aim_[i] == k) return static_cast<int>(i);
    }
    return -1;
  }

  const Kinematics* kinematics_;
  ObstacleScenarioParameters s_;
  AvoidanceParameters avoidance_;
  std::vector<ObstacleAim> aims_;
  Eigen::Vector3d target_;
  AvoidanceController controller_;
  CollisionWorld true_world_;
  ChainState true_chain_;
  AvoidanceDiagnostics diag_;
  double dt_ = 0.0;
  long steps_ = 1;
  std::vector<Obstacle> placed_;
  std::vector<std::size_t> placed_aim_;  // aim index of each placed obstacle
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
  std::vector<double> obstacle_min_clearance_;
  // This step's per-obstacle values (aim order), for the time series.
  std::vector<Eigen::Vector3d> centres_;
  std::vector<double> clearances_;
};
}  // namespace

TrialSetup ObstacleScenario::setup(const EvaluationConfig& config, std::mt19937_64* rng) const {
  const int size = 3 * config.manipulator.num_segments;
  const ObstacleScenarioParameters& s = scenario_;
  TrialSetup setup;
  setup.true_state.resize(size);
  for (int i = 0; i < size; ++i) {
    setup.true_state[i] = uniform(rng, -s.initial_state_range, s.initial_state_range);
  }
  setup.true_state =
      setup.true_state.cwiseMax(config.plant.tendon_min).cwiseMin(config.plant.tendon_max);
  setup.initial_estimate.resize(size);
  for (int i = 0; i < size; ++i) {
    setup.initial_estimate[i] = uniform(rng, -s.initial_estimate_range, s.initial_estimate_range);
  }
  return setup;
}

std::unique_ptr<ScenarioTrial> ObstacleScenario::startTrial(const EvaluationConfig& config,
                                                            const Kinematics& kinematics,
                                                            const TrialSetup& setup,
                                                            std::mt19937_64* rng) const {
  const ObstacleScenarioParameters& s = scenario_;
  std::vector<ObstacleAim> aims;
  for (const AimRange& range : aimRanges(kind_, s)) {
    ObstacleAim aim;
    aim.segment = range.segment;
    aim.fraction = uniform(rng, range.fraction_min, range.fraction_max);
    aim.spawn_time = uniform(rng, s.spawn_time_min, s.spawn_time_max);
    aim.speed = uniform(rng, s.speed_min, s.speed_max);
    aim.azimuth = uniform(rng, 0.0, 2.0 * M_PI);
    aim.elevation = uniform(rng, -s.elevation_max, s.elevation_max);
    aim.miss = uniform(rng, -s.miss_max, s.miss_max);
    aims.push_back(aim);
  }
  return std::make_unique<ObstacleTrial>(kinematics, s, avoidance_, setup, std::move(aims),
                                         config.plant.dt);
}

void ObstacleScenario::bindParameters(ParameterTable* table) {
  ObstacleScenarioParameters& s = scenario_;
  table->bind("scenario.initial_state_range", &s.initial_state_range);
  table->bind("scenario.initial_estimate_range", &s.initial_estimate_range);
  table->bind("scenario.target_x", &s.target.x());
  table->bind("scenario.target_y", &s.target.y());
  table->bind("scenario.target_z", &s.target.z());
  table->bind("scenario.obstacle_radius", &s.obstacle_radius);
  table->bind("scenario.spawn_time_min", &s.spawn_time_min);
  table->bind("scenario.spawn_time_max", &s.spawn_time_max);
  table->bind("scenario.speed_min", &s.speed_min);
  table->bind("scenario.speed_max", &s.speed_max);
  table->bind("scenario.bottom_fraction_min", &s.bottom_fraction_min);
  table->bind("scenario.bottom_fraction_max", &s.bottom_fraction_max);
  table->bind("scenario.middle_fraction_min", &s.middle_fraction_min);
  table->bind("scenario.middle_fraction_max", &s.middle_fraction_max);
  table->bind("scenario.top_fraction_min", &s.top_fraction_min);
  table->bind("scenario.top_fraction_max", &s.top_fraction_max);
  table->bind("scenario.miss_max", &s.miss_max);
  table->bind("scenario.elevation_max", &s.elevation_max);
  table->bind("scenario.approach_distance", &s.approach_distance);
  table->bind("scenario.settle_time", &s.settle_time);
  table->bind("scenario.base_keepout", &s.base_keepout);
  table->bind("scenario.target_tolerance", &s.target_tolerance);
  table->bindFields(&avoidance_);
}

void ObstacleScenario::validate(const EvaluationConfig& config) const {
  scenario_.validate();
  avoidance_.validate();
  requireSharedQuantitiesAgree({sharedFields(config.manipulator), sharedFields(avoidance_)});
  validation::requireInRange("scenario.miss_max", scenario_.miss_max, 0.0,
                             scenario_.obstacle_radius + avoidance_.body_radius);
  if (kind_ == ObstacleScenarioKind::kMulti && config.manipulator.num_segments < 3) {
    throw std::invalid_argument("obstacles_multi needs manipulator.num_segments >= 3, got " +
                                std::to_string(config.manipulator.num_segments));
  }
}

void ObstacleScenario::summarize(const std::vector<TrialResult>& trials, Metrics* summary) const {
  std::vector<double> clearance;
  int collisions = 0, not_reached = 0;
  double search_steps = 0.0, steps = 0.0;
  for (const TrialResult& t : trials) {
    if (t.metrics.get("collision") > 0.0) ++collisions;
    if (std::isnan(t.metrics.get("time_to_target"))) ++not_reached;
    clearance.push_back(t.metrics.get("min_clearance"));
    search_steps += t.metrics.get("escape_search_steps");
    steps += t.metrics.get("control_steps");
  }
  summary->set("collisions", collisions);
  summary->set("collision_fraction", trials.empty() ? kNaN : double(collisions) / trials.size());
  summary->set("min_clearance_p5", sampleQuantile(clearance, 0.05));
  summary->set("min_clearance_min", sampleQuantile(clearance, 0.0));
  summary->set("target_not_reached", not_reached);
  summary->set("escape_search_step_fraction", steps > 0.0 ? search_steps / steps : kNaN);
}

}  // namespace continuum_navigation
