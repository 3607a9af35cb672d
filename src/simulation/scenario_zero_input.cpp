// Scenario zero_input (Figs. 3 and 4): u = 0, random true state, random initial estimate.
#include "continuum_navigation/simulation/evaluator.hpp"

namespace continuum_navigation {
namespace {

class ZeroInputTrial : public ScenarioTrial {
 public:
  explicit ZeroInputTrial(int size) : zero_(Eigen::VectorXd::Zero(size)) {}
  Eigen::VectorXd command(const StepContext& ctx) override {
    (void)ctx;
    return zero_;
  }

 private:
  Eigen::VectorXd zero_;
};

class ZeroInputScenario : public Scenario {
 public:
  void bindParameters(ParameterTable* table) override { start_.bind(table); }
  void validate(const EvaluationConfig& config) const override { start_.validate(config); }
  TrialSetup setup(const EvaluationConfig& config, std::mt19937_64* rng) const override {
    return start_.draw(config, rng);
  }
  std::unique_ptr<ScenarioTrial> startTrial(const EvaluationConfig& config, const Kinematics&,
                                            const TrialSetup&, std::mt19937_64*) const override {
    return std::make_unique<ZeroInputTrial>(3 * config.manipulator.num_segments);
  }

 private:
  UniformStart start_;
};

}  // namespace
}  // namespace continuum_navigation

using continuum_navigation::ZeroInputScenario;
CONTINUUM_NAVIGATION_REGISTER_SCENARIO(ZeroInputScenario, "zero_input",
                                       "Figs. 3-4: u = 0, true state and initial estimate uniform "
                                       "in +-scenario.initial_*_range")
