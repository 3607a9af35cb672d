// The evaluator on the Cosserat rod (plant.model: cosserat): the estimation scenarios run on it
// and report what the constant-curvature estimator cannot know (the sensors beside the
// backbone, the shape), the obstacle scenarios measure their clearances on the rod's backbone,
// the constant-curvature plant is as it was.
#include "continuum_navigation/simulation/evaluator.hpp"
#include "continuum_navigation/simulation/true_body.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

using namespace continuum_navigation;

namespace {
double summary(const std::string& scenario_name, const std::string& key,
               const std::function<void(EvaluationConfig*)>& configure) {
  std::unique_ptr<Scenario> scenario = makeScenario(scenario_name);
  EvaluationConfig config;
  ParameterTable table;
  config.bind(&table);
  scenario->bindParameters(&table);
  configure(&config);
  EvaluationOptions options;
  options.scenario_name = scenario_name;
  options.trials = 4;
  options.seed = 1;
  options.threads = 2;
  return runEvaluation(*scenario, config, options).summary.get(key);
}

void cosserat(EvaluationConfig* config) {
  config->plant.model = PlantParameters::Model::kCosserat;
  config->duration = 8.0;
}
}  // namespace

TEST(CosseratPlant, TheEstimatorSeesTheSensorsNotTheBackboneTips) {
  // Zero input, upright: every segment is estimated; the tips are off by about the sensors' 4 mm
  // offset (the estimator puts its tips at the sensors), and more with an 8 mm offset.
  const auto with_offset = [](double offset) {
    return [offset](EvaluationConfig* config) {
      cosserat(config);
      config->cosserat.sensor_offset_y = offset;
    };
  };
  EXPECT_EQ(summary("zero_input", "fully_active_fraction", with_offset(0.004)), 1.0);
  const double tip_4mm = summary("zero_input", "final_tip_error_max_p50", with_offset(0.004));
  const double tip_8mm = summary("zero_input", "final_tip_error_max_p50", with_offset(0.008));
  EXPECT_GT(tip_4mm, 0.003);
  EXPECT_LT(tip_4mm, 0.008);
  EXPECT_GT(tip_8mm, tip_4mm + 0.002);
  const double shape = summary("zero_input", "final_shape_error_p50", with_offset(0.004));
  EXPECT_GT(shape, 0.0);
  EXPECT_LT(shape, 0.03);
}

TEST(CosseratPlant, TheCircleRunsOnTheRodMountedHorizontally) {
  const double tip = summary("circle", "final_tip_error_max_p50", [](EvaluationConfig* config) {
    cosserat(config);
    config->cosserat.gravity_z = 0.0;
    config->cosserat.gravity_x = -9.81;
  });
  EXPECT_GT(tip, 0.0);
  EXPECT_LT(tip, 0.05);
}

TEST(CosseratPlant, ObstacleClearancesAreTheRodsOwn) {
  // Mounted horizontally the rod sags away from its constant-curvature chain: the same scenario
  // measures other clearances on it (obstacles aimed at the rod's own backbone).
  const auto off = [](bool rod) {
    return [rod](EvaluationConfig* config) {
      if (rod) {
        cosserat(config);
        config->cosserat.gravity_z = 0.0;
        config->cosserat.gravity_x = -9.81;
      }
      config->duration = 8.0;
    };
  };
  const double chain = summary("obstacle_middle", "min_clearance_p50", off(false));
  const double rod = summary("obstacle_middle", "min_clearance_p50", off(true));
  EXPECT_TRUE(std::isfinite(rod));
  EXPECT_GT(std::abs(rod - chain), 1e-3);
}

TEST(CosseratPlant, ATrialWithoutAnEquilibriumIsCountedNotTheEndOfTheRun) {
  // Mounted horizontally the fixed point needs several iterations: with one allowed, every rod
  // solve fails. The run still completes, counting each trial as plant-failed.
  std::unique_ptr<Scenario> scenario = makeScenario("zero_input");
  EvaluationConfig config;
  ParameterTable table;
  config.bind(&table);
  scenario->bindParameters(&table);
  cosserat(&config);
  config.cosserat.gravity_z = 0.0;
  config.cosserat.gravity_x = -9.81;
  config.cosserat.max_iterations = 1;
  EvaluationOptions options;
  options.scenario_name = "zero_input";
  options.trials = 3;
  options.threads = 2;
  const EvaluationResult result = runEvaluation(*scenario, config, options);
  EXPECT_EQ(result.summary.get("plant_failed_trials"), 3.0);
  EXPECT_EQ(result.summary.get("trials"), 3.0);
  for (const TrialResult& t : result.trials) {
    EXPECT_TRUE(t.plant_failed);
    EXPECT_NE(t.plant_error.find("Cosserat rod"), std::string::npos) << t.plant_error;
  }
  std::ostringstream csv;
  writeCsv(result, csv);
  EXPECT_NE(csv.str().find("plant_failed"), std::string::npos);
  // With the default iterations none fails.
  config.cosserat.max_iterations = 200;
  config.duration = 2.0;
  EXPECT_EQ(runEvaluation(*scenario, config, options).summary.get("plant_failed_trials"), 0.0);
}

TEST(CosseratPlant, TheModelIsAChoiceByName) {
  EXPECT_EQ(PlantParameters::parseModel("cosserat"), PlantParameters::Model::kCosserat);
  EXPECT_EQ(PlantParameters::modelName(PlantParameters::Model::kConstantCurvature),
            "constant_curvature");
  EXPECT_THROW(PlantParameters::parseModel("rigid"), std::invalid_argument);
}

TEST(CosseratPlant, ShapeErrorIsZeroForTheTruthAndTheLargestGapOtherwise) {
  const Kinematics kinematics{ManipulatorParameters{}};
  TrueBody body(kinematics, PlantParameters{}, CosseratRodParameters{});
  Eigen::VectorXd state(9);
  state << 0.004, -0.006, 0.002, -0.005, 0.008, -0.003, 0.006, -0.002, -0.004;
  body.update(state);
  EXPECT_LT(body.shapeError(ChainState(kinematics, state)), 1e-12);
  // The straight arm: the largest gap is at the tip.
  const ChainState straight(kinematics, Eigen::VectorXd::Zero(9));
  const double tip_gap = (body.tipPositions().tail<3>() - straight.tipPositions().tail<3>()).norm();
  EXPECT_NEAR(body.shapeError(straight), tip_gap, 1e-3 * tip_gap);
}

TEST(CosseratPlant, TheTrueBodysCollisionSamplesAreItsBackboneSamples) {
  // What the evaluator's collision check measures: the backbone samples of the chain (stepped
  // along its arcs) or of the rod, at the points of CollisionWorld::samplePoints().
  ManipulatorParameters m;
  const Kinematics kinematics(m);
  Eigen::VectorXd q(9);
  q << 0.01, -0.004, -0.006, 0.0, 0.003, -0.003, -0.008, 0.004, 0.004;
  for (const bool rod : {false, true}) {
    PlantParameters plant;
    if (rod) plant.model = PlantParameters::Model::kCosserat;
    TrueBody body(kinematics, plant, CosseratRodParameters());
    body.update(q);
    std::vector<Eigen::Vector3d> samples;
    body.samplePositions(&samples);
    const std::vector<Eigen::Vector3d> points = body.positions(kinematics.backboneSamples());
    ASSERT_EQ(samples.size(), points.size());
    for (std::size_t k = 0; k < points.size(); ++k) {
      EXPECT_LT((samples[k] - points[k]).norm(), 1e-14) << (rod ? "rod" : "chain") << " " << k;
    }
  }
}
