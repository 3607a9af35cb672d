// Google Benchmark of how the core scales with the arm's length N and the scene's size M:
// kinematics with every PSP Jacobian, one staged EKF step, one control step and the full cycle
// (EKF step, then the control step on its estimate), N in {1, 2, 3, 4, 6, 8, 10} and M in
// {1, 3, 10, 30, 100} obstacles. A tenth of the obstacles (at least one) lie within rho0 of the
// body, 4 cm from backbone points spread along it and approaching at 2 cm/s; the others are
// static, 0.5-1 m from the base. Shapes cycle sphere, box, capsule. The far-only scenes (every
// obstacle static, 0.5-1 m from the base and at least 0.3 m from the backbone, moved out along
// its direction where a long arm comes nearer) measure what obstacles beyond rho0 cost, passed
// in whole every step or kept between steps (ObstacleScene).
// Run: .catkin_ws/devel/lib/continuum_navigation/bench_scaling
//      (scripts/plot_scaling.py turns its JSON output into the table and figure of BENCHMARKS.md)
#include "continuum_navigation/avoidance_controller.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/simulation/em_tracker.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <limits>
#include <random>
#include <string>
#include <vector>

using namespace continuum_navigation;

namespace {

const int kSegments[] = {1, 2, 3, 4, 6, 8, 10};
const int kObstacles[] = {1, 3, 10, 30, 100};

ManipulatorParameters arm(int segments) {
  ManipulatorParameters m;
  m.num_segments = segments;
  return m;
}

/// Deviations uniform in +-5 mm (well inside the tendon limits), fixed seed.
Eigen::VectorXd benchState(int segments) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> dist(-0.005, 0.005);
  Eigen::VectorXd q(3 * segments);
  for (Eigen::Index i = 0; i < q.size(); ++i) q[i] = dist(rng);
  return q;
}

Obstacle shaped(int k, const std::string& id, const Eigen::Vector3d& centre,
                const Eigen::Vector3d& velocity) {
  Obstacle o = Obstacle::sphere(id, 0.01, centre, velocity);
  if (k % 3 == 1) {
    o.shape = ObstacleShape::BOX;
    o.dimensions = {0.02, 0.02, 0.02};
  } else if (k % 3 == 2) {
    o.shape = ObstacleShape::CAPSULE;
    o.dimensions = {0.008, 0.02};
  }
  return o;
}

/// Distance from a point to the nearest of the backbone points at fifths of each segment [m].
double backboneDistance(const ChainState& chain, const Eigen::Vector3d& point) {
  double nearest = std::numeric_limits<double>::infinity();
  for (int s = 0; s < chain.numSegments(); ++s) {
    for (const double f : {0.0, 0.2, 0.4, 0.6, 0.8, 1.0}) {
      nearest = std::min(nearest, (chain.position({s, f}) - point).norm());
    }
  }
  return nearest;
}

constexpr double kFarFromBackbone = 0.3;  // [m], the far-only scene's least distance

/// The scene of M obstacles about the arm at state q (see the file comment); far_only: none near.
std::vector<Obstacle> scene(const Kinematics& kinematics, const Eigen::VectorXd& q, int m,
                            bool far_only = false) {
  const ChainState chain(kinematics, q);
  const int near = far_only ? 0 : std::max(1, m / 10);
  const int n = kinematics.numSegments();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), far(0.5, 1.0);
  std::vector<Obstacle> obstacles;
  for (int k = 0; k < m; ++k) {
    const std::string id = "o" + std::to_string(k);
    if (k < near) {
      // Along the body, segment by segment, 4 cm off the backbone in a direction that turns.
      const double g = (k + 0.5) * n / near;
      const BackbonePoint point{std::min(n - 1, static_cast<int>(g)), g - std::floor(g)};
      const double angle = 2.0 * k;
      const Eigen::Vector3d side(std::cos(angle), std::sin(angle), 0.0);
      obstacles.push_back(
          shaped(k, id, chain.position(point) + 0.04 * side, -0.02 * side));
    } else {
      const Eigen::Vector3d direction =
          Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
      Eigen::Vector3d centre = far(rng) * direction;
      // In the far-only scene every obstacle lies beyond rho0 of a long arm too: moved out until
      // 0.3 m from the backbone.
      while (far_only && backboneDistance(chain, centre) < kFarFromBackbone) {
        centre += 0.1 * direction;
      }
      obstacles.push_back(shaped(k, id, centre, Eigen::Vector3d::Zero()));
    }
  }
  return obstacles;
}

/// An estimator with every segment active on frames of the state q (fixed seeds).
struct ActiveEstimator {
  Kinematics kinematics;
  MultiStageEkf estimator;
  std::vector<TrackerFrame> frames;
  std::size_t next = 0;

  ActiveEstimator(int segments, const Eigen::VectorXd& q)
      : kinematics(arm(segments)), estimator(kinematics, EstimatorParameters{}) {
    TrackerParameters tp;
    tp.seed = 3;
    EmTracker tracker(kinematics, tp);
    for (int k = 0; k < 500; ++k) frames.push_back(tracker.measure(q));
    const Eigen::VectorXd u = Eigen::VectorXd::Zero(q.size());
    while (!estimator.fullyActive()) step(u);
  }
  void step(const Eigen::VectorXd& u) { estimator.step(u, frames[next++ % frames.size()]); }
};

void segmentArgs(benchmark::internal::Benchmark* b) {
  for (int n : kSegments) b->Arg(n);
}

void sceneArgs(benchmark::internal::Benchmark* b) {
  for (int n : kSegments) {
    for (int m : kObstacles) b->Args({n, m});
  }
}

}  // namespace

