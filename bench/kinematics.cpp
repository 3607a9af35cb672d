// Google Benchmark for the kinematics core (issue: tip positions, 15 PSPs and their Jacobians for
// N = 3 in under 5 us). Run: .catkin_ws/devel/lib/continuum_navigation/bench_kinematics
#include "continuum_navigation/kinematics.hpp"

#include <benchmark/benchmark.h>

#include <random>

using namespace continuum_navigation;

namespace {
Eigen::VectorXd randomState(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dist(-0.02, 0.02);
  Eigen::VectorXd q(3 * n);
  for (int i = 0; i < q.size(); ++i) q[i] = dist(rng);
  return q;
}
}  // namespace

/// Everything one control step needs: update at q, all tips, all PSPs with Jacobians.
static void BM_TipsAndPspsWithJacobians(benchmark::State& state) {
  ManipulatorParameters params;
  params.num_segments = static_cast<int>(state.range(0));
  const Kinematics kinematics(params);
  const std::vector<BackbonePoint> psps = kinematics.psps();
  const Eigen::VectorXd q = randomState(params.num_segments, 7);
  ChainState chain(kinematics, q);
  Eigen::Vector3d p;
  Eigen::Matrix3Xd jac(3, q.size());
  for (auto _ : state) {
    chain.update(q);
    Eigen::VectorXd y = chain.tipPositions();
    benchmark::DoNotOptimize(y.data());
    for (const BackbonePoint& point : psps) {
      chain.positionAndJacobian(point, &p, &jac);
      benchmark::DoNotOptimize(jac.data());
    }
    for (int i = 0; i < params.num_segments; ++i) {
      chain.positionAndJacobian(tipOf(i), &p, &jac);
      benchmark::DoNotOptimize(jac.data());
    }
  }
}
BENCHMARK(BM_TipsAndPspsWithJacobians)->Arg(3)->Unit(benchmark::kMicrosecond);

static void BM_ChainUpdate(benchmark::State& state) {
  const Kinematics kinematics(ManipulatorParameters{});
  const Eigen::VectorXd q = randomState(3, 8);
  ChainState chain(kinematics, q);
  for (auto _ : state) {
    chain.update(q);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ChainUpdate)->Unit(benchmark::kNanosecond);

static void BM_TipJacobian(benchmark::State& state) {
  const Kinematics kinematics(ManipulatorParameters{});
  const ChainState chain(kinematics, randomState(3, 9));
  for (auto _ : state) {
    Eigen::MatrixXd c = chain.tipJacobian();
    benchmark::DoNotOptimize(c.data());
  }
}
BENCHMARK(BM_TipJacobian)->Unit(benchmark::kNanosecond);

BENCHMARK_MAIN();
