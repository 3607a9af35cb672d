#include "continuum_navigation/simulation/obstacle_scenario.hpp"

#include "continuum_navigation/simulation/closed_loop_trial.hpp"
#include "continuum_navigation/simulation/true_body.hpp"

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
/// Body: ChainState or TrueBody (numSegments via segments, pose and position of backbone points).
template <class Body>
double backboneDistance(const Body& body, int segments, const Eigen::Vector3d& point) {
  constexpr int kSamples = 60;  // per segment: < 2 mm apart for 0.12 m segments
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < segments; ++i) {
    for (int k = 0; k <= kSamples; ++k) {
      best =
          std::min(best, (body.position({i, static_cast<double>(k) / kSamples}) - point).norm());
    }
  }
  return best;
}

Eigen::Isometry3d basePose(const ChainState& chain) { return chain.segmentBase(0); }
Eigen::Isometry3d basePose(const TrueBody& body) { return body.pose({0, 0.0}); }

template <class Body>
Obstacle placeObstacleOn(ObstacleAim* aim, const Body& true_body, int segments,
                         const ObstacleScenarioParameters& s, double rho0, double body_radius,
                         int index) {
  const Eigen::Isometry3d pose = true_body.pose({aim->segment, aim->fraction});
  const Eigen::Vector3d b = pose.translation();
  const Eigen::Vector3d tangent = pose.linear().col(2);
  // The first base_keepout of the base axis: the body near its fixed base hugs it in any pose.
  const Eigen::Isometry3d base = basePose(true_body);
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
    while (backboneDistance(true_body, segments, start) - s.obstacle_radius - body_radius < rho0 &&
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

}  // namespace

Obstacle placeObstacle(ObstacleAim* aim, const ChainState& true_chain,
                       const ObstacleScenarioParameters& s, double rho0, double body_radius,
                       int index) {
  return placeObstacleOn(aim, true_chain, true_chain.numSegments(), s, rho0, body_radius, index);
}

Obstacle placeObstacle(ObstacleAim* aim, const TrueBody& true_body,
                       const ObstacleScenarioParameters& s, double rho0, double body_radius,
                       int index) {
  return placeObstacleOn(aim, true_body, true_body.numSegments(), s, rho0, body_radius, index);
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
  ClosedLoopTask task;
  task.task.mode = ScenarioMode::kAvoidance;
  task.task.target = s.target.isZero() ? defaultTarget(kinematics) : s.target;
  task.aims = std::move(aims);
  task.placement = s;
  return makeClosedLoopTrial(kinematics, avoidance_, setup, std::move(task), config.plant.dt);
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
  summarizeClosedLoop(trials, summary);
}

}  // namespace continuum_navigation