/// Tips and every PSP with its Jacobian at a new state. Arg: N.
static void BM_ScalingKinematics(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Kinematics kinematics(arm(n));
  const std::vector<BackbonePoint> psps = kinematics.psps();
  const Eigen::VectorXd q = benchState(n);
  ChainState chain(kinematics, q);
  Eigen::Vector3d p;
  Eigen::Matrix3Xd jacobian(3, q.size());
  for (auto _ : state) {
    chain.update(q);
    for (const BackbonePoint& point : psps) {
      chain.positionAndJacobian(point, &p, &jacobian);
      benchmark::DoNotOptimize(jacobian.data());
    }
  }
}
BENCHMARK(BM_ScalingKinematics)->Apply(segmentArgs)->Unit(benchmark::kMicrosecond);

/// One staged EKF step with every segment active (the default estimator). Arg: N.
static void BM_ScalingEstimatorStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  ActiveEstimator run(n, benchState(n));
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(3 * n);
  for (auto _ : state) {
    run.step(u);
    benchmark::DoNotOptimize(run.estimator.state().data());
  }
}
BENCHMARK(BM_ScalingEstimatorStep)->Apply(segmentArgs)->Unit(benchmark::kMicrosecond);

/// One control step (the default controller) on the true state. Args: N, M.
static void BM_ScalingControlStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Kinematics kinematics(arm(n));
  AvoidanceController controller(kinematics, AvoidanceParameters{});
  const Eigen::VectorXd q = benchState(n);
  const std::vector<Obstacle> obstacles = scene(kinematics, q, static_cast<int>(state.range(1)));
  const Eigen::Vector3d target =
      ChainState(kinematics, q).position(tipOf(n - 1)) + Eigen::Vector3d(0.01, 0.0, 0.0);
  for (auto _ : state) {
    Eigen::VectorXd u = controller.step(q, 0.0, target, obstacles);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_ScalingControlStep)->Apply(sceneArgs)->Unit(benchmark::kMicrosecond);

/// One control step with every obstacle far beyond rho0 (the far-only scene). Args: N, M.
static void BM_ScalingControlStepFar(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Kinematics kinematics(arm(n));
  AvoidanceController controller(kinematics, AvoidanceParameters{});
  const Eigen::VectorXd q = benchState(n);
  const std::vector<Obstacle> obstacles =
      scene(kinematics, q, static_cast<int>(state.range(1)), /*far_only=*/true);
  const Eigen::Vector3d target =
      ChainState(kinematics, q).position(tipOf(n - 1)) + Eigen::Vector3d(0.01, 0.0, 0.0);
  for (auto _ : state) {
    Eigen::VectorXd u = controller.step(q, 0.0, target, obstacles);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_ScalingControlStepFar)
    ->ArgsProduct({{3, 10}, {1, 100}})
    ->Unit(benchmark::kMicrosecond);

namespace {
/// The control step on the scene of M obstacles kept between steps (ObstacleScene): validated
/// and placed once, each far one one bounding-sphere test a step. Args: N, M.
void controlStepOnScene(benchmark::State& state, bool far_only) {
  const int n = static_cast<int>(state.range(0));
  const Kinematics kinematics(arm(n));
  AvoidanceController controller(kinematics, AvoidanceParameters{});
  const Eigen::VectorXd q = benchState(n);
  const ObstacleScene obstacles(scene(kinematics, q, static_cast<int>(state.range(1)), far_only));
  const Eigen::Vector3d target =
      ChainState(kinematics, q).position(tipOf(n - 1)) + Eigen::Vector3d(0.01, 0.0, 0.0);
  const Eigen::Vector3d still = Eigen::Vector3d::Zero();
  for (auto _ : state) {
    Eigen::VectorXd u = controller.step(q, Eigen::MatrixXd(), Eigen::VectorXd(), 0.0, target,
                                        still, obstacles, 0.0);
    benchmark::DoNotOptimize(u.data());
  }
}
}  // namespace

/// BM_ScalingControlStepFar with the obstacles kept between steps. Args: N, M.
static void BM_ScalingControlStepFarScene(benchmark::State& state) {
  controlStepOnScene(state, /*far_only=*/true);
}
BENCHMARK(BM_ScalingControlStepFarScene)
    ->ArgsProduct({{3, 10}, {1, 100}})
    ->Unit(benchmark::kMicrosecond);

/// BM_ScalingControlStep (a tenth of the obstacles near and approaching) with the obstacles kept
/// between steps. Args: N, M.
static void BM_ScalingControlStepScene(benchmark::State& state) {
  controlStepOnScene(state, /*far_only=*/false);
}
BENCHMARK(BM_ScalingControlStepScene)
    ->ArgsProduct({{3, 10}, {1, 10, 100}})
    ->Unit(benchmark::kMicrosecond);

/// The full cycle of one tracker frame: the EKF step, then the control step on its estimate,
/// whose command the next EKF step predicts with. Args: N, M.
static void BM_ScalingFullCycle(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Eigen::VectorXd q = benchState(n);
  ActiveEstimator run(n, q);
  AvoidanceController controller(run.kinematics, AvoidanceParameters{});
  const std::vector<Obstacle> obstacles =
      scene(run.kinematics, q, static_cast<int>(state.range(1)));
  const Eigen::Vector3d target =
      ChainState(run.kinematics, q).position(tipOf(n - 1)) + Eigen::Vector3d(0.01, 0.0, 0.0);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(3 * n);
  for (auto _ : state) {
    run.step(u);
    u = controller.step(run.estimator.state(), run.estimator.estimationError(), target,
                        obstacles);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_ScalingFullCycle)->Apply(sceneArgs)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
