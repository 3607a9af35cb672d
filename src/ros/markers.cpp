#include "continuum_navigation/ros/markers.hpp"

#include "continuum_navigation/ros/conversions.hpp"

namespace continuum_navigation {
namespace ros_glue {
namespace colors {
namespace {
std_msgs::ColorRGBA rgba(float r, float g, float b, float a = 1.0f) {
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}
}  // namespace

// The true body is see-through so that the estimated body, the PSPs and the target inside it
// stay visible in rviz where the two bodies overlap (docs/visualization.md).
std_msgs::ColorRGBA trueBody() { return rgba(0.85f, 0.12f, 0.10f, 0.45f); }
std_msgs::ColorRGBA estimatedBody() { return rgba(0.10f, 0.35f, 0.95f, 1.0f); }
std_msgs::ColorRGBA obstacle() { return rgba(0.05f, 0.05f, 0.05f, 1.0f); }
std_msgs::ColorRGBA workspace() { return rgba(0.6f, 0.55f, 0.45f, 0.5f); }
std_msgs::ColorRGBA psp() { return rgba(1.0f, 0.85f, 0.0f, 1.0f); }
std_msgs::ColorRGBA repulsion() { return rgba(0.9f, 0.0f, 0.9f, 1.0f); }
std_msgs::ColorRGBA target() { return rgba(0.1f, 0.8f, 0.1f, 1.0f); }
std_msgs::ColorRGBA covariance() { return rgba(0.4f, 0.75f, 1.0f, 0.35f); }
}  // namespace colors

visualization_msgs::Marker makeMarker(const std_msgs::Header& header, const std::string& ns, int id,
                                      int type, const std_msgs::ColorRGBA& color) {
  visualization_msgs::Marker m;
  m.header = header;
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.color = color;
  m.scale.x = m.scale.y = m.scale.z = 1.0;
  return m;
}

std::vector<visualization_msgs::Marker> bodyMarkers(const Kinematics& kinematics,
                                                    const ChainState& chain,
                                                    const std_msgs::Header& header,
                                                    const std::string& ns, double radius,
                                                    const std_msgs::ColorRGBA& color) {
  std::vector<Eigen::Vector3d> backbone, tips;
  for (const BackbonePoint& p : kinematics.backboneSamples(chain.numSegments())) {
    backbone.push_back(chain.position(p));
  }
  for (int i = 0; i < chain.numSegments(); ++i) tips.push_back(chain.position(tipOf(i)));
  return bodyMarkers(backbone, tips, header, ns, radius, color);
}

std::vector<visualization_msgs::Marker> bodyMarkers(const std::vector<Eigen::Vector3d>& backbone,
                                                    const std::vector<Eigen::Vector3d>& tips,
                                                    const std_msgs::Header& header,
                                                    const std::string& ns, double radius,
                                                    const std_msgs::ColorRGBA& color) {
  visualization_msgs::Marker tube =
      makeMarker(header, ns, 0, visualization_msgs::Marker::LINE_STRIP, color);
  tube.scale.x = 2.0 * radius;
  for (const Eigen::Vector3d& p : backbone) tube.points.push_back(toPoint(p));
  return {tube, pointsMarker(header, ns, 1, tips, 3.0 * radius, color)};
}

visualization_msgs::Marker pointsMarker(const std_msgs::Header& header, const std::string& ns,
                                        int id, const std::vector<Eigen::Vector3d>& points,
                                        double diameter, const std_msgs::ColorRGBA& color) {
  visualization_msgs::Marker m =
      makeMarker(header, ns, id, visualization_msgs::Marker::SPHERE_LIST, color);
  m.scale.x = m.scale.y = m.scale.z = diameter;
  for (const Eigen::Vector3d& p : points) m.points.push_back(toPoint(p));
  return m;
}

visualization_msgs::Marker arrowMarker(const std_msgs::Header& header, const std::string& ns,
                                       int id, const Eigen::Vector3d& start,
                                       const Eigen::Vector3d& end, double shaft_diameter,
                                       const std_msgs::ColorRGBA& color) {
  visualization_msgs::Marker m =
      makeMarker(header, ns, id, visualization_msgs::Marker::ARROW, color);
  m.scale.x = shaft_diameter;
  m.scale.y = 2.0 * shaft_diameter;
  m.scale.z = 3.0 * shaft_diameter;
  m.points = {toPoint(start), toPoint(end)};
  return m;
}

std::vector<visualization_msgs::Marker> obstacleMarkers(const ObstacleArray& obstacles,
                                                        const std::string& ns,
                                                        const std_msgs::ColorRGBA& color) {
  std::vector<visualization_msgs::Marker> markers;
  int id = 0;
  for (const MovingObstacle& o : obstacles.obstacles) {
    const auto& d = o.dimensions;
    visualization_msgs::Marker m = makeMarker(obstacles.header, ns, id++, 0, color);
    m.pose = o.pose;
    if (o.shape == MovingObstacle::SPHERE && d.size() >= 1) {
      m.type = visualization_msgs::Marker::SPHERE;
      m.scale.x = m.scale.y = m.scale.z = 2.0 * d[0];
    } else if (o.shape == MovingObstacle::BOX && d.size() >= 3) {
      m.type = visualization_msgs::Marker::CUBE;
      m.scale.x = d[0];
      m.scale.y = d[1];
      m.scale.z = d[2];
    } else if ((o.shape == MovingObstacle::CYLINDER || o.shape == MovingObstacle::CAPSULE) &&
               d.size() >= 2) {
      m.type = visualization_msgs::Marker::CYLINDER;
      m.scale.x = m.scale.y = 2.0 * d[0];
      m.scale.z = d[1];
      if (o.shape == MovingObstacle::CAPSULE) {
        // End caps: spheres at +-length/2 along the obstacle's local z axis.
        const Eigen::Quaterniond q(o.pose.orientation.w, o.pose.orientation.x, o.pose.orientation.y,
                                   o.pose.orientation.z);
        const Eigen::Vector3d axis = q.normalized() * Eigen::Vector3d::UnitZ();
        const Eigen::Vector3d c(o.pose.position.x, o.pose.position.y, o.pose.position.z);
        markers.push_back(pointsMarker(obstacles.header, ns, id++,
                                       {c + 0.5 * d[1] * axis, c - 0.5 * d[1] * axis}, 2.0 * d[0],
                                       color));
      }
    } else {
      continue;  // malformed obstacle: nothing sensible to draw
    }
    markers.push_back(m);
  }
  return markers;
}

visualization_msgs::Marker deleteAllMarker(const std_msgs::Header& header, const std::string& ns) {
  visualization_msgs::Marker m = makeMarker(header, ns, 0, 0, colors::obstacle());
  m.action = visualization_msgs::Marker::DELETEALL;
  return m;
}

visualization_msgs::Marker circleMarker(const std_msgs::Header& header,
                                        const CircleTrajectory& circle) {
  visualization_msgs::Marker path =
      makeMarker(header, "circle", 0, visualization_msgs::Marker::LINE_STRIP, colors::target());
  path.scale.x = 0.001;
  constexpr int kPoints = 64;  // a smooth circle at rviz scale
  for (int k = 0; k <= kPoints; ++k) {
    path.points.push_back(
        toPoint(circle.position(circle.start_time + k * circle.period / kPoints)));
  }
  return path;
}

}  // namespace ros_glue
}  // namespace continuum_navigation
