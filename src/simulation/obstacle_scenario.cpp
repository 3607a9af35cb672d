#include "continuum_navigation/simulation/obstacle_scenario.hpp"

#include "continuum_navigation/collision_world.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/segment_kinematics.hpp"
#include "continuum_navigation/shared_quantities.hpp"
#include "continuum_navigation/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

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

ObstacleTrialResult runObstacleTrial(const Kinematics& kinematics,
                                     const ObstacleTrialConfig& config, std::uint64_t seed,
                                     std::vector<ObstacleTrialSample>* timeseries) {
  const ObstacleScenarioParameters& s = config.scenario;
  s.validate();
  config.avoidance.validate();
  validation::requireInRange("scenario.miss_max", s.miss_max, 0.0,
                             s.obstacle_radius + config.avoidance.body_radius);
  const int big_n = kinematics.numSegments();
  if (config.kind == ObstacleScenarioKind::kMulti && big_n < 3) {
    throw std::invalid_argument("obstacles_multi needs 3 segments, manipulator.num_segments = " +
                                std::to_string(big_n));
  }
  const double dt = config.plant.dt;
  const double L = kinematics.parameters().segment_length;

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };

  // Random draws, all at the start so that a trial depends on its seed only.
  Eigen::VectorXd q0(kinematics.stateSize());
  for (Eigen::Index i = 0; i < q0.size(); ++i) {
    q0[i] = uniform(-s.initial_state_range, s.initial_state_range);
  }
  q0 = q0.cwiseMax(config.plant.tendon_min).cwiseMin(config.plant.tendon_max);
  Eigen::VectorXd init(kinematics.stateSize());
  for (Eigen::Index i = 0; i < init.size(); ++i) {
    init[i] = uniform(-s.initial_estimate_range, s.initial_estimate_range);
  }
  ObstacleTrialResult result;
  double end_time = 0.0;
  for (const AimRange& range : aimRanges(config.kind, s)) {
    ObstacleAim aim;
    aim.segment = range.segment;
    aim.fraction = uniform(range.fraction_min, range.fraction_max);
    aim.spawn_time = uniform(s.spawn_time_min, s.spawn_time_max);
    aim.speed = uniform(s.speed_min, s.speed_max);
    aim.azimuth = uniform(0.0, 2.0 * M_PI);
    aim.elevation = uniform(-s.elevation_max, s.elevation_max);
    aim.miss = uniform(-s.miss_max, s.miss_max);
    end_time = std::max(end_time, aim.spawn_time + 2.0 * s.approach_distance / aim.speed);
    result.aims.push_back(aim);
  }
  end_time += s.settle_time;
  const Eigen::Vector3d target = s.target.isZero() ? defaultTarget(kinematics) : s.target;

  Plant plant(config.plant, L, q0);
  TrackerParameters tracker_parameters = config.tracker;
  tracker_parameters.seed = seed * 2654435761ULL + 1;
  EmTracker tracker(kinematics, tracker_parameters);
  MultiStageEkf estimator(kinematics, config.estimator);
  estimator.reset(init);
  AvoidanceController controller(kinematics, config.avoidance);
  CollisionWorld true_world(kinematics, config.avoidance.body_radius);
  ChainState true_chain(kinematics, q0);

  std::vector<Obstacle> placed;
  result.obstacle_min_clearance.assign(result.aims.size(), kInf);
  std::vector<bool> spawned(result.aims.size(), false);
  std::vector<std::size_t> placed_aim;  // aim index of each placed obstacle
  long steps = static_cast<long>(std::ceil(end_time / dt));
  result.min_clearance = kInf;
  result.time_to_target = kNaN;
  result.gate_open_time = kNaN;
  AvoidanceDiagnostics diag;
  bool first_spawn = true;
  for (long k = 0; k < steps; ++k) {
    const double t = k * dt;
    for (std::size_t a = 0; a < result.aims.size(); ++a) {
      if (!spawned[a] && t >= result.aims[a].spawn_time) {
        spawned[a] = true;
        placed.push_back(placeObstacle(&result.aims[a], true_chain, s, config.avoidance.rho0,
                                       config.avoidance.body_radius, static_cast<int>(a)));
        // A start moved back delays the pass: the trial still ends settle_time after it.
        const ObstacleAim& aim = result.aims[a];
        steps = std::max(
            steps, static_cast<long>(std::ceil(
                       (aim.spawn_time + (2.0 * s.approach_distance + aim.extension) / aim.speed +
                        s.settle_time) /
                       dt)));
        placed_aim.push_back(a);
        if (first_spawn) result.gate_open_at_spawn = std::isfinite(result.gate_open_time);
        first_spawn = false;
      }
    }
    // Fig. 2: the controller sees the estimate and the obstacles, never the true state.
    const std::vector<Obstacle> now = obstaclesAt(placed, t);
    const Eigen::VectorXd u =
        controller.step(estimator.state(), estimator.estimationError(), target, now, &diag);
    if (diag.gate > 0.0 && std::isnan(result.gate_open_time)) result.gate_open_time = t;
    if (diag.limits.length_limited > 0 || diag.limits.velocity_scale < 1.0 ||
        diag.limits.velocity_limited > 0 || diag.limits.saturated > 0) {
      ++result.limit_steps;
    }
    if (diag.escape_searched) ++result.escape_search_steps;
    if (diag.escaping) ++result.escape_steps;
    plant.step(u);
    const TrackerFrame frame = tracker.measure(plant.state());
    estimator.step(u, frame);

    // Metrics on the TRUE body at t + dt.
    const double t1 = (k + 1) * dt;
    true_chain.update(plant.state());
    true_world.updateBody(true_chain);
    const std::vector<Obstacle> next = obstaclesAt(placed, t1);
    true_world.setObstacles(next);
    const Eigen::Vector3d tip = true_chain.position(tipOf(big_n - 1));
    const double tip_error = (tip - target).norm();
    if (std::isnan(result.time_to_target) && tip_error < s.target_tolerance) {
      result.time_to_target = t1;
    }
    ObstacleTrialSample sample;
    if (timeseries) {
      sample.t = t1;
      sample.true_state = plant.state();
      sample.estimated_state = estimator.fullState();
      sample.active_segments = estimator.activeSegments();
      sample.epsilon = estimator.estimationError();
      sample.gate = diag.gate;
      sample.command = u;
      sample.escape_searched = diag.escape_searched;
      sample.escaping = diag.escaping;
      sample.true_tip = tip;
      sample.estimated_tip = estimator.tipPositions().tail<3>();
      const std::size_t na = result.aims.size();
      sample.obstacle_centres.assign(na, Eigen::Vector3d::Constant(kNaN));
      sample.true_clearance.assign(na, kNaN);
      sample.estimated_rho.assign(na, kNaN);
      sample.psp_index.assign(na, -1);
      sample.true_body = true_world.samplePositions();
      const ChainState estimated_chain(kinematics, sample.estimated_state);
      for (const BackbonePoint& point : kinematics.backboneSamples()) {
        sample.estimated_body.push_back(estimated_chain.position(point));
      }
    }
    for (std::size_t i = 0; i < next.size(); ++i) {
      const double clearance = true_world.clearance(i);
      result.min_clearance = std::min(result.min_clearance, clearance);
      if (clearance <= 0.0) result.collision = true;
      // Obstacles are placed in spawn order, which need not be the order of the aims.
      const std::size_t a = placed_aim[i];
      result.obstacle_min_clearance[a] = std::min(result.obstacle_min_clearance[a], clearance);
      if (timeseries) {
        sample.obstacle_centres[a] = next[i].pose.translation();
        sample.true_clearance[a] = clearance;
        if (i < diag.obstacles.size()) {
          sample.estimated_rho[a] = diag.obstacles[i].rho;
          sample.psp_index[a] = diag.obstacles[i].psp_index;
        }
      }
    }
    if (timeseries) timeseries->push_back(std::move(sample));
    if (k + 1 == steps) result.final_tip_error = tip_error;
  }
  result.duration = steps * dt;
  result.control_steps = static_cast<int>(steps);
  return result;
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

