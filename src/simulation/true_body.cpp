#include "continuum_navigation/simulation/true_body.hpp"

#include <algorithm>

namespace continuum_navigation {

TrueBody::TrueBody(const Kinematics& kinematics, const PlantParameters& plant,
                   const CosseratRodParameters& cosserat)
    : kinematics_(&kinematics), chain_(kinematics) {
  if (plant.model == PlantParameters::Model::kCosserat) {
    rod_ = std::make_unique<CosseratRod>(kinematics.parameters(), cosserat);
  }
  update(Eigen::VectorXd::Zero(kinematics.stateSize()));
}

void TrueBody::update(const Eigen::VectorXd& state) {
  if (rod_) {
    const RodShape& shape = rod_->solveForState(state);
    tips_.resize(state.size());
    for (int i = 0; i < kinematics_->numSegments(); ++i) tips_.segment<3>(3 * i) = shape.tip(i);
    sensors_ = rod_->sensorPositions();
  } else {
    chain_.updatePose(state);  // the body's points only: no Jacobians
    tips_ = chain_.tipPositions();
    sensors_ = tips_;
  }
}

Eigen::Isometry3d TrueBody::pose(const BackbonePoint& point) const {
  if (!rod_) return chain_.pose(point);
  // The rod's nodes are evenly spaced in arc length: the same fraction of its segment.
  const RodShape& shape = rod_->shape();
  const std::size_t per =
      (shape.positions.size() - 1) / static_cast<std::size_t>(kinematics_->numSegments());
  const double node = (point.segment + point.fraction) * static_cast<double>(per);
  const std::size_t below =
      std::min(static_cast<std::size_t>(node), shape.positions.size() - 2);
  const double w = node - static_cast<double>(below);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = (1.0 - w) * shape.positions[below] + w * shape.positions[below + 1];
  const Eigen::Quaterniond a(shape.rotations[below]), b(shape.rotations[below + 1]);
  pose.linear() = a.slerp(w, b).toRotationMatrix();
  return pose;
}

Eigen::Vector3d TrueBody::position(const BackbonePoint& point) const {
  return rod_ ? pose(point).translation() : chain_.position(point);
}

std::vector<Eigen::Vector3d> TrueBody::positions(const std::vector<BackbonePoint>& points) const {
  std::vector<Eigen::Vector3d> result;
  result.reserve(points.size());
  for (const BackbonePoint& point : points) result.push_back(position(point));
  return result;
}

void TrueBody::samplePositions(std::vector<Eigen::Vector3d>* samples) const {
  if (rod_) {
    *samples = positions(kinematics_->backboneSamples());
  } else {
    chain_.evenSamplePositions(kinematics_->parameters().samples_per_segment, samples);
  }
}

double TrueBody::shapeError(const ChainState& estimate) const {
  const int n = kinematics_->numSegments();
  const int samples = kinematics_->parameters().samples_per_segment;
  double error = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k <= samples; ++k) {
      if (i > 0 && k == 0) continue;  // the previous segment's tip
      const BackbonePoint point{i, static_cast<double>(k) / samples};
      error = std::max(error, (estimate.position(point) - pose(point).translation()).norm());
    }
  }
  return error;
}

}  // namespace continuum_navigation
