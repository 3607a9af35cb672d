// Google Benchmark for the avoidance controller (issue 4: one control step -- FK of the PSPs, FCL
// distance to one sphere, Eq. 14 -- for N = 3 in <= 20 us).
// Run: .catkin_ws/devel/lib/continuum_navigation/bench_avoidance
#include "continuum_navigation/avoidance_controller.hpp"

#include <benchmark/benchmark.h>

using namespace continuum_navigation;

namespace {
Eigen::VectorXd benchState() {
  Eigen::VectorXd q(9);
  q << 0.004, -0.003, -0.001, -0.002, 0.004, -0.002, 0.001, 0.002, -0.003;
  return q;
}
// Argument 0: the paper's Eq. 14 (paper_sum, no centering, no look-ahead, no sideways escape);
// 1: the default (qp, centering, 0.5 s look-ahead, sideways escape); 2: the previous default
// (priority, centering, 1 s look-ahead).
AvoidanceParameters parametersFor(const benchmark::State& state) {
  AvoidanceParameters p;
  if (state.range(0) == 0) {
    p.combination = AvoidanceParameters::Combination::PaperSum;
    p.centering_gain = 0.0;
    p.prediction_horizon = 0.0;
    p.lateral_escape = 0.0;
  } else if (state.range(0) == 2) {
    p.combination = AvoidanceParameters::Combination::Priority;
    p.prediction_horizon = 1.0;
    p.lateral_escape = 0.0;
  }
  return p;
}
// The spheres approach the body at 2 cm/s, as in the evaluator's scenarios (the look-ahead then
// measures rho to a capsule).
const Eigen::Vector3d kApproach(-0.02, 0.0, 0.0);
}  // namespace

/// One full step with one sphere inside rho0 of the middle segment (repulsion active).
static void BM_ControlStepOneSphere(benchmark::State& state) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceController controller(kinematics, parametersFor(state));
  const Eigen::VectorXd q = benchState();
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d target = chain.position(tipOf(2)) + Eigen::Vector3d(0.01, 0.0, 0.0);
  const std::vector<Obstacle> obstacles = {Obstacle::sphere(
      "s", 0.01, chain.position({1, 0.5}) + Eigen::Vector3d(0.04, 0.0, 0.0), kApproach)};
  for (auto _ : state) {
    Eigen::VectorXd u = controller.step(q, 0.0, target, obstacles);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_ControlStepOneSphere)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

/// Same with three spheres (obstacles_multi).
static void BM_ControlStepThreeSpheres(benchmark::State& state) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceController controller(kinematics, parametersFor(state));
  const Eigen::VectorXd q = benchState();
  const ChainState chain(kinematics, q);
  const Eigen::Vector3d target = chain.position(tipOf(2)) + Eigen::Vector3d(0.01, 0.0, 0.0);
  std::vector<Obstacle> obstacles;
  for (int i = 0; i < 3; ++i) {
    obstacles.push_back(Obstacle::sphere("s" + std::to_string(i), 0.01,
                                         chain.position({i, 0.5}) + Eigen::Vector3d(0, 0.04, 0),
                                         Eigen::Vector3d(0.0, -0.02, 0.0)));
  }
  for (auto _ : state) {
    Eigen::VectorXd u = controller.step(q, 0.0, target, obstacles);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_ControlStepThreeSpheres)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

/// FCL part alone: move 30 capsules and query one sphere.
static void BM_BodyDistanceOneSphere(benchmark::State& state) {
  const Kinematics kinematics{ManipulatorParameters{}};
  CollisionWorld world(kinematics, 0.015);
  const ChainState chain(kinematics, benchState());
  world.setObstacles(
      {Obstacle::sphere("s", 0.01, chain.position({1, 0.5}) + Eigen::Vector3d(0.04, 0.0, 0.0))});
  for (auto _ : state) {
    world.updateBody(chain);
    BodyDistance d = world.distance(0);
    benchmark::DoNotOptimize(d.distance);
  }
}
BENCHMARK(BM_BodyDistanceOneSphere)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