ObstacleTrialConfig ObstacleScenario::trialConfig(const EvaluationConfig& config) const {
  ObstacleTrialConfig c;
  c.kind = kind_;
  c.scenario = scenario_;
  c.plant = config.plant;
  c.tracker = config.tracker;
  c.estimator = config.estimator;
  c.avoidance = avoidance_;
  return c;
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

void ObstacleScenario::runTrial(const TrialInput& input, TrialResult* result,
                                Timeseries* timeseries) const {
  const ObstacleTrialConfig c = trialConfig(*input.config);
  std::vector<ObstacleTrialSample> samples;
  const ObstacleTrialResult r =
      runObstacleTrial(*input.kinematics, c, input.seed, timeseries ? &samples : nullptr);
  result->index = input.index;
  result->seed = input.seed;
  Metrics& m = result->metrics;
  m.set("collision", r.collision ? 1.0 : 0.0);
  m.set("min_clearance", r.min_clearance);
  m.set("final_tip_error", r.final_tip_error);
  m.set("time_to_target", r.time_to_target);
  m.set("gate_open_time", r.gate_open_time);
  m.set("gate_open_at_spawn", r.gate_open_at_spawn ? 1.0 : 0.0);
  m.set("limit_steps", r.limit_steps);
  m.set("escape_search_steps", r.escape_search_steps);
  m.set("escape_steps", r.escape_steps);
  m.set("control_steps", r.control_steps);
  m.set("duration", r.duration);
  int moved = 0, turned = 0;
  for (const ObstacleAim& aim : r.aims) {
    moved += aim.extension > 0.0 ? 1 : 0;
    turned += aim.turns > 0 ? 1 : 0;
  }
  m.set("starts_moved_back", moved);
  m.set("paths_turned", turned);
  for (std::size_t a = 0; a < r.aims.size(); ++a) {
    m.set("min_clearance_" + std::to_string(a), r.obstacle_min_clearance[a]);
  }
  if (timeseries) {
    const Eigen::Vector3d target =
        c.scenario.target.isZero() ? defaultTarget(*input.kinematics) : c.scenario.target;
    *timeseries = toTimeseries(samples, target);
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

Timeseries toTimeseries(const std::vector<ObstacleTrialSample>& samples,
                        const Eigen::Vector3d& target) {
  Timeseries ts;
  if (samples.empty()) return ts;
  const ObstacleTrialSample& first = samples.front();
  const Eigen::Index m = first.true_state.size();
  const std::size_t obstacles = first.true_clearance.size();
  const std::size_t body = first.true_body.size();
  const char* xyz[] = {"x", "y", "z"};
  std::vector<std::string>& c = ts.columns;
  c = {"t", "active_segments", "epsilon", "gate"};
  for (Eigen::Index j = 0; j < m; ++j) c.push_back("q_" + std::to_string(j));
  for (Eigen::Index j = 0; j < m; ++j) c.push_back("q_hat_" + std::to_string(j));
  for (Eigen::Index j = 0; j < m; ++j) c.push_back("u_" + std::to_string(j));
  c.push_back("escape_searched");
  c.push_back("escaping");
  for (const char* a : xyz) c.push_back(std::string("tip_") + a);
  for (const char* a : xyz) c.push_back(std::string("tip_hat_") + a);
  for (const char* a : xyz) c.push_back(std::string("target_") + a);
  for (std::size_t k = 0; k < obstacles; ++k) {
    const std::string o = "obstacle_" + std::to_string(k) + "_";
    for (const char* a : xyz) c.push_back(o + a);
    c.push_back(o + "clearance");
    c.push_back(o + "rho_hat");
    c.push_back(o + "psp");
  }
  for (std::size_t k = 0; k < body; ++k) {
    for (const char* a : xyz) c.push_back("body_" + std::to_string(k) + "_" + a);
  }
  for (std::size_t k = 0; k < body; ++k) {
    for (const char* a : xyz) c.push_back("body_hat_" + std::to_string(k) + "_" + a);
  }
  for (const ObstacleTrialSample& s : samples) {
    std::vector<double> row = {s.t, double(s.active_segments), s.epsilon, s.gate};
    for (Eigen::Index j = 0; j < m; ++j) row.push_back(s.true_state[j]);
    for (Eigen::Index j = 0; j < m; ++j) row.push_back(s.estimated_state[j]);
    for (Eigen::Index j = 0; j < m; ++j) row.push_back(s.command[j]);
    row.push_back(s.escape_searched ? 1.0 : 0.0);
    row.push_back(s.escaping ? 1.0 : 0.0);
    for (int a = 0; a < 3; ++a) row.push_back(s.true_tip[a]);
    for (int a = 0; a < 3; ++a) row.push_back(s.estimated_tip[a]);
    for (int a = 0; a < 3; ++a) row.push_back(target[a]);
    for (std::size_t k = 0; k < obstacles; ++k) {
      for (int a = 0; a < 3; ++a) row.push_back(s.obstacle_centres[k][a]);
      row.push_back(s.true_clearance[k]);
      row.push_back(s.estimated_rho[k]);
      row.push_back(s.psp_index[k] < 0 ? kNaN : double(s.psp_index[k]));
    }
    for (const Eigen::Vector3d& p : s.true_body) row.insert(row.end(), p.data(), p.data() + 3);
    for (const Eigen::Vector3d& p : s.estimated_body) {
      row.insert(row.end(), p.data(), p.data() + 3);
    }
    ts.rows.push_back(std::move(row));
  }
  return ts;
}

}  // namespace continuum_navigation
