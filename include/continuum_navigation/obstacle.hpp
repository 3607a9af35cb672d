/**
 * @file obstacle.hpp
 * @brief Obstacles of the environment (Sec. IV-B): FCL-representable shapes moving at constant
 *        linear and angular velocity. Shapes and dimensions follow msg/Obstacle.msg.
 */
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace continuum_navigation {

/// The physical range of an obstacle that validate() accepts: dimensions [m], distance of its
/// origin from the world origin [m], linear [m/s] and angular [rad/s] speed.
constexpr double kMinObstacleSize = 1e-6;
constexpr double kMaxObstacleSize = 1e3;
constexpr double kMaxObstacleDistance = 1e4;
constexpr double kMaxObstacleSpeed = 1e3;

/// Shape codes, equal to the constants of msg/Obstacle.msg.
enum class ObstacleShape : std::uint8_t { SPHERE = 0, BOX = 1, CYLINDER = 2, CAPSULE = 3 };

/// "sphere", "box", "cylinder", "capsule".
const char* shapeName(ObstacleShape shape);

/// @throws std::invalid_argument if code is not one of the msg/Obstacle.msg constants.
ObstacleShape shapeFromCode(int code);

/// @throws std::invalid_argument if name is not sphere, box, cylinder or capsule.
ObstacleShape shapeFromName(const std::string& name);

/// Number of dimensions a shape takes: sphere 1, box 3, cylinder 2, capsule 2.
std::size_t dimensionCount(ObstacleShape shape);

/**
 * @brief One obstacle. Its pose holds at reference_time; between updates it moves at constant
 *        velocity (the paper's obstacle moves at constant speed).
 *
 * Dimensions [m] by shape (msg/Obstacle.msg):
 * - SPHERE:   [radius]
 * - BOX:      [size_x, size_y, size_z] (full edge lengths, centred on the origin)
 * - CYLINDER: [radius, length] (axis on local z, centred on the origin)
 * - CAPSULE:  [radius, length] (length of the cylindrical part, axis on local z, centred)
 */
struct Obstacle {
  std::string id;                               ///< name used in messages and errors
  ObstacleShape shape = ObstacleShape::SPHERE;  ///< FCL shape
  std::vector<double> dimensions{0.01};         ///< [m], see above (default: 1 cm sphere)
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< world <- obstacle at reference_time
  Eigen::Vector3d linear_velocity = Eigen::Vector3d::Zero();   ///< of the origin, world [m/s]
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  ///< world frame [rad/s]
  double reference_time = 0.0;                                 ///< time at which pose holds [s]
  /// The obstacle holds the arm's base (a mounting plate, a floor): the body capsules that start
  /// within one body radius of the base (by arc length), which touch it in every configuration,
  /// are not checked against it.
  bool touches_base = false;
  /// Its own range of influence rho0 of Eq. 13 [m]; 0: the controller's avoidance.rho0. A
  /// surface the body is always near (a mounting plate, a table under a low arm) needs a range
  /// shorter than the body's usual clearance to it, or its push reshapes every motion.
  double range_of_influence = 0.0;

  /// Whether a point of it moves: a fixed one cannot run into an arm that stands still.
  bool moves() const { return !linear_velocity.isZero(0.0) || !angular_velocity.isZero(0.0); }

  /**
   * @brief Checks shape, dimension count, dimensions (in [kMinObstacleSize, kMaxObstacleSize];
   *        a capsule's length may be 0), pose (within kMaxObstacleDistance of the origin, rotation
   *        orthonormal), velocities (at most kMaxObstacleSpeed) and range_of_influence (0 or
   *        in [kMinObstacleSize, kMaxObstacleSize]).
   * @throws std::invalid_argument naming the obstacle id, the field, its value and the range.
   */
  void validate() const;

  /// Pose at time t [s]: translation + (t - t_ref) v, rotation exp((t - t_ref) omega) R.
  Eigen::Isometry3d poseAt(double t) const;

  /// Copy moved to time t [s] (pose = poseAt(t), reference_time = t).
  Obstacle at(double t) const;

  /// Velocity of a point of the (rigid) obstacle at its current pose: v + omega x (p - origin)
  /// [m/s], point in world [m].
  Eigen::Vector3d velocityAt(const Eigen::Vector3d& point) const;

  /**
   * @brief Obstacles that together cover the volume this one sweeps from reference_time to
   *        reference_time + horizon (not in the paper; used to react to where an obstacle is
   *        going, not only to where it is).
   *
   * A sphere translating at v sweeps a capsule of its radius whose axis runs from its centre to
   * centre + horizon v: one exact capsule is returned (rotation does not change a sphere). A
   * capsule translating along its own axis sweeps a longer capsule, also exact. Any other shape
   * or motion is approximated by copies at evenly spaced instants, spaced so that consecutive
   * copies move by at most the shape's bounding radius (at most 9 copies); the volume between
   * the copies of a fast box can then be missed. An obstacle that does not move, or horizon 0,
   * gives the obstacle itself. Every piece keeps the velocity of the obstacle; a single piece
   *        keeps its id, several are named `<id>/<k>` (ids stay unique).
   * @param horizon [s], >= 0.
   * @throws std::invalid_argument if horizon is negative or not finite.
   */
  std::vector<Obstacle> sweptVolume(double horizon) const;

  /// sweptVolume(horizon) assigned into *pieces, whose elements keep their storage (no
  /// allocation when a control loop sweeps the same obstacles every step).
  void sweptVolume(double horizon, std::vector<Obstacle>* pieces) const;

  /// Radius of the smallest sphere about the origin that contains the shape [m].
  double boundingRadius() const;

  /// A sphere of radius [m] centred at centre [m] moving at velocity [m/s] from time t0 [s].
  static Obstacle sphere(const std::string& id, double radius, const Eigen::Vector3d& centre,
                         const Eigen::Vector3d& velocity = Eigen::Vector3d::Zero(),
                         double t0 = 0.0);
};

/// Validates every obstacle (see Obstacle::validate) and that ids are unique if non-empty.
void validateObstacles(const std::vector<Obstacle>& obstacles);

/// Every obstacle moved to time t [s].
std::vector<Obstacle> obstaclesAt(const std::vector<Obstacle>& obstacles, double t);
/// The same into moved, whose elements' storage (ids, dimensions) is reused: for a loop that
/// moves the same obstacles every step.
void obstaclesAt(const std::vector<Obstacle>& obstacles, double t, std::vector<Obstacle>* moved);
/// The same for the obstacles `indices` (into `obstacles`) only, in that order.
void obstaclesAt(const std::vector<Obstacle>& obstacles, const std::vector<std::size_t>& indices,
                 double t, std::vector<Obstacle>* moved);

}  // namespace continuum_navigation
