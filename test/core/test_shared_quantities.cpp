// One home per physical quantity: the control period, tendon and velocity limits and body
// radius set anywhere (home or copy) reach every part, and two different values are refused.
#include "continuum_navigation/shared_quantities.hpp"

#include "continuum_navigation/avoidance_parameters.hpp"
#include "continuum_navigation/estimator_parameters.hpp"
#include "continuum_navigation/manipulator_parameters.hpp"
#include "continuum_navigation/simulation/evaluator.hpp"
#include "continuum_navigation/simulation/plant.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>

using namespace continuum_navigation;

namespace {
/// The message of the std::invalid_argument that f throws ("" if none).
template <typename F>
std::string errorOf(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

/// The evaluator's parameter table of one scenario, with `--set` style overrides resolved.
struct ScenarioTable {
  explicit ScenarioTable(const std::string& name) : scenario(makeScenario(name)) {
    config.bind(&table);
    scenario->bindParameters(&table);
  }
  void set(const std::string& key, const std::string& value) { table.set(key, value); }
  std::unique_ptr<Scenario> scenario;
  EvaluationConfig config;
  ParameterTable table;
};
}  // namespace

TEST(SharedQuantities, EveryCopyHasTheHomeDefault) {
  // One default per quantity: a part built from its own defaults agrees with every other.
  EXPECT_NO_THROW(requireSharedQuantitiesAgree({sharedFields(ManipulatorParameters{}),
                                                sharedFields(PlantParameters{}),
                                                sharedFields(EstimatorParameters{}),
                                                sharedFields(AvoidanceParameters{})}));
  const std::map<std::string, double> avoidance = sharedFields(AvoidanceParameters{});
  EXPECT_EQ(avoidance.size(), 5u);  // dt, tendon_min, tendon_max, tendon_velocity_max, body_radius
  EXPECT_EQ(sharedFields(EstimatorParameters{}).count("estimator.dt"), 1u);
}

TEST(SharedQuantities, ACopySetsTheHomeAndEveryOtherCopy) {
  const std::map<std::string, double> values = resolveSharedQuantities({{"plant.dt", 0.01}});
  for (const char* key : {"manipulator.dt", "plant.dt", "estimator.dt", "avoidance.dt"}) {
    ASSERT_EQ(values.count(key), 1u) << key;
    EXPECT_EQ(values.at(key), 0.01) << key;
  }
  EXPECT_EQ(values.count("manipulator.tendon_max"), 0u);  // not set: nothing to change
  AvoidanceParameters avoidance;
  applySharedQuantities(values, &avoidance);
  EXPECT_EQ(avoidance.dt, 0.01);
  EXPECT_EQ(avoidance.tendon_max, 0.03);
}

TEST(SharedQuantities, TwoDifferentValuesAreRefusedNamingBoth) {
  EXPECT_NO_THROW(resolveSharedQuantities({{"plant.dt", 0.01}, {"avoidance.dt", 0.01}}));
  const std::string message = errorOf([] {
    resolveSharedQuantities({{"manipulator.body_radius", 0.02}, {"avoidance.body_radius", 0.01}});
  });
  EXPECT_NE(message.find("'manipulator.body_radius' = 0.02"), std::string::npos) << message;
  EXPECT_NE(message.find("'avoidance.body_radius' = 0.01"), std::string::npos) << message;
  EXPECT_NE(message.find("body radius"), std::string::npos) << message;
}

TEST(SharedQuantities, SetReachesPlantEstimatorAndController) {
  ScenarioTable t("obstacle_bottom");
  t.set("plant.dt", "0.01");
  t.set("plant.tendon_max", "0.02");
  t.set("manipulator.tendon_velocity_max", "0.04");
  t.set("avoidance.body_radius", "0.012");
  t.table.resolveSharedQuantities();
  for (const char* key : {"manipulator.dt", "plant.dt", "estimator.dt", "avoidance.dt"}) {
    EXPECT_EQ(t.table.get(key), "0.01") << key;
  }
  EXPECT_EQ(t.table.get("avoidance.tendon_max"), "0.02");
  EXPECT_EQ(t.table.get("avoidance.tendon_velocity_max"), "0.04");
  EXPECT_EQ(t.table.get("manipulator.body_radius"), "0.012");
  EXPECT_EQ(t.config.estimator.dt, 0.01);
  EXPECT_EQ(t.config.plant.tendon_max, 0.02);
  EXPECT_NO_THROW(t.scenario->validate(t.config));
}

TEST(SharedQuantities, ConflictingSetsAreRefused) {
  ScenarioTable t("obstacle_bottom");
  t.set("plant.dt", "0.01");
  t.set("avoidance.dt", "0.025");
  const std::string message = errorOf([&] { t.table.resolveSharedQuantities(); });
  EXPECT_NE(message.find("'plant.dt' = 0.01"), std::string::npos) << message;
  EXPECT_NE(message.find("'avoidance.dt' = 0.025"), std::string::npos) << message;
  EXPECT_NE(message.find("'manipulator.dt'"), std::string::npos) << message;
}

TEST(SharedQuantities, AConfigurationBuiltInCodeMustAgree) {
  EvaluationConfig config;
  config.plant.dt = 0.01;  // the estimator and the home keep 0.025
  const std::string message = errorOf([&] { config.validate(); });
  EXPECT_NE(message.find("control period"), std::string::npos) << message;
  config.manipulator.dt = config.estimator.dt = 0.01;
  EXPECT_NO_THROW(config.validate());
}

TEST(SharedQuantities, TheHomeIsValidated) {
  ManipulatorParameters m;
  m.dt = 0.0;
  EXPECT_NE(errorOf([&] { m.validate(); }).find("'manipulator.dt' = 0"), std::string::npos);
  m = ManipulatorParameters{};
  m.tendon_min = -m.segment_length;  // a tendon of zero length
  EXPECT_NE(errorOf([&] { m.validate(); }).find("'manipulator.tendon_min'"), std::string::npos);
  m = ManipulatorParameters{};
  m.body_radius = -1.0;
  EXPECT_NE(errorOf([&] { m.validate(); }).find("'manipulator.body_radius'"), std::string::npos);
}
