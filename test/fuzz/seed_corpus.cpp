#include "seed_corpus.hpp"

#include "records.hpp"

#include "continuum_navigation/kinematics.hpp"

#include <continuum_navigation/ObstacleArray.h>
#include <continuum_navigation/TargetState.h>
#include <continuum_navigation/TendonState.h>
#include <continuum_navigation/TendonVelocity.h>
#include <continuum_navigation/TipPositions.h>
#include <geometry_msgs/PointStamped.h>
#include <Eigen/Core>

#include <cstdint>
#include <deque>
#include <fstream>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace continuum_navigation {
namespace fuzz {
namespace {

using Bytes = std::vector<std::uint8_t>;

std_msgs::Header header(double t) {
  std_msgs::Header h;
  h.stamp = ros::Time(t);
  h.frame_id = "world";
  return h;
}

geometry_msgs::Point point(double x, double y, double z) {
  geometry_msgs::Point p;
  p.x = x;
  p.y = y;
  p.z = z;
  return p;
}

/// Tip positions of the straight pose of an N-segment arm (Table I geometry) [m].
Eigen::VectorXd straightTips(int num_segments) {
  ManipulatorParameters parameters;
  parameters.num_segments = num_segments;
  const Kinematics kinematics(parameters);
  return kinematics.evaluate(Eigen::VectorXd::Zero(3 * num_segments)).tipPositions();
}

/// A tracker frame of the straight pose, moved by offset [m].
TipPositions tipPositions(int num_segments, double t, double offset = 0.0) {
  const Eigen::VectorXd tips = straightTips(num_segments);
  TipPositions m;
  m.header = header(t);
  for (int i = 0; i < num_segments; ++i) {
    m.positions.push_back(point(tips[3 * i] + offset, tips[3 * i + 1], tips[3 * i + 2]));
    m.valid.push_back(1);
  }
  return m;
}

TendonVelocity tendonVelocity(int num_segments, double value, double t) {
  TendonVelocity m;
  m.header = header(t);
  m.velocities.assign(3 * num_segments, value);
  m.gate = 1.0;
  return m;
}

/// An estimate of n of N segments, every tendon at deviation [m].
TendonState tendonState(int num_segments, int n, double deviation, double t) {
  const Eigen::VectorXd tips = straightTips(num_segments);
  TendonState m;
  m.header = header(t);
  m.num_segments = static_cast<std::uint8_t>(num_segments);
  m.active_segments = static_cast<std::uint8_t>(n);
  m.deviations.assign(3 * n, deviation);
  m.covariance.assign(9 * n * n, 0.0);
  for (int i = 0; i < 3 * n; ++i) m.covariance[i * 3 * n + i] = 1e-6;
  m.tip_positions.assign(tips.data(), tips.data() + 3 * n);
  const std::vector<double> identity{1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6};
  for (int i = 0; i < n; ++i) {
    m.tip_covariance.insert(m.tip_covariance.end(), identity.begin(), identity.end());
    m.sample_covariance.insert(m.sample_covariance.end(), identity.begin(), identity.end());
  }
  m.estimation_error = 1e-3;
  return m;
}

MovingObstacle obstacle(const std::string& id, std::uint8_t shape, std::vector<double> dimensions,
                        const geometry_msgs::Point& position) {
  MovingObstacle o;
  o.id = id;
  o.shape = shape;
  o.dimensions = std::move(dimensions);
  o.pose.position = position;
  o.pose.orientation.w = 1.0;
  return o;
}

/// One obstacle of every shape, moving or turning near the arm.
ObstacleArray obstacleArray(double t) {
  ObstacleArray m;
  m.header = header(t);
  m.obstacles.push_back(obstacle("sphere", MovingObstacle::SPHERE, {0.02}, point(0.06, 0.0, 0.2)));
  m.obstacles.back().velocity.linear.x = -0.05;
  m.obstacles.push_back(
      obstacle("box", MovingObstacle::BOX, {0.03, 0.03, 0.03}, point(0.06, 0.06, 0.3)));
  m.obstacles.push_back(
      obstacle("cylinder", MovingObstacle::CYLINDER, {0.015, 0.05}, point(-0.05, 0.05, 0.1)));
  m.obstacles.back().velocity.angular.x = 0.5;
  m.obstacles.push_back(
      obstacle("capsule", MovingObstacle::CAPSULE, {0.01, 0.04}, point(0.0, -0.06, 0.25)));
  m.obstacles.back().velocity.linear.z = 0.02;
  return m;
}

/// A sphere passing the middle segment (as in Fig. 6b).
ObstacleArray sphereAtMiddle(double t) {
  ObstacleArray m;
  m.header = header(t);
  m.obstacles.push_back(obstacle("sphere", MovingObstacle::SPHERE, {0.02}, point(0.08, 0.0, 0.18)));
  m.obstacles.back().velocity.linear.x = -0.04;
  return m;
}

TargetState targetState(double t) {
  TargetState m;
  m.header = header(t);
  m.position = point(0.03, 0.0, 0.34);
  m.velocity.y = 0.01;
  return m;
}

geometry_msgs::PointStamped pointStamped(double t) {
  geometry_msgs::PointStamped m;
  m.header = header(t);
  m.point = point(0.02, -0.01, 0.35);
  return m;
}

}  // namespace

int writeSeedCorpus(const std::string& dir) {
  std::deque<std::pair<std::string, Bytes>> seeds;  // a deque: references stay valid
  const auto seed = [&](const std::string& name) -> Bytes& {
    seeds.emplace_back(name, Bytes{});
    return seeds.back().second;
  };
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kDt = 0.025;  // the control period [s]

  // Every message type alone, for N = 3 and N = 1.
  appendRecord(RecordType::kTipPositions, tipPositions(3, 1.0), &seed("tip_positions"));
  appendRecord(RecordType::kTipPositions, tipPositions(1, 1.0), &seed("tip_positions_n1"));
  TipPositions dropout = tipPositions(3, 1.0);
  dropout.valid[1] = 0;
  dropout.positions[2].z = kNaN;
  appendRecord(RecordType::kTipPositions, dropout, &seed("tip_positions_dropout"));
  appendRecord(RecordType::kTendonVelocity, tendonVelocity(3, 0.01, 1.0), &seed("velocity"));
  appendRecord(RecordType::kTendonVelocity, tendonVelocity(1, -0.01, 1.0), &seed("velocity_n1"));
  appendRecord(RecordType::kObstacleArray, obstacleArray(1.0), &seed("obstacles"));
  appendRecord(RecordType::kTargetState, targetState(1.0), &seed("target_state"));
  appendRecord(RecordType::kPointStamped, pointStamped(1.0), &seed("point_stamped"));

  // Estimates need a target before the controller steps.
  const std::vector<std::pair<std::string, TendonState>> estimates{
      {"estimate", tendonState(3, 3, 0.005, 1.0)},
      {"estimate_partial", tendonState(3, 1, 0.0, 1.0)},
      {"estimate_n1", tendonState(1, 1, -0.004, 1.0)},
      {"estimate_at_limits", tendonState(3, 3, 0.03, 1.0)}};
  for (const auto& [name, estimate] : estimates) {
    Bytes& bytes = seed(name);
    appendRecord(RecordType::kPointStamped, pointStamped(1.0), &bytes);
    appendRecord(RecordType::kObstacleArray, obstacleArray(1.0), &bytes);
    appendRecord(RecordType::kTendonState, estimate, &bytes);
  }

  // Closed loops: a sphere passing the estimated arm, from a warm and from a cold start.
  Bytes& warm = seed("warm_sphere");
  appendRecord(RecordType::kResetWarm, &warm);
  appendRecord(RecordType::kObstacleArray, sphereAtMiddle(0.0), &warm);
  for (int k = 1; k <= 12; ++k) {
    appendRecord(RecordType::kTipPositions, tipPositions(3, k * kDt, 1e-4 * k), &warm);
  }
  Bytes& cold = seed("cold_sequence");
  appendRecord(RecordType::kResetCold, &cold);
  appendRecord(RecordType::kTargetState, targetState(0.0), &cold);
  appendRecord(RecordType::kTendonVelocity, tendonVelocity(3, 0.0, 0.0), &cold);
  for (int k = 1; k <= 30; ++k) {
    appendRecord(RecordType::kTipPositions, tipPositions(3, k * kDt), &cold);
  }
  // Estimates held at the length limits next to an obstacle: the escape and the unwinding.
  Bytes& pinned = seed("warm_pinned");
  appendRecord(RecordType::kResetWarm, &pinned);
  appendRecord(RecordType::kObstacleArray, sphereAtMiddle(0.0), &pinned);
  for (int k = 1; k <= 6; ++k) {
    appendRecord(RecordType::kTendonState, tendonState(3, 3, 0.03, k * kDt), &pinned);
  }

  int written = 0;
  for (const auto& [name, bytes] : seeds) {
    std::ofstream out(dir + "/seed-" + name, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    if (out) ++written;
  }
  return written == static_cast<int>(seeds.size()) ? written : 0;
}

}  // namespace fuzz
}  // namespace continuum_navigation
