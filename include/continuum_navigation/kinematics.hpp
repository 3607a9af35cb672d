/**
 * @file kinematics.hpp
 * @brief Forward kinematics and position Jacobians of N constant-curvature segments in
 *        tendon space (Eqs. 1-3, 7, 10).
 *
 * A point on the backbone is the xi vector of Eq. 2, written here as a BackbonePoint: the index
 * i of its segment (0-based) and its fraction xi_i in [0, 1] along it; earlier segments are at 1,
 * later ones at 0. The state q holds 3 n tendon deviations, segment-major, for the n <= N
 * segments taken into account (the active segments of Sec. II-B); quantities of later segments
 * are not defined for it.
 */
#pragma once

#include "continuum_navigation/manipulator_parameters.hpp"
#include "continuum_navigation/segment_kinematics.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace continuum_navigation {

/// The xi vector of Eq. 2: segment index (0-based) and fraction along it in [0, 1].
struct BackbonePoint {
  int segment = 0;
  double fraction = 1.0;
};

/// Tip of segment i (chi_i of Eq. 7).
inline BackbonePoint tipOf(int segment) { return BackbonePoint{segment, 1.0}; }

class Kinematics;

/**
 * @brief Kinematics evaluated at one state q: per-segment frames and derivatives, reused by every
 *        point query. Call update() with a new q in a loop; it allocates only when n grows.
 */
class ChainState {
 public:
  explicit ChainState(const Kinematics& kinematics);
  ChainState(const Kinematics& kinematics, const Eigen::Ref<const Eigen::VectorXd>& q);

  /**
   * @brief Re-evaluates at q (3 n entries, 1 <= n <= N).
   * @throws std::invalid_argument on a wrong size or a non-finite entry;
   *         std::domain_error if a segment's arc length s_i = L + mean(l_i) is not positive.
   */
  void update(const Eigen::Ref<const Eigen::VectorXd>& q);
  /// As update(), the pose only: positions and poses, no Jacobians (they throw
  /// std::logic_error until the next update()). For look-aheads that need only the body. The
  /// leading segments whose tendons equal those of the last evaluation are kept, not
  /// re-evaluated (keptSegments()): a look-ahead that moves one tendon re-evaluates only from
  /// its segment on.
  void updatePose(const Eigen::Ref<const Eigen::VectorXd>& q);
  /// Leading segments the last updatePose() kept from the evaluation before it (0 after
  /// update() or a change of n).
  int keptSegments() const { return kept_segments_; }

  int numSegments() const { return num_segments_; }  ///< n, segments in the current q
  int stateSize() const { return 3 * num_segments_; }
  const Eigen::VectorXd& state() const { return q_; }

  /// Pose of a backbone point in the world (base) frame, Eq. 2: z along the backbone tangent.
  Eigen::Isometry3d pose(const BackbonePoint& point) const;
  /// Position p(q, xi) [m].
  Eigen::Vector3d position(const BackbonePoint& point) const;
  /// Position Jacobian J(q, xi) = dp/dq, 3 x 3n (Eq. 3) [m/m].
  Eigen::Matrix3Xd jacobian(const BackbonePoint& point) const;
  /// Position and Jacobian together; jacobian is resized to 3 x 3n.
  void positionAndJacobian(const BackbonePoint& point, Eigen::Vector3d* position,
                           Eigen::Matrix3Xd* jacobian) const;

  /**
   * @brief A point rigidly attached to the tip frame of a segment (an EM sensor mounted beside
   *        the backbone on the end disk): p = p_tip + R_tip offset.
   * @param segment 0-based, < numSegments(); @param offset in the tip frame of Eq. 2 [m].
   */
  Eigen::Vector3d attachedPosition(int segment, const Eigen::Vector3d& offset) const;
  /// The attached point and its Jacobian dp/dq, 3 x 3n [m/m]; jacobian is resized.
  void attachedPositionAndJacobian(int segment, const Eigen::Vector3d& offset,
                                   Eigen::Vector3d* position, Eigen::Matrix3Xd* jacobian) const;

