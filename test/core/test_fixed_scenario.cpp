// Fixed scenarios (config/scenarios/): the parser shared by the ROS plant simulator and
// `evaluate --scenario-file`, the circle of Fig. 5, and a fixed scenario run by the evaluator.
#include "continuum_navigation/simulation/closed_loop_trial.hpp"
#include "continuum_navigation/simulation/fixed_scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace continuum_navigation;

namespace {
std::string errorOf(const std::string& yaml) {
  try {
    parseFixedScenario(yaml, 3);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

EvaluationResult evaluate(const FixedScenario& fixed, int trials, int timeseries_trial = -1) {
  std::unique_ptr<Scenario> scenario = makeFixedScenarioEvaluation(fixed);
  EvaluationConfig config;
  ParameterTable table;
  config.bind(&table);
  scenario->bindParameters(&table);
  EvaluationOptions options;
  options.scenario_name = "file:" + fixed.name;
  options.trials = trials;
  options.threads = 2;
  options.timeseries_trial = timeseries_trial;
  return runEvaluation(*scenario, config, options);
}
}  // namespace

TEST(FixedScenario, ReadsEveryShippedFile) {
  for (const char* name :
       {"zero_input", "circle", "obstacle_bottom", "obstacle_middle", "obstacles_multi"}) {
    const FixedScenario s = readFixedScenario(std::string("config/scenarios/") + name + ".yaml", 3);
    EXPECT_EQ(s.name, name);
    EXPECT_GT(s.duration, 0.0) << name;
    EXPECT_EQ(s.initial_state.size(), 9) << name;
  }
  const FixedScenario middle = readFixedScenario("config/scenarios/obstacle_middle.yaml", 3);
  EXPECT_EQ(middle.mode, ScenarioMode::kAvoidance);
  ASSERT_EQ(middle.obstacles.size(), 1u);
  EXPECT_EQ(middle.obstacles[0].linear_velocity, Eigen::Vector3d(-0.01, 0.0, 0.0));
  EXPECT_EQ(readFixedScenario("config/scenarios/circle.yaml", 3).mode, ScenarioMode::kCircle);
}

TEST(FixedScenario, NamesTheKeyOfEveryError) {
  EXPECT_NE(errorOf("scenario: {durration: 3}").find("'scenario.durration' is unknown"),
            std::string::npos);
  EXPECT_NE(errorOf("scenario: {mode: dance}").find("'scenario.mode'"), std::string::npos);
  EXPECT_NE(errorOf("scenario: {initial_state: [0, 0]}").find("2 entries, expected 9"),
            std::string::npos);
  EXPECT_NE(errorOf("scenario: {target: [0, 0]}").find("'scenario.target' has 2 entries"),
            std::string::npos);
  EXPECT_NE(errorOf("scenario: {circle: {radius: -1}}").find("'scenario.circle.radius' = -1"),
            std::string::npos);
  EXPECT_NE(errorOf("scenario: {obstacles: [{shape: sphere, dimensions: [0.01], speed: 1}]}")
                .find("'scenario.obstacles[0].speed' is unknown"),
            std::string::npos);
  EXPECT_NE(errorOf("scenario: {duration: fast}").find("'scenario.duration' = 'fast'"),
            std::string::npos);
  EXPECT_NE(errorOf("other: {}").find("expected a group 'scenario:'"), std::string::npos);
  // A caller's own names (the ROS parameter names of the plant simulator).
  try {
    parseFixedScenario("{durration: 3}", 3, [](const std::string& k) { return "/p/scenario/" + k; },
                       /*group_only=*/true);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("/p/scenario/durration"), std::string::npos);
  }
}

TEST(FixedScenario, CircleVelocityIsTheDerivativeOfItsPosition) {
  CircleTrajectory c;
  c.centre = Eigen::Vector3d(0.01, -0.02, 0.3);
  c.radius = 0.04;
  c.period = 7.0;
  c.start_time = 1.5;
  EXPECT_NEAR((c.position(1.5) - (c.centre + Eigen::Vector3d(0.04, 0.0, 0.0))).norm(), 0.0, 1e-15);
  EXPECT_NEAR((c.position(1.5 + 7.0 / 4) - (c.centre + Eigen::Vector3d(0.0, 0.04, 0.0))).norm(),
              0.0, 1e-15);
  for (const double t : {0.0, 2.0, 5.3}) {
    const double h = 1e-6;
    const Eigen::Vector3d numeric = (c.position(t + h) - c.position(t - h)) / (2.0 * h);
    EXPECT_NEAR((c.velocity(t) - numeric).norm(), 0.0, 1e-9) << t;
  }
  FixedScenario s;
  s.mode = ScenarioMode::kCircle;
  s.circle = c;
  Eigen::Vector3d p, v;
  ASSERT_TRUE(s.targetAt(2.0, &p, &v));
  EXPECT_EQ(p, c.position(2.0));
  s.mode = ScenarioMode::kZero;
  EXPECT_FALSE(s.targetAt(2.0, &p, &v));
}

TEST(FixedScenario, TheEvaluatorRunsAScenarioFile) {
  const FixedScenario middle = readFixedScenario("config/scenarios/obstacle_middle.yaml", 3);
  const EvaluationResult r = evaluate(middle, 4);
  EXPECT_EQ(r.summary.get("collisions"), 0.0);
  EXPECT_GT(r.summary.get("min_clearance_min"), 0.0);
  EXPECT_LE(r.summary.get("final_tip_error_p95"), 5e-3);
  // Every trial has the file's length; trials differ in the tracker's noise only.
  EXPECT_DOUBLE_EQ(r.trials[0].metrics.get("duration"), middle.duration);
  EXPECT_NE(r.trials[0].metrics.get("min_clearance"), r.trials[1].metrics.get("min_clearance"));
}

TEST(FixedScenario, ZeroModeCommandsNothing) {
  FixedScenario zero = readFixedScenario("config/scenarios/zero_input.yaml", 3);
  zero.duration = 2.0;
  const EvaluationResult r = evaluate(zero, 1, 0);
  const Timeseries& ts = r.timeseries;
  ASSERT_FALSE(ts.rows.empty());
  for (std::size_t c = 0; c < ts.columns.size(); ++c) {
    if (ts.columns[c].rfind("u_", 0) != 0) continue;
    for (const std::vector<double>& row : ts.rows) ASSERT_EQ(row[c], 0.0) << ts.columns[c];
  }
}

TEST(FixedScenario, TheCircleIsFollowedWithItsVelocity) {
  // After the gate opens, the tip runs on the circle: the feed-forward keeps it from trailing by
  // |p_dot_d| / c = 2 pi r / (period c) = 12.6 mm.
  FixedScenario circle = readFixedScenario("config/scenarios/circle.yaml", 3);
  const EvaluationResult r = evaluate(circle, 1, 0);
  const Timeseries& ts = r.timeseries;
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(
        std::find(ts.columns.begin(), ts.columns.end(), name) - ts.columns.begin());
  };
  double worst = 0.0;
  for (const std::vector<double>& row : ts.rows) {
    if (row[column("t")] < circle.duration - circle.circle.period) continue;  // the last turn
    const Eigen::Vector3d tip(row[column("y_true_3_x")], row[column("y_true_3_y")],
                              row[column("y_true_3_z")]);
    const Eigen::Vector3d target(row[column("target_x")], row[column("target_y")],
                                 row[column("target_z")]);
    worst = std::max(worst, (tip - target).norm());
  }
  EXPECT_LT(worst, 5e-3);
}

