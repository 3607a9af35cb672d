/**
 * @file markers.hpp
 * @brief rviz markers shared by the nodes: body tubes, points, arrows, obstacles.
 *
 * Colours (legend in docs/ros.md): true body red, estimated body blue, obstacles black,
 * PSPs yellow, active repulsion vectors magenta, target green, tip covariance light blue.
 */
#pragma once

#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/simulation/fixed_scenario.hpp"

#include <continuum_navigation/ObstacleArray.h>

#include <std_msgs/ColorRGBA.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>
#include <Eigen/Core>

#include <string>
#include <vector>

namespace continuum_navigation {
namespace ros_glue {

namespace colors {
std_msgs::ColorRGBA trueBody();
std_msgs::ColorRGBA estimatedBody();
std_msgs::ColorRGBA obstacle();
std_msgs::ColorRGBA workspace();  ///< the static workspace (a plate), see-through
std_msgs::ColorRGBA psp();
std_msgs::ColorRGBA repulsion();
std_msgs::ColorRGBA target();
std_msgs::ColorRGBA covariance();
}  // namespace colors

/// A marker with header, namespace, id, type, colour and identity pose set.
visualization_msgs::Marker makeMarker(const std_msgs::Header& header, const std::string& ns, int id,
                                      int type, const std_msgs::ColorRGBA& color);

/**
 * @brief The body as a tube through the backbone samples of the chain's segments (LINE_STRIP of
 *        width 2 radius) plus a sphere at every segment tip (where the EM sensors sit).
 * @param radius body radius [m].
 */
std::vector<visualization_msgs::Marker> bodyMarkers(const Kinematics& kinematics,
                                                    const ChainState& chain,
                                                    const std_msgs::Header& header,
                                                    const std::string& ns, double radius,
                                                    const std_msgs::ColorRGBA& color);

/// The same tube and tip spheres from given backbone points (base to tip) and tips [m].
std::vector<visualization_msgs::Marker> bodyMarkers(const std::vector<Eigen::Vector3d>& backbone,
                                                    const std::vector<Eigen::Vector3d>& tips,
                                                    const std_msgs::Header& header,
                                                    const std::string& ns, double radius,
                                                    const std_msgs::ColorRGBA& color);

/// SPHERE_LIST of points of the given diameter [m].
visualization_msgs::Marker pointsMarker(const std_msgs::Header& header, const std::string& ns,
                                        int id, const std::vector<Eigen::Vector3d>& points,
                                        double diameter, const std_msgs::ColorRGBA& color);

/// ARROW from start to end, shaft diameter [m].
visualization_msgs::Marker arrowMarker(const std_msgs::Header& header, const std::string& ns,
                                       int id, const Eigen::Vector3d& start,
                                       const Eigen::Vector3d& end, double shaft_diameter,
                                       const std_msgs::ColorRGBA& color);

/// One marker per obstacle shape (capsules as a cylinder and two spheres) in namespace ns.
std::vector<visualization_msgs::Marker> obstacleMarkers(const ObstacleArray& obstacles,
                                                        const std::string& ns,
                                                        const std_msgs::ColorRGBA& color);

/// The circle of Fig. 5 as a thin LINE_STRIP (namespace "circle").
visualization_msgs::Marker circleMarker(const std_msgs::Header& header,
                                        const CircleTrajectory& circle);

/// A DELETEALL marker for namespace-free clearing of stale markers (ids that disappeared).
visualization_msgs::Marker deleteAllMarker(const std_msgs::Header& header, const std::string& ns);

}  // namespace ros_glue
}  // namespace continuum_navigation
