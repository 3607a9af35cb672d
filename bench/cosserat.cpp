// Google Benchmark for the Cosserat rod (simulation/cosserat_rod.hpp): one warm-started static
// solve of the horizontally mounted arm under gravity, the tensions changing a little from one
// solve to the next as they do between plant steps.
// Run: .catkin_ws/devel/lib/continuum_navigation/bench_cosserat
#include "continuum_navigation/simulation/cosserat_rod.hpp"

#include <benchmark/benchmark.h>

using namespace continuum_navigation;

/// Arg: N (3, 6). Tensions 0.5-1.5 N on one tendon per segment, changing by 1 mN per solve.
static void BM_CosseratSolveHorizontal(benchmark::State& state) {
  ManipulatorParameters m;
  m.num_segments = static_cast<int>(state.range(0));
  CosseratRodParameters p;
  p.gravity_z = 0.0;
  p.gravity_x = -9.81;
  CosseratRod rod(m, p);
  Eigen::VectorXd tensions = Eigen::VectorXd::Zero(3 * m.num_segments);
  for (int i = 0; i < m.num_segments; ++i) tensions[3 * i + i % 3] = 0.5 + 1.0 / (i + 1);
  rod.solve(tensions);
  double step = 1e-3;
  for (auto _ : state) {
    tensions[0] += step;
    if (tensions[0] > 2.0 || tensions[0] < 1.0) step = -step;
    benchmark::DoNotOptimize(rod.solve(tensions).positions.back().data());
  }
  state.counters["iterations"] = rod.iterations();
}
BENCHMARK(BM_CosseratSolveHorizontal)->Arg(3)->Arg(6)->Unit(benchmark::kMicrosecond);

/// One plant step on the length input: solveForState() warm-started from the last step, the
/// deviations moving by 0.25 mm (10 mm/s over 25 ms) per step. Args: N (3, 6); 0 = no gravity,
/// 1 = mounted horizontally.
static void BM_CosseratSolveForStateStep(benchmark::State& state) {
  ManipulatorParameters m;
  m.num_segments = static_cast<int>(state.range(0));
  CosseratRodParameters p;
  p.gravity_z = 0.0;
  if (state.range(1) == 1) p.gravity_x = -9.81;
  CosseratRod rod(m, p);
  Eigen::VectorXd deviations = Eigen::VectorXd::Zero(3 * m.num_segments);
  Eigen::VectorXd direction = Eigen::VectorXd::Zero(3 * m.num_segments);
  for (int i = 0; i < m.num_segments; ++i) direction.segment<3>(3 * i) << -1.0, 0.5, 0.5;
  deviations = 0.004 * direction;
  rod.solveForState(deviations);
  double step = 2.5e-4;
  for (auto _ : state) {
    deviations += step * direction;
    if (deviations[0] < -0.008 || deviations[0] > -0.002) step = -step;
    benchmark::DoNotOptimize(rod.solveForState(deviations).positions.back().data());
  }
  state.counters["fd_jacobians_per_step"] = benchmark::Counter(
      static_cast<double>(rod.jacobianEvaluations()), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_CosseratSolveForStateStep)
    ->Args({3, 0})
    ->Args({3, 1})
    ->Args({6, 0})
    ->Args({6, 1})
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