  /**
   * @brief The backbone samples of Kinematics::backboneSamples(n) with per_segment samples per
   *        segment (the base, then per_segment per segment, each segment's last at its tip),
   *        stepped along each arc in its bending plane by the angle sum formulas: position() of
   *        each to rounding (< 1e-14 m), without a sine or cosine per sample.
   * @param per_segment >= 1; @param positions resized to 1 + n per_segment, world [m].
   * @param first_segment only the samples of segments from this one on are written; those of
   *        the segments before it must already be in positions (a call on the same chain before
   *        an updatePose() that kept them: first_segment <= keptSegments()).
   * @throws std::invalid_argument if first_segment is not in [0, n] or, > 0, positions does not
   *         hold 1 + n per_segment samples.
   */
  void evenSamplePositions(int per_segment, std::vector<Eigen::Vector3d>* positions,
                           int first_segment = 0) const;

  /// y = g(q) of Eq. 7: tip positions of all n segments stacked, 3n [m].
  Eigen::VectorXd tipPositions() const;
  /// C of Eq. 10: tip Jacobians stacked, 3n x 3n.
  Eigen::MatrixXd tipJacobian() const;

  /// Frame at the base of segment i (tip of segment i-1; identity for i = 0).
  const Eigen::Isometry3d& segmentBase(int i) const { return segments_[i].base; }
  /// Arc parameters of segment i.
  SegmentConfiguration configuration(int i) const;

 private:
  struct Segment {
    CurvatureVector curvature;
    Eigen::Matrix3d curvature_jacobian;  // d(u, v, s)/dq_i
    Eigen::Isometry3d base;              // world <- segment base
    Eigen::Vector3d tip_position;        // world
    Eigen::Matrix3d tip_rotation;        // world <- tip frame
    Eigen::Matrix3d tip_linear;          // world, columns dt_tip/dl_ij (base-frame arc, rotated)
    Eigen::Matrix3d tip_angular;         // world, columns angular velocity per dl_ij
  };

  void checkPoint(const BackbonePoint& point) const;
  void update(const Eigen::Ref<const Eigen::VectorXd>& q, bool with_derivatives);

  const Kinematics* kinematics_;
  int num_segments_ = 0;
  bool has_derivatives_ = false;
  bool evaluated_ = false;  // every segment of q_ is evaluated (a throwing update leaves false)
  int kept_segments_ = 0;
  Eigen::VectorXd q_;
  std::vector<Segment> segments_;
};

/**
 * @brief Geometry of the manipulator and the point sets used by the estimator and controller.
 */
class Kinematics {
 public:
  /// @throws std::invalid_argument if the parameters are out of range.
  explicit Kinematics(const ManipulatorParameters& parameters);

  const ManipulatorParameters& parameters() const { return parameters_; }
  int numSegments() const { return parameters_.num_segments; }
  int stateSize() const { return 3 * parameters_.num_segments; }

  /// Evaluates the chain at q (3 n entries, n <= N).
  ChainState evaluate(const Eigen::Ref<const Eigen::VectorXd>& q) const {
    return ChainState(*this, q);
  }

  /**
   * @brief Evenly spaced backbone samples of the first n segments: the base, then
   *        samples_per_segment points per segment ending at its tip (1 + n M points).
   */
  std::vector<BackbonePoint> backboneSamples(int n) const;
  std::vector<BackbonePoint> backboneSamples() const { return backboneSamples(numSegments()); }

  /**
   * @brief Points subjected to potential (Sec. III-B): psps_per_segment per segment, evenly from
   *        the tip (fraction 1) down to 1/P near the base, segment by segment.
   */
  std::vector<BackbonePoint> psps() const;

 private:
  ManipulatorParameters parameters_;
};

}  // namespace continuum_navigation
