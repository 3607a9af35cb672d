#include "continuum_navigation/ros/conversions.hpp"

#include <tf2_eigen/tf2_eigen.h>
#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>

namespace continuum_navigation {
namespace ros_glue {

namespace {
/// The highest ROS time [ns] receiptTime() and fromAbandonedTimeLine() have seen in this process
/// (one clock for every node of a nodelet manager).
std::atomic<std::int64_t> highest_clock_ns{0};

/// ros::Time::now(), noted in highest_clock_ns; *highest: the highest time seen [s].
ros::Time noteClock(double* highest) {
  const ros::Time now = ros::Time::now();
  const std::int64_t ns = static_cast<std::int64_t>(now.toNSec());
  std::int64_t seen = highest_clock_ns.load();
  while (ns > seen && !highest_clock_ns.compare_exchange_weak(seen, ns)) {
  }
  *highest = 1e-9 * static_cast<double>(std::max(ns, seen));
  return now;
}
}  // namespace

ros::Time receiptTime(const ros::Time& stamp) {
  if (!ros::Time::isSimTime()) return ros::Time::now();
  double highest = 0.0;
  const ros::Time now = noteClock(&highest);
  const double t = stamp.toSec(), t_now = now.toSec();
  return t > t_now && !leavesTimeLine(t, t_now, highest) ? stamp : now;
}

bool fromAbandonedTimeLine(const ros::Time& stamp) {
  if (!ros::Time::isSimTime()) return false;
  double highest = 0.0;
  const ros::Time now = noteClock(&highest);
  return leavesTimeLine(stamp.toSec(), now.toSec(), highest);
}

namespace {

bool fail(std::string* reason, const std::string& text) {
  if (reason) *reason = text;
  return false;
}

}  // namespace

geometry_msgs::Point toPoint(const Eigen::Vector3d& p) { return tf2::toMsg(p); }

geometry_msgs::Vector3 toVector3(const Eigen::Vector3d& v) {
  geometry_msgs::Vector3 m;
  return tf2::toMsg(v, m);
}

Eigen::Vector3d toEigen(const geometry_msgs::Point& p) { return Eigen::Vector3d(p.x, p.y, p.z); }
Eigen::Vector3d toEigen(const geometry_msgs::Vector3& v) { return Eigen::Vector3d(v.x, v.y, v.z); }

bool allFinite(const std::vector<double>& values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

TipPositions toMsg(const TrackerFrame& frame, const std_msgs::Header& header) {
  TipPositions msg;
  msg.header = header;
  const int n = static_cast<int>(frame.valid.size());
  msg.positions.resize(n);
  msg.valid.resize(n);
  for (int i = 0; i < n; ++i) {
    msg.positions[i] = toPoint(frame.positions.segment<3>(3 * i));
    msg.valid[i] = frame.valid[i];
  }
  return msg;
}

bool fromMsg(const TipPositions& msg, int num_segments, TrackerFrame* frame, std::string* reason) {
  if (static_cast<int>(msg.positions.size()) != num_segments) {
    return fail(reason, "tip positions have " + std::to_string(msg.positions.size()) +
                            " sensors, expected " + std::to_string(num_segments));
  }
  if (msg.valid.size() != msg.positions.size()) {
    return fail(reason, "tip positions have " + std::to_string(msg.valid.size()) +
                            " valid flags for " + std::to_string(msg.positions.size()) +
                            " sensors");
  }
  frame->positions.resize(3 * num_segments);
  frame->valid.assign(num_segments, false);
  for (int i = 0; i < num_segments; ++i) {
    frame->valid[i] = msg.valid[i];
    frame->positions.segment<3>(3 * i) =
        msg.valid[i] ? toEigen(msg.positions[i])
                     : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  return true;
}

TendonVelocity toMsg(const Eigen::VectorXd& velocities, double gate,
                     const std_msgs::Header& header) {
  TendonVelocity msg;
  msg.header = header;
  msg.velocities.assign(velocities.data(), velocities.data() + velocities.size());
  msg.gate = gate;
  return msg;
}

bool fromMsg(const TendonVelocity& msg, int num_segments, Eigen::VectorXd* velocities,
             std::string* reason) {
  if (static_cast<int>(msg.velocities.size()) != 3 * num_segments) {
    return fail(reason, "tendon velocity command has " + std::to_string(msg.velocities.size()) +
                            " entries, expected " + std::to_string(3 * num_segments));
  }
  if (!allFinite(msg.velocities)) return fail(reason, "tendon velocity command is not finite");
  if (!std::isfinite(msg.gate)) return fail(reason, "tendon velocity gate is not finite");
  *velocities = Eigen::Map<const Eigen::VectorXd>(msg.velocities.data(), msg.velocities.size());
  return true;
}

namespace {
/// 3 x 3 matrices appended row-major, as the messages document (Eigen is column-major).
void appendRowMajor(const std::vector<Eigen::Matrix3d>& matrices, std::vector<double>* out) {
  for (const Eigen::Matrix3d& c : matrices) {
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) out->push_back(c(r, k));
    }
  }
}

std::vector<Eigen::Matrix3d> fromRowMajor(const std::vector<double>& values) {
  std::vector<Eigen::Matrix3d> matrices;
  for (size_t i = 0; i + 9 <= values.size(); i += 9) {
    matrices.push_back(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(&values[i]));
  }
  return matrices;
}
}  // namespace

TendonState toMsg(const TendonStateData& data, const std_msgs::Header& header) {
  TendonState msg;
  msg.header = header;
  msg.num_segments = static_cast<uint8_t>(data.num_segments);
  msg.active_segments = static_cast<uint8_t>(data.active_segments);
  msg.deviations.assign(data.deviations.data(), data.deviations.data() + data.deviations.size());
  // Row-major, as the message documents; Eigen is column-major.
  const Eigen::Index m = data.covariance.rows();
  msg.covariance.reserve(m * data.covariance.cols());
  for (Eigen::Index r = 0; r < m; ++r) {
    for (Eigen::Index c = 0; c < data.covariance.cols(); ++c) {
      msg.covariance.push_back(data.covariance(r, c));
    }
  }
  msg.tip_positions.assign(data.tip_positions.data(),
                           data.tip_positions.data() + data.tip_positions.size());
  appendRowMajor(data.tip_covariance, &msg.tip_covariance);
  appendRowMajor(data.sample_covariance, &msg.sample_covariance);
  msg.estimation_error = data.estimation_error;
  return msg;
}

bool fromMsg(const TendonState& msg, int num_segments, TendonStateData* data, std::string* reason) {
  const int n = msg.active_segments;
  if (msg.num_segments != num_segments) {
    return fail(reason, "tendon state is for " + std::to_string(msg.num_segments) +
                            " segments, expected " + std::to_string(num_segments));
  }
  if (n < 1 || n > num_segments) {
    return fail(reason, "tendon state has " + std::to_string(n) + " active segments, expected 1.." +
                            std::to_string(num_segments));
  }
  const size_t m = 3 * n;
  if (msg.deviations.size() != m || msg.tip_positions.size() != m) {
    return fail(reason,
                "tendon state arrays do not match " + std::to_string(n) + " active segments");
  }
  if (!msg.covariance.empty() && msg.covariance.size() != m * m) {
    return fail(reason, "tendon state covariance has " + std::to_string(msg.covariance.size()) +
                            " entries, expected " + std::to_string(m * m));
  }
  if (!msg.tip_covariance.empty() && msg.tip_covariance.size() != 9 * static_cast<size_t>(n)) {
    return fail(reason, "tendon state tip covariance has " +
                            std::to_string(msg.tip_covariance.size()) + " entries, expected " +
                            std::to_string(9 * n));
  }
  if (msg.sample_covariance.size() % 9 != 0) {
    return fail(reason, "tendon state sample covariance has " +
                            std::to_string(msg.sample_covariance.size()) +
                            " entries, not a multiple of 9");
  }
  if (!allFinite(msg.deviations) || !allFinite(msg.covariance) || !allFinite(msg.tip_positions) ||
      !allFinite(msg.tip_covariance) || !allFinite(msg.sample_covariance) ||
      !std::isfinite(msg.estimation_error)) {
    return fail(reason, "tendon state is not finite");
  }
  data->num_segments = num_segments;
  data->active_segments = n;
  data->deviations = Eigen::Map<const Eigen::VectorXd>(msg.deviations.data(), m);
  data->tip_positions = Eigen::Map<const Eigen::VectorXd>(msg.tip_positions.data(), m);
  if (msg.covariance.empty()) {
    data->covariance.resize(0, 0);
  } else {
    data->covariance =
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            msg.covariance.data(), m, m);
  }
  data->tip_covariance = fromRowMajor(msg.tip_covariance);
  data->sample_covariance = fromRowMajor(msg.sample_covariance);
  data->estimation_error = msg.estimation_error;
  return true;
}

bool fullStateFromMsg(const TendonState& msg, int num_segments, TendonStateData* data,
                      std::string* reason) {
  if (!fromMsg(msg, num_segments, data, reason)) return false;
  if (data->active_segments != num_segments) {
    return fail(reason, "tendon state holds " + std::to_string(data->active_segments) + " of " +
                            std::to_string(num_segments) + " segments, expected all");
  }
  return true;
}

ObstacleArray toMsg(const std::vector<Obstacle>& obstacles, const std_msgs::Header& header) {
  ObstacleArray msg;
  msg.header = header;
  for (const Obstacle& o : obstacles) {
    MovingObstacle m;
    m.id = o.id;
    m.shape = static_cast<uint8_t>(o.shape);
    m.dimensions = o.dimensions;
    m.pose.position = toPoint(o.pose.translation());
    const Eigen::Quaterniond q(o.pose.rotation());
    m.pose.orientation.w = q.w();
    m.pose.orientation.x = q.x();
    m.pose.orientation.y = q.y();
    m.pose.orientation.z = q.z();
    m.velocity.linear = toVector3(o.linear_velocity);
    m.velocity.angular = toVector3(o.angular_velocity);
    msg.obstacles.push_back(m);
  }
  return msg;
}

bool fromMsg(const ObstacleArray& msg, std::vector<Obstacle>* obstacles, std::string* reason) {
  std::vector<Obstacle> result;
  try {
    for (const MovingObstacle& m : msg.obstacles) {
      Obstacle o;
      o.id = m.id;
      o.shape = shapeFromCode(m.shape);
      o.dimensions = m.dimensions;
      const Eigen::Quaterniond q(m.pose.orientation.w, m.pose.orientation.x, m.pose.orientation.y,
                                 m.pose.orientation.z);
      if (!std::isfinite(q.norm()) || std::abs(q.norm() - 1.0) > 1e-3) {
        return fail(reason, "obstacle '" + m.id + "' has a non-unit orientation quaternion");
      }
      o.pose = Eigen::Isometry3d::Identity();
      o.pose.linear() = q.normalized().toRotationMatrix();
      o.pose.translation() = toEigen(m.pose.position);
      o.linear_velocity = toEigen(m.velocity.linear);
      o.angular_velocity = toEigen(m.velocity.angular);
      o.reference_time = msg.header.stamp.toSec();
      result.push_back(o);
    }
    validateObstacles(result);
  } catch (const std::invalid_argument& e) {
    return fail(reason, e.what());
  }
  *obstacles = std::move(result);
  return true;
}

}  // namespace ros_glue
}  // namespace continuum_navigation
