#include "continuum_navigation/task_combination.hpp"

#include "continuum_navigation/combination_paper_sum.hpp"
#include "continuum_navigation/combination_priority.hpp"
#include "continuum_navigation/combination_qp.hpp"

#include <stdexcept>

namespace continuum_navigation {

std::unique_ptr<TaskCombination> makeTaskCombination(const AvoidanceParameters& parameters) {
  switch (parameters.combination) {
    case AvoidanceParameters::Combination::PaperSum:
      return std::make_unique<PaperSumCombination>(parameters);
    case AvoidanceParameters::Combination::Priority:
      return std::make_unique<PriorityCombination>(parameters);
    case AvoidanceParameters::Combination::Qp:
      return std::make_unique<QpCombination>(parameters);
  }
  throw std::invalid_argument("unknown avoidance.combination");
}

std::vector<std::size_t> activeObstacles(AvoidanceDiagnostics* diag, Eigen::Index m) {
  std::vector<std::size_t> active;
  active.reserve(diag->obstacles.size());
  for (std::size_t i = 0; i < diag->obstacles.size(); ++i) {
    diag->obstacles[i].tendon_velocity = Eigen::VectorXd::Zero(m);
    if (diag->obstacles[i].active) active.push_back(i);
  }
  return active;
}

}  // namespace continuum_navigation
