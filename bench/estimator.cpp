// Google Benchmark for the estimator (goal: one staged EKF step with n = 3 in <= 5 us).
// Run: .catkin_ws/devel/lib/continuum_navigation/bench_estimator
#include "continuum_navigation/simulation/em_tracker.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

using namespace continuum_navigation;

namespace {
Eigen::VectorXd randomState(int size, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dist(-0.02, 0.02);
  Eigen::VectorXd q(size);
  for (int i = 0; i < q.size(); ++i) q[i] = dist(rng);
  return q;
}

/// A pre-recorded sequence of frames, so that the loop times the estimator only.
std::vector<TrackerFrame> frames(const Kinematics& kinematics, const Eigen::VectorXd& truth,
                                 int count) {
  TrackerParameters tp;
  tp.seed = 3;
  EmTracker tracker(kinematics, tp);
  std::vector<TrackerFrame> out;
  for (int k = 0; k < count; ++k) out.push_back(tracker.measure(truth));
  return out;
}

/// Steps an estimator over recorded frames until all segments are active, then times step().
void timeFullyActiveSteps(benchmark::State& state, const EstimatorParameters& p,
                          int segments = 3) {
  ManipulatorParameters m;
  m.num_segments = segments;
  const Kinematics kinematics{m};
  MultiStageEkf estimator(kinematics, p);
  const std::vector<TrackerFrame> f =
      frames(kinematics, randomState(3 * segments, 7), 1000);
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(3 * segments);
  std::size_t k = 0;
  while (!estimator.fullyActive()) estimator.step(u, f[k++ % f.size()]);
  for (auto _ : state) {
    estimator.step(u, f[k++ % f.size()]);
    benchmark::DoNotOptimize(estimator.state().data());
  }
  state.counters["active"] = estimator.activeSegments();
}
}  // namespace

/// One MultiStageEkf::step with all n = N = 3 segments active, in steady state (prediction,
/// update, activation bookkeeping, tip outputs, epsilon). Arg: estimator.update_iterations
/// (default 5, stopping at iteration_tolerance; 1 = plain EKF).
static void BM_StagedStepThreeActive(benchmark::State& state) {
  EstimatorParameters p;
  p.update_iterations = static_cast<int>(state.range(0));
  timeFullyActiveSteps(state, p);
}
BENCHMARK(BM_StagedStepThreeActive)->Arg(1)->Arg(5)->Unit(benchmark::kMicrosecond);

/// As BM_StagedStepThreeActive/5 with the scale-free activation criterion and the outlier gate
/// stated (estimator.activation: normalised_innovation, outlier_gate_confidence 0.9999, the
/// defaults), all N segments active. Arg: N (3, 8).
static void BM_StagedStepGated(benchmark::State& state) {
  EstimatorParameters p;
  p.activation = ActivationCriterion::kNormalisedInnovation;
  p.outlier_gate_confidence = 0.9999;
  timeFullyActiveSteps(state, p, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_StagedStepGated)->Arg(3)->Arg(8)->Unit(benchmark::kMicrosecond);

/// As BM_StagedStepGated with the interacting multiple model of two process-noise modes stated
/// (estimator.process_noise_modes = 2, the default: two EKF updates, mixing and mode weights
/// per step). Arg: N (3, 8).
static void BM_StagedStepTwoModes(benchmark::State& state) {
  EstimatorParameters p;
  p.process_noise_modes = 2;
  timeFullyActiveSteps(state, p, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_StagedStepTwoModes)->Arg(3)->Arg(8)->Unit(benchmark::kMicrosecond);

/// As BM_StagedStepGated with one process-noise mode (estimator.process_noise_modes = 1: the
/// plain EKF of Eqs. 8-11, one update per step). Arg: N (3, 8).
static void BM_StagedStepOneMode(benchmark::State& state) {
  EstimatorParameters p;
  p.process_noise_modes = 1;
  timeFullyActiveSteps(state, p, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_StagedStepOneMode)->Arg(3)->Arg(8)->Unit(benchmark::kMicrosecond);

/// Worst case of the iterated EKF: every update re-linearises update_iterations times
/// (iteration_tolerance = 0), as right after a segment is activated.
static void BM_StagedStepThreeActiveAllIterations(benchmark::State& state) {
  EstimatorParameters p;
  p.update_iterations = static_cast<int>(state.range(0));
  p.iteration_tolerance = 0.0;
  timeFullyActiveSteps(state, p);
}
BENCHMARK(BM_StagedStepThreeActiveAllIterations)->Arg(5)->Unit(benchmark::kMicrosecond);

/// The EKF core alone (Eqs. 8-11) with n = 3: predict + update.
static void BM_EkfPredictUpdate(benchmark::State& state) {
  const Kinematics kinematics{ManipulatorParameters{}};
  Ekf ekf(kinematics, 1e-10, 2.5e-5, 0.108);
  ekf.setUpdateIterations(static_cast<int>(state.range(0)));
  const Eigen::VectorXd truth = randomState(9, 8);
  ekf.reset(Eigen::VectorXd::Zero(9), 1.3e-4 * Eigen::MatrixXd::Identity(9, 9));
  const std::vector<TrackerFrame> f = frames(kinematics, truth, 1000);
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(9);
  const std::vector<bool> all(3, true);
  std::size_t k = 0;
  for (auto _ : state) {
    ekf.predict(u, 0.025);
    ekf.update(f[k++ % f.size()].positions, all);
    benchmark::DoNotOptimize(ekf.state().data());
  }
}
BENCHMARK(BM_EkfPredictUpdate)->Arg(1)->Arg(3)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
