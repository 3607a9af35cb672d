/**
 * @file true_body.hpp
 * @brief The simulated arm's true body for a plant state: the constant-curvature model itself
 *        (`plant.model: constant_curvature`, the estimator's own model) or the Cosserat rod
 *        (`plant.model: cosserat`, docs/cosserat.md). What the tracker measures and what the
 *        estimation metrics compare with.
 */
#pragma once

#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/simulation/cosserat_rod.hpp"
#include "continuum_navigation/simulation/plant.hpp"

#include <Eigen/Geometry>

#include <memory>

namespace continuum_navigation {

class TrueBody {
 public:
  /// @throws std::invalid_argument on invalid Cosserat parameters (plant.model: cosserat).
  TrueBody(const Kinematics& kinematics, const PlantParameters& plant,
           const CosseratRodParameters& cosserat);

  /**
   * @brief The body for the plant's state (tendon deviations l, 3N [m]): the chain at l, or the
   *        rod's equilibrium for l (CosseratRod::solveForState, warm-started from the last one).
   * @throws RodSolveError if the rod finds no equilibrium.
   */
  void update(const Eigen::VectorXd& state);

  /// Backbone tip of every segment, 3N [m].
  const Eigen::VectorXd& tipPositions() const { return tips_; }
  /// Where the tracker's sensors are, 3N [m]: the tips, or the rod's sensors on the end disks.
  const Eigen::VectorXd& sensorPositions() const { return sensors_; }
  /**
   * @brief The backbone shape error [m]: the largest distance between the estimated body and
   *        this one at the same backbone points (the base, samples_per_segment per segment, the
   *        tips), the estimate's inactive segments at their placeholders.
   */
  double shapeError(const ChainState& estimate) const;

  /// Pose of a backbone point (base frame: z along the backbone) [m]: the chain's, or the rod's
  /// at the same fraction of the segment (between nodes: position interpolated, rotation slerped).
  Eigen::Isometry3d pose(const BackbonePoint& point) const;

  /// Position of a backbone point [m]: the chain's (ChainState::position) or the rod's (pose()).
  Eigen::Vector3d position(const BackbonePoint& point) const;

  /// Positions of the given backbone points [m], in order (e.g. CollisionWorld::samplePoints()).
  std::vector<Eigen::Vector3d> positions(const std::vector<BackbonePoint>& points) const;
  /// Positions of Kinematics::backboneSamples(), the points of CollisionWorld::samplePoints()
  /// [m]: of the chain stepped along its arcs (ChainState::evenSamplePositions, positions() to
  /// rounding, without a sine per sample), of the rod as positions().
  void samplePositions(std::vector<Eigen::Vector3d>* samples) const;

  bool isCosserat() const { return rod_ != nullptr; }
  /// The rod (plant.model: cosserat), else nullptr.
  const CosseratRod* rod() const { return rod_.get(); }
  int numSegments() const { return kinematics_->numSegments(); }
  /// The chain at the last state (the body itself with the constant-curvature model; with the
  /// rod it is not updated), evaluated by ChainState::updatePose: positions and poses only.
  const ChainState& chain() const { return chain_; }

 private:
  const Kinematics* kinematics_;
  ChainState chain_;
  std::unique_ptr<CosseratRod> rod_;
  Eigen::VectorXd tips_;
  Eigen::VectorXd sensors_;
};

}  // namespace continuum_navigation
