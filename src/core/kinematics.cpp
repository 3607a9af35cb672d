#include "continuum_navigation/kinematics.hpp"

#include "continuum_navigation/validation.hpp"

#include <stdexcept>
#include <string>

namespace continuum_navigation {

Kinematics::Kinematics(const ManipulatorParameters& parameters) : parameters_(parameters) {
  parameters_.validate();
}

std::vector<BackbonePoint> Kinematics::backboneSamples(int n) const {
  const int m = parameters_.samples_per_segment;
  std::vector<BackbonePoint> points;
  points.reserve(1 + n * m);
  points.push_back(BackbonePoint{0, 0.0});
  for (int i = 0; i < n; ++i) {
    for (int k = 1; k <= m; ++k) points.push_back(BackbonePoint{i, static_cast<double>(k) / m});
  }
  return points;
}

std::vector<BackbonePoint> Kinematics::psps() const {
  const int p = parameters_.psps_per_segment;
  std::vector<BackbonePoint> points;
  points.reserve(numSegments() * p);
  for (int i = 0; i < numSegments(); ++i) {
    for (int k = p; k >= 1; --k) points.push_back(BackbonePoint{i, static_cast<double>(k) / p});
  }
  return points;
}

ChainState::ChainState(const Kinematics& kinematics) : kinematics_(&kinematics) {}

ChainState::ChainState(const Kinematics& kinematics, const Eigen::Ref<const Eigen::VectorXd>& q)
    : kinematics_(&kinematics) {
  update(q);
}

void ChainState::update(const Eigen::Ref<const Eigen::VectorXd>& q) { update(q, true); }

void ChainState::updatePose(const Eigen::Ref<const Eigen::VectorXd>& q) { update(q, false); }

void ChainState::update(const Eigen::Ref<const Eigen::VectorXd>& q, bool with_derivatives) {
  const int max_size = kinematics_->stateSize();
  if (q.size() == 0 || q.size() % 3 != 0 || q.size() > max_size) {
    throw std::invalid_argument(
        "tendon state has " + std::to_string(q.size()) +
        " entries, expected 3 n with 1 <= n <= " + std::to_string(kinematics_->numSegments()));
  }
  validation::requireFinite("tendon state", q);
  const double L = kinematics_->parameters().segment_length;
  const double d = kinematics_->parameters().tendon_radius;

  const int n = static_cast<int>(q.size() / 3);
  int kept = 0;
  if (!with_derivatives && evaluated_ && n == num_segments_) {
    while (kept < n && q.segment<3>(3 * kept) == q_.segment<3>(3 * kept)) ++kept;
  }
  evaluated_ = false;
  kept_segments_ = 0;
  num_segments_ = n;
  q_ = q;
  segments_.resize(num_segments_);
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  if (kept > 0) {
    const Segment& last_kept = segments_[kept - 1];
    base.linear() = last_kept.tip_rotation;
    base.translation() = last_kept.tip_position;
  }
  for (int i = kept; i < num_segments_; ++i) {
    Segment& seg = segments_[i];
    const Eigen::Vector3d qi = q.segment<3>(3 * i);
    seg.curvature = segment::tendonToCurvature(qi, L, d);
    const SegmentTransform t =
        segment::transform(seg.curvature.u, seg.curvature.v, seg.curvature.s, with_derivatives);
    seg.base = base;
    if (with_derivatives) {
      seg.curvature_jacobian = segment::curvatureJacobian(qi, L, d);
      const Eigen::Matrix3d& rb = base.linear();
      seg.tip_linear = rb * t.d_translation * seg.curvature_jacobian;
      seg.tip_angular = rb * t.d_rotation * seg.curvature_jacobian;
    }
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.linear() = t.rotation;
    local.translation() = t.translation;
    base = base * local;
    seg.tip_position = base.translation();
    seg.tip_rotation = base.linear();
  }
  has_derivatives_ = with_derivatives;
  kept_segments_ = kept;
  evaluated_ = true;
}

void ChainState::evenSamplePositions(int per_segment, std::vector<Eigen::Vector3d>* positions,
                                     int first_segment) const {
  // The messages are built only for the error: a hot path.
  if (per_segment < 1 || per_segment > 100000) {
    validation::requireIntInRange("samples per segment", per_segment, 1, 100000);
  }
  const std::size_t count = 1 + static_cast<std::size_t>(num_segments_) * per_segment;
  if (first_segment < 0 || first_segment > num_segments_) {
    validation::requireIntInRange("first segment of the samples", first_segment, 0,
                                  num_segments_);
  }
  if (first_segment > 0 && positions->size() != count) {
    throw std::invalid_argument("samples from segment " + std::to_string(first_segment) +
                                " need the earlier ones: positions holds " +
                                std::to_string(positions->size()) + ", expected " +
                                std::to_string(count));
  }
  positions->resize(count);
  std::size_t next = 1 + static_cast<std::size_t>(first_segment) * per_segment;
  (*positions)[0] = Eigen::Vector3d::Zero();
  for (int i = first_segment; i < num_segments_; ++i) {
    const Segment& seg = segments_[i];
    // The arc lies in its bending plane: with a_k = sin(theta_k) / kappa, b_k = (1 -
    // cos(theta_k)) / kappa^2 and c_k = cos(theta_k) at theta_k = k kappa s / M, one step of the
    // angle sum formulas gives the next sample; (u b_k, v b_k, a_k) is its translation.
    const double u = seg.curvature.u, v = seg.curvature.v, kk = u * u + v * v;
    double g = 0.0, h = 0.0;  // a_1 and b_1
    segment::arcProfile(kk, seg.curvature.s / per_segment, &g, &h);
    const double c1 = 1.0 - kk * h;  // cos of one step's angle
    const Eigen::Matrix3d& r = seg.base.linear();
    const Eigen::Vector3d bend = r.col(0) * u + r.col(1) * v;  // R (u, v, 0)
    double a = 0.0, b = 0.0, c = 1.0;
    for (int k = 1; k < per_segment; ++k) {
      const double a_next = c1 * a + g * c;
      b = h + c1 * b + g * a;
      c = c1 * c - kk * g * a;
      a = a_next;
      (*positions)[next++] = seg.base.translation() + b * bend + a * r.col(2);
    }
    (*positions)[next++] = seg.tip_position;
  }
}

void ChainState::checkPoint(const BackbonePoint& point) const {
  if (point.segment < 0 || point.segment >= num_segments_) {
    throw std::invalid_argument("backbone point segment " + std::to_string(point.segment) +
                                " is out of range: expected [0, " +
                                std::to_string(num_segments_ - 1) + "]");
  }
  if (!(point.fraction >= 0.0 && point.fraction <= 1.0)) {
    throw std::invalid_argument("backbone point fraction " +
                                validation::formatValue(point.fraction) +
                                " is out of range: expected [0, 1]");
  }
}

SegmentConfiguration ChainState::configuration(int i) const {
  return segment::toConfiguration(segments_.at(i).curvature);
}

Eigen::Isometry3d ChainState::pose(const BackbonePoint& point) const {
  checkPoint(point);
  const Segment& seg = segments_[point.segment];
  const SegmentTransform t =
      segment::transform(seg.curvature.u, seg.curvature.v, point.fraction * seg.curvature.s, false);
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
  local.linear() = t.rotation;
  local.translation() = t.translation;
  return seg.base * local;
}

Eigen::Vector3d ChainState::position(const BackbonePoint& point) const {
  checkPoint(point);
  const Segment& seg = segments_[point.segment];
  if (point.fraction == 1.0) return seg.tip_position;
  return seg.base *
         segment::translation(seg.curvature.u, seg.curvature.v, point.fraction * seg.curvature.s);
}

void ChainState::positionAndJacobian(const BackbonePoint& point, Eigen::Vector3d* position,
                                     Eigen::Matrix3Xd* jacobian) const {
  checkPoint(point);
  if (!has_derivatives_) {
    throw std::logic_error("ChainState: a Jacobian of a chain evaluated by updatePose()");
  }
  const int i = point.segment;
  const Segment& seg = segments_[i];
  jacobian->setZero(3, 3 * num_segments_);

  // The point's own segment: only its arc moves the point relative to the segment base.
  if (point.fraction == 1.0) {
    *position = seg.tip_position;
    jacobian->middleCols<3>(3 * i) = seg.tip_linear;
  } else {
    const double xi = point.fraction;
    SegmentTransform t =
        segment::transform(seg.curvature.u, seg.curvature.v, xi * seg.curvature.s, true);
    t.d_translation.col(2) *= xi;  // the point's arc length is xi s
    *position = seg.base * t.translation;
    jacobian->middleCols<3>(3 * i) = seg.base.linear() * t.d_translation * seg.curvature_jacobian;
  }
  // Earlier segments move everything distal to their tip rigidly: v + omega x (p - o_tip).
  for (int j = 0; j < i; ++j) {
    const Segment& sj = segments_[j];
    const Eigen::Vector3d r = *position - sj.tip_position;
    for (int k = 0; k < 3; ++k) {
      jacobian->col(3 * j + k) = sj.tip_linear.col(k) + sj.tip_angular.col(k).cross(r);
    }
  }
}

Eigen::Vector3d ChainState::attachedPosition(int segment, const Eigen::Vector3d& offset) const {
  checkPoint(tipOf(segment));
  const Segment& seg = segments_[segment];
  return seg.tip_position + seg.tip_rotation * offset;
}

void ChainState::attachedPositionAndJacobian(int segment, const Eigen::Vector3d& offset,
                                             Eigen::Vector3d* position,
                                             Eigen::Matrix3Xd* jacobian) const {
  positionAndJacobian(tipOf(segment), position, jacobian);
  // The point rides on the tip frame: every tendon that turns the frame by omega moves it by
  // omega x r on top of what it moves the tip.
  const Eigen::Vector3d r = segments_[segment].tip_rotation * offset;
  *position += r;
  for (int j = 0; j <= segment; ++j) {
    const Segment& sj = segments_[j];
    for (int k = 0; k < 3; ++k) jacobian->col(3 * j + k) += sj.tip_angular.col(k).cross(r);
  }
}

Eigen::Matrix3Xd ChainState::jacobian(const BackbonePoint& point) const {
  Eigen::Vector3d p;
  Eigen::Matrix3Xd jac;
  positionAndJacobian(point, &p, &jac);
  return jac;
}

Eigen::VectorXd ChainState::tipPositions() const {
  Eigen::VectorXd y(3 * num_segments_);
  for (int i = 0; i < num_segments_; ++i) y.segment<3>(3 * i) = segments_[i].tip_position;
  return y;
}

Eigen::MatrixXd ChainState::tipJacobian() const {
  const int n3 = 3 * num_segments_;
  Eigen::MatrixXd c(n3, n3);
  Eigen::Vector3d p;
  Eigen::Matrix3Xd jac;
  for (int i = 0; i < num_segments_; ++i) {
    positionAndJacobian(tipOf(i), &p, &jac);
    c.middleRows<3>(3 * i) = jac;
  }
  return c;
}

}  // namespace continuum_navigation
