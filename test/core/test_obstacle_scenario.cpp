// Obstacle-avoidance scenarios of the evaluator on a small trial count: the avoidance goals
// (collisions = 0, final tip error p95 <= 5 mm), the comparison without avoidance, the time
// series, and parameter checks. The 1000-trial figures are in docs/avoidance.md.
#include "continuum_navigation/simulation/obstacle_scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <utility>

using namespace continuum_navigation;

namespace {
EvaluationResult run(const std::string& name, int trials, const std::string& set_key = "",
                     const std::string& set_value = "", int timeseries_trial = -1) {
  std::unique_ptr<Scenario> scenario = makeScenario(name);
  EvaluationConfig config;
  ParameterTable table;
  config.bind(&table);
  scenario->bindParameters(&table);
  if (!set_key.empty()) table.set(set_key, set_value);
  EvaluationOptions options;
  options.scenario_name = name;
  options.trials = trials;
  options.seed = 1;
  options.threads = 2;
  options.timeseries_trial = timeseries_trial;
  return runEvaluation(*scenario, config, options);
}
}  // namespace

TEST(ObstacleScenario, AreRegistered) {
  const std::vector<std::string> names = registeredScenarios();
  for (const char* name : {"obstacle_bottom", "obstacle_middle", "obstacles_multi"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  }
}

TEST(ObstacleScenario, BottomAndMiddleMeetTheGoals) {
  for (const char* name : {"obstacle_bottom", "obstacle_middle"}) {
    const EvaluationResult r = run(name, 24);
    EXPECT_EQ(r.summary.get("collisions"), 0.0) << name;
    EXPECT_LE(r.summary.get("final_tip_error_p95"), 5e-3) << name;
    EXPECT_GT(r.summary.get("min_clearance_p5"), 0.0) << name;
    EXPECT_EQ(r.summary.get("target_not_reached"), 0.0) << name;
    EXPECT_GT(r.summary.get("time_to_target_p50"), 0.0) << name;
    // Every trial was gated open (converged estimate) before its obstacle appeared.
    EXPECT_EQ(r.summary.get("gate_open_at_spawn_mean"), 1.0) << name;
  }
}

TEST(ObstacleScenario, MultiMeetsTheGoalsOnASmallBatch) {
  // The default (qp) meets the goals on 24 trials; at 1000 trials per seed it does not always
  // (docs/avoidance/results.md reports the measured rates). The other combinations keep the
  // documented level.
  const EvaluationResult r = run("obstacles_multi", 24);
  EXPECT_EQ(r.summary.get("collisions"), 0.0);
  EXPECT_LE(r.summary.get("final_tip_error_p95"), 5e-3);
  // The escape search (~0.6 ms) runs only in the few steps with a pinned push, counted per trial.
  double searched = 0.0, steps = 0.0;
  for (const TrialResult& t : r.trials) {
    EXPECT_LE(t.metrics.get("escape_steps"), t.metrics.get("escape_search_steps"));
    searched += t.metrics.get("escape_search_steps");
    steps += t.metrics.get("control_steps");
  }
  EXPECT_NEAR(steps, 24 * r.summary.get("duration_mean") / 0.025, 24.0);
  EXPECT_DOUBLE_EQ(r.summary.get("escape_search_step_fraction"), searched / steps);
  EXPECT_LT(r.summary.get("escape_search_step_fraction"), 0.05);
  // Their rates need a larger batch: priority <= 5 %; paper_sum (with the default's other terms)
  // about 7 % of 1000 trials (docs/avoidance.md), <= 10 % here.
  for (const auto& [combination, collisions] :
       {std::pair<const char*, double>{"priority", 0.05}, {"paper_sum", 0.10}}) {
    const EvaluationResult other =
        run("obstacles_multi", 100, "avoidance.combination", combination);
    EXPECT_LE(other.summary.get("collision_fraction"), collisions) << combination;
    EXPECT_LE(other.summary.get("final_tip_error_p95"), 5e-3) << combination;
  }
}

TEST(ObstacleScenario, CommandSmoothingStopsTheFullSpeedReversals) {
  // Three spheres pushing from different sides: the qp's minimiser jumps between vertices of the
  // bounds and the command reverses at full speed in several % of the steps (1000 trials, seed
  // 1: 8.6 %); with avoidance.command_smoothing = 0.5 in about 1 % (docs/avoidance.md).
  const EvaluationResult plain = run("obstacles_multi", 24);
  const EvaluationResult smooth = run("obstacles_multi", 24, "avoidance.command_smoothing", "0.5");
  const double before = plain.summary.get("command_reversal_step_fraction");
  const double after = smooth.summary.get("command_reversal_step_fraction");
  EXPECT_GT(before, 0.03);
  EXPECT_LT(after, 0.3 * before);
  EXPECT_EQ(smooth.summary.get("collisions"), 0.0);
  EXPECT_LE(smooth.summary.get("final_tip_error_p95"), 5e-3);
  EXPECT_EQ(smooth.summary.get("target_not_reached"), 0.0);
  double reversals = 0.0, steps = 0.0;
  for (const TrialResult& t : smooth.trials) {
    reversals += t.metrics.get("command_reversals");
    steps += t.metrics.get("control_steps");
  }
  EXPECT_DOUBLE_EQ(after, reversals / steps);
}

TEST(ObstacleScenario, ObstaclesNeverStartWithinRho0OfTheBody) {
  // With a 1 mm approach every sphere would appear on the body; its start is moved back along
  // its path until it is rho0 from the true body (the trial is lengthened accordingly).
  const EvaluationResult r = run("obstacle_middle", 2, "scenario.approach_distance", "0.001", 0);
  const Timeseries& ts = r.timeseries;
  const auto it = std::find(ts.columns.begin(), ts.columns.end(), "obstacle_0_clearance");
  ASSERT_NE(it, ts.columns.end());
  const std::size_t clearance = static_cast<std::size_t>(it - ts.columns.begin());
  double first = NAN;
  for (const std::vector<double>& row : ts.rows) {
    if (std::isfinite(row[clearance])) {
      first = row[clearance];
      break;
    }
  }
  // rho0 = 70 mm at spawn, less one step of the sphere (<= 0.75 mm) and of the arm.
  EXPECT_GE(first, 0.07 - 0.003);
  EXPECT_EQ(r.trials[0].metrics.get("starts_moved_back"), 1.0);
  EXPECT_EQ(r.summary.get("collisions"), 0.0);
  // The default approach (110 mm) on a resting arm needs no move.
  const EvaluationResult d = run("obstacle_middle", 2);
  EXPECT_EQ(d.trials[0].metrics.get("starts_moved_back"), 0.0);
}

TEST(ObstacleScenario, TheBodyNearTheBaseStaysOnTheBaseAxis) {
  // Why base_keepout removes only unavoidable paths: over the whole tendon range (+-30 mm,
  // corners included) the backbone's first 10 mm stays within 2 mm of the base axis' first 10 mm.
  const Kinematics kinematics{ManipulatorParameters{}};
  const double keepout = ObstacleScenarioParameters{}.base_keepout, limit = 0.03;
  ASSERT_EQ(keepout, 0.01);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uni(-limit, limit);
  double worst = 0.0;
  for (int i = 0; i < 2000 + 27; ++i) {
    Eigen::VectorXd q(kinematics.stateSize());
    for (Eigen::Index j = 0; j < q.size(); ++j) q[j] = uni(rng);
    if (i >= 2000) {  // every corner of segment 1's tendon range (and one with a zero)
      const int c = i - 2000;
      for (int j = 0; j < 3; ++j) q[j] = limit * ((c / (j == 0 ? 1 : j == 1 ? 3 : 9)) % 3 - 1);
    }
    const ChainState chain(kinematics, q);
    const double arc = chain.configuration(0).length;
    for (int k = 0; k <= 20; ++k) {
      const Eigen::Vector3d p = chain.position({0, keepout / arc * k / 20.0});
      worst = std::max(worst, segmentDistance(p, p, Eigen::Vector3d::Zero(),
                                              keepout * Eigen::Vector3d::UnitZ()));
    }
  }
  std::printf("backbone within %.3f mm of the base axis over its first %.0f mm\n", 1e3 * worst,
              1e3 * keepout);
  EXPECT_LT(worst, 2e-3);
  EXPECT_GT(worst, 1e-3);  // the bound is not loose: bending moves it by more than 1 mm
}

TEST(ObstacleScenario, PathsThroughTheBaseAreTurned) {
  const Kinematics kinematics{ManipulatorParameters{}};
  // A body curled back toward its base: segment 2's middle is near the base axis.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  q.head<3>() << 0.03, -0.015, -0.015;
  q.segment<3>(3) << 0.03, -0.015, -0.015;
  const ChainState chain(kinematics, q);
  ObstacleScenarioParameters s;
  const double rho0 = 0.07, body_radius = 0.015, clear = s.obstacle_radius + body_radius;
  const auto clearOfBase = [&](const ObstacleAim& aim, const Obstacle& o) {
    const Eigen::Vector3d start = o.pose.translation(), v = o.linear_velocity;
    const Eigen::Vector3d end =
        start +
        v.normalized() * (2.0 * s.approach_distance + aim.extension + aim.speed * s.settle_time);
    return segmentDistance(start, end, Eigen::Vector3d::Zero(),
                           s.base_keepout * Eigen::Vector3d::UnitZ());
  };
  // Search the aims for some whose path (unturned) runs through the base's keep-out.
  int through = 0, turned_clear = 0, untouched = 0;
  for (int i = 0; i < 72; ++i) {
    for (double elevation : {-0.3, 0.0, 0.3}) {
      ObstacleAim aim;
      aim.segment = 1;
      aim.fraction = 0.5;
      aim.speed = 0.02;
      aim.azimuth = i * M_PI / 36.0;
      aim.elevation = elevation;
      ObstacleScenarioParameters off = s;
      off.base_keepout = 0.0;
      ObstacleAim plain = aim;
      const Obstacle unturned = placeObstacle(&plain, chain, off, rho0, body_radius, 0);
      EXPECT_EQ(plain.turns, 0);
      const Obstacle o = placeObstacle(&aim, chain, s, rho0, body_radius, 0);
      if (clearOfBase(plain, unturned) < clear) {
        ++through;
        EXPECT_GT(aim.turns, 0);
        if (clearOfBase(aim, o) >= clear) ++turned_clear;
      } else {
        ++untouched;
        EXPECT_EQ(aim.turns, 0);
        EXPECT_TRUE(o.pose.translation().isApprox(unturned.pose.translation()));
      }
    }
  }
  EXPECT_GT(through, 0);
  EXPECT_EQ(turned_clear, through);
  EXPECT_GT(untouched, 0);
}

TEST(ObstacleScenario, WithoutAvoidanceTheObstaclesHitTheBody) {
  // The scenarios aim every obstacle at the body: with eta = 0 they collide.
  for (const char* name : {"obstacle_bottom", "obstacle_middle"}) {
    const EvaluationResult r = run(name, 12, "avoidance.eta", "0");
    EXPECT_GE(r.summary.get("collision_fraction"), 0.9) << name;
    EXPECT_LT(r.summary.get("min_clearance_p5"), 0.0) << name;
  }
}

TEST(ObstacleScenario, TimeseriesHoldsBodiesObstaclesAndClearance) {
  const EvaluationResult r = run("obstacle_middle", 2, "", "", 1);
  const Timeseries& ts = r.timeseries;
  ASSERT_FALSE(ts.rows.empty());
  const auto column = [&](const std::string& name) {
    const auto it = std::find(ts.columns.begin(), ts.columns.end(), name);
    EXPECT_NE(it, ts.columns.end()) << name;
    return static_cast<std::size_t>(it - ts.columns.begin());
  };
  const std::size_t clearance = column("obstacle_0_clearance");
  column("body_30_z");
  column("body_hat_30_z");
  column("target_x");
  column("gate");
  // The trial loop's columns come first, as in every scenario; its true tip is the last
  // backbone sample of the true body.
  EXPECT_EQ(ts.columns[2], "estimation_error");
  const std::size_t tip = column("y_true_3_z"), body_tip = column("body_30_z");
  double min_clearance = INFINITY;
  for (const std::vector<double>& row : ts.rows) {
    ASSERT_EQ(row.size(), ts.columns.size());
    if (std::isfinite(row[clearance])) min_clearance = std::min(min_clearance, row[clearance]);
    EXPECT_NEAR(row[tip], row[body_tip], 1e-12);
  }
  EXPECT_NEAR(min_clearance, r.trials[1].metrics.get("min_clearance"), 1e-12);
  // The loop's estimation metrics too.
  EXPECT_TRUE(r.trials[1].metrics.has("state_error_max"));
  EXPECT_TRUE(r.trials[1].metrics.has("tip_rmse"));
}

TEST(ObstacleScenario, RejectsBadParameters) {
  std::unique_ptr<Scenario> scenario = makeScenario("obstacle_bottom");
  EvaluationConfig config;
  ParameterTable table;
  config.bind(&table);
  scenario->bindParameters(&table);
  EXPECT_THROW(table.set("avoidance.eta", "abc"), std::invalid_argument);
  EXPECT_THROW(table.set("avoidance.no_such_field", "1"), std::invalid_argument);
  table.set("scenario.miss_max", "0.05");  // a path that would miss the body anyway
  EXPECT_THROW(scenario->validate(config), std::invalid_argument);
  table.set("scenario.miss_max", "0.02");
  table.set("scenario.speed_min", "0.05");  // above speed_max
  EXPECT_THROW(scenario->validate(config), std::invalid_argument);
  table.set("scenario.speed_min", "0.01");
  table.set("avoidance.rho0", "-1");
  EXPECT_THROW(scenario->validate(config), std::invalid_argument);
  table.set("avoidance.rho0", "0.07");
  EXPECT_NO_THROW(scenario->validate(config));
}
