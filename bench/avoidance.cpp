// Google Benchmark for the avoidance controller (goal: one control step -- FK of the PSPs, FCL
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
// Argument 0: the paper's Eq. 14 (paper_sum, no centering, no look-ahead, no sideways escape, no
// escape from pinned poses); 1: the default (qp, centering, 0.5 s look-ahead, sideways escape,
// escape from pinned poses); 2: the priority combination (centering, 1 s look-ahead); 3: the
// default without the escape search.
AvoidanceParameters parametersFor(const benchmark::State& state) {
  AvoidanceParameters p;
  if (state.range(0) == 0) {
    p.combination = AvoidanceParameters::Combination::PaperSum;
    p.centering_gain = 0.0;
    p.prediction_horizon = 0.0;
    p.lateral_escape = 0.0;
    p.escape_horizon = 0.0;
  } else if (state.range(0) == 2) {
    p.combination = AvoidanceParameters::Combination::Priority;
    p.prediction_horizon = 1.0;
    p.lateral_escape = 0.0;
    p.escape_horizon = 0.0;
  } else if (state.range(0) == 3) {
    p.escape_horizon = 0.0;  // the default without the escape search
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
BENCHMARK(BM_ControlStepOneSphere)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMicrosecond);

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
BENCHMARK(BM_ControlStepThreeSpheres)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Unit(benchmark::kMicrosecond);

/// A pinned step (the recorded pinned pose of test_avoidance_controller's PinnedCase):
/// the default runs its escape search (19 candidates x 8 instants); argument 0 without it.
static void BM_PinnedStep(benchmark::State& state) {
  const Kinematics kinematics{ManipulatorParameters{}};
  AvoidanceParameters p;
  if (state.range(0) == 0) p.escape_horizon = 0.0;
  AvoidanceController controller(kinematics, p);
  Eigen::VectorXd q(9);
  q << 0.03002, -0.03009, -0.03005, -0.03007, 0.03006, 0.03010, 0.01582, 0.03010, 0.03008;
  const Eigen::Vector3d target(0.021539, 0.021368, 0.352002);
  const std::vector<Obstacle> obstacles = {
      Obstacle::sphere("o0", 0.01, {-0.025391, -0.040542, 0.096727},
                       {-0.018279, -0.020371, 0.00782}),
      Obstacle::sphere("o1", 0.01, {0.030597, 0.006186, 0.042781}, {-0.028184, 0.000356, 0.005549}),
      Obstacle::sphere("o2", 0.01, {0.005860, 0.010571, 0.236112},
                       {-0.018801, 0.005126, 0.001578})};
  for (auto _ : state) {
    Eigen::VectorXd u = controller.step(q, 0.027, target, obstacles);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_PinnedStep)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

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