TEST(FixedScenario, ReadsTheWorkspace) {
  const std::vector<Obstacle> w = readWorkspace("config/workspace.yaml");
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].id, "plate");
  EXPECT_TRUE(w[0].touches_base);
  EXPECT_GT(w[0].range_of_influence, 0.0);
  EXPECT_EQ(w[0].linear_velocity, Eigen::Vector3d::Zero());
  const std::vector<Obstacle> turned = parseWorkspace(
      "workspace: {obstacles: [{id: bar, shape: cylinder, dimensions: [0.01, 0.2],"
      " position: [0.1, 0, 0.1], orientation: [1.5707963267948966, 0, 0]}]}");
  ASSERT_EQ(turned.size(), 1u);
  EXPECT_FALSE(turned[0].touches_base);
  EXPECT_EQ(turned[0].range_of_influence, 0.0);  // the controller's rho0
  // Rolled 90 deg about x: the cylinder's axis lies along -y.
  EXPECT_TRUE(turned[0].pose.linear().col(2).isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(FixedScenario, TheWorkspaceHoldsStaticObstaclesOnly) {
  const auto error = [](const std::string& yaml) {
    try {
      parseWorkspace(yaml);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("workspace: {obstacles: [{id: a, velocity: [0.1, 0, 0]}]}")
                .find("'workspace.obstacles[0].velocity' is unknown"),
            std::string::npos);
  EXPECT_NE(error("workspace: {obstacles: [{id: a, touches_base: maybe}]}")
                .find("'workspace.obstacles[0].touches_base' is not true or false"),
            std::string::npos);
  EXPECT_NE(error("workspace: {obstacles: [{id: a, range_of_influence: -0.01}]}")
                .find("obstacle 'a'.range_of_influence = -0.01 m is out of range"),
            std::string::npos);
  EXPECT_NE(error("workspace: {walls: []}").find("'workspace.walls' is unknown"),
            std::string::npos);
  EXPECT_NE(error("obstacles: []").find("expected a group 'workspace:'"), std::string::npos);
}
