#include "continuum_navigation/simulation/cosserat_rod.hpp"

#include "continuum_navigation/validation.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace continuum_navigation {

namespace {
/// Tendon length error [m] the length solve aims at: 1e-8 m of stretch, 2e-4 N at the default
/// stiffness.
constexpr double kExactLength = 1e-8;

constexpr double kPi = 3.14159265358979323846;

/// Fixed-point tolerance of the length Jacobian's probes [m]: a thousandth of a probe's path
/// change, so that the differences keep three digits.
constexpr double kProbeTolerance = 1e-12;

Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// exp(hat(theta)) and its integral int_0^1 exp(tau hat(theta)) dtau, by series for small angles
/// (so the straight rod is exact and smooth).
void exponentials(const Eigen::Vector3d& theta, Eigen::Matrix3d* rotation,
                  Eigen::Matrix3d* integral) {
  const double t2 = theta.squaredNorm();
  double a, b, c;  // exp = I + a W + b W^2, integral = I + b W + c W^2
  if (t2 < 1e-4) {
    a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
    b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
    c = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0;
  } else {
    const double t = std::sqrt(t2);
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
    c = (t - std::sin(t)) / (t2 * t);
  }
  const Eigen::Matrix3d w = hat(theta);
  const Eigen::Matrix3d w2 = w * w;
  *rotation = Eigen::Matrix3d::Identity() + a * w + b * w2;
  *integral = Eigen::Matrix3d::Identity() + b * w + c * w2;
}

/// A tendon's stretch where it goes from slack to taut is smoothed over this [m]: T = k
/// softplus(stretch), so the tension is a smooth function of the path (Newton converges at the
/// switch); a slack tendon pulls with 0.014 N at the switch and e^-20 of that 20 um before it.
constexpr double kSlackSmoothing = 1e-6;

/// Broyden's rank-one update: afterwards the Jacobian maps the step de onto the change dg of the
/// residual it made, and is unchanged on the directions orthogonal to de.
void broydenUpdate(const Eigen::VectorXd& de, const Eigen::VectorXd& dg,
                   Eigen::MatrixXd* jacobian) {
  const double squared = de.squaredNorm();
  if (squared > 0.0) *jacobian += (dg - *jacobian * de) * de.transpose() / squared;
}

/// softplus of a stretch [m] and its derivative.
double softplus(double stretch, double* slope) {
  const double x = stretch / kSlackSmoothing;
  *slope = x > 0.0 ? 1.0 / (1.0 + std::exp(-x)) : std::exp(x) / (1.0 + std::exp(x));
  return x > 0.0 ? stretch + kSlackSmoothing * std::log1p(std::exp(-x))
                 : kSlackSmoothing * std::log1p(std::exp(x));
}

}  // namespace

double CosseratRodParameters::bendingStiffness() const {
  return youngs_modulus * kPi * std::pow(backbone_radius, 4) / 4.0;
}

double CosseratRodParameters::torsionalStiffness() const {
  const double shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio));
  return shear_modulus * kPi * std::pow(backbone_radius, 4) / 2.0;
}

double CosseratRodParameters::linearMass() const {
  return backbone_density * kPi * backbone_radius * backbone_radius + added_linear_mass;
}

void CosseratRodParameters::setMount(const std::string& mount) {
  const double g = gravity().norm();
  Eigen::Vector3d direction;
  if (mount == "upright") {
    direction = -Eigen::Vector3d::UnitZ();
  } else if (mount == "horizontal") {
    direction = -Eigen::Vector3d::UnitX();
  } else if (mount == "hanging") {
    direction = Eigen::Vector3d::UnitZ();
  } else {
    throw std::invalid_argument("cosserat.mount = '" + mount +
                                "' is not a mount: expected upright, horizontal or hanging");
  }
  gravity_x = g * direction.x();
  gravity_y = g * direction.y();
  gravity_z = g * direction.z();
}

Eigen::Vector3d CosseratRodParameters::gravity() const {
  return Eigen::Vector3d(gravity_x, gravity_y, gravity_z);
}

Eigen::Vector3d CosseratRodParameters::sensorOffset() const {
  return Eigen::Vector3d(sensor_offset_x, sensor_offset_y, sensor_offset_z);
}

void CosseratRodParameters::validate() const {
  using namespace validation;
  requireInRange("cosserat.youngs_modulus", youngs_modulus, 1e3, 1e12);
  requireInRange("cosserat.poisson_ratio", poisson_ratio, 0.0, 0.4999);
  requireInRange("cosserat.backbone_radius", backbone_radius, 1e-5, 0.1);
  requireInRange("cosserat.backbone_density", backbone_density, 0.0, 1e5);
  requireInRange("cosserat.added_linear_mass", added_linear_mass, 0.0, 1e3);
  requireInRange("cosserat.payload", payload, 0.0, 1e3);
  requireInRange("cosserat.tendon_stiffness", tendon_stiffness, 1.0, 1e9);
  requireInRange("cosserat.gravity_x", gravity_x, -1e3, 1e3);
  requireInRange("cosserat.gravity_y", gravity_y, -1e3, 1e3);
  requireInRange("cosserat.gravity_z", gravity_z, -1e3, 1e3);
  requireInRange("cosserat.sensor_offset_x", sensor_offset_x, -0.1, 0.1);
  requireInRange("cosserat.sensor_offset_y", sensor_offset_y, -0.1, 0.1);
  requireInRange("cosserat.sensor_offset_z", sensor_offset_z, -0.1, 0.1);
  requireIntInRange("cosserat.nodes_per_segment", nodes_per_segment, 1, 10000);
  requireInRange("cosserat.tolerance", tolerance, 1e-15, 1e-3);
  requireIntInRange("cosserat.max_iterations", max_iterations, 1, 100000);
}

void CosseratRodParameters::visitFields(FieldVisitor& visitor) {
  visitor.field("youngs_modulus", &youngs_modulus);
  visitor.field("poisson_ratio", &poisson_ratio);
  visitor.field("backbone_radius", &backbone_radius);
  visitor.field("backbone_density", &backbone_density);
  visitor.field("added_linear_mass", &added_linear_mass);
  visitor.field("payload", &payload);
  visitor.field("tendon_stiffness", &tendon_stiffness);
  visitor.field("gravity_x", &gravity_x);
  visitor.field("gravity_y", &gravity_y);
  visitor.field("gravity_z", &gravity_z);
  visitor.field("sensor_offset_x", &sensor_offset_x);
  visitor.field("sensor_offset_y", &sensor_offset_y);
  visitor.field("sensor_offset_z", &sensor_offset_z);
  visitor.field("nodes_per_segment", &nodes_per_segment);
  visitor.field("tolerance", &tolerance);
  visitor.field("max_iterations", &max_iterations);
}

Eigen::Vector3d RodShape::tip(int segment) const {
  if (segment < 0 || segment >= num_segments) {
    throw std::invalid_argument("segment " + std::to_string(segment) +
                                " is out of range: expected [0, " +
                                std::to_string(num_segments - 1) + "]");
  }
  // The nodes are split evenly over the segments.
  const std::size_t steps = positions.size() - 1;
  return positions[steps * static_cast<std::size_t>(segment + 1) /
                   static_cast<std::size_t>(num_segments)];
}

CosseratRod::CosseratRod(const ManipulatorParameters& manipulator,
                         const CosseratRodParameters& parameters)
    : manipulator_(manipulator), parameters_(parameters) {
  manipulator_.validate();
  parameters_.validate();
  const double ei = parameters_.bendingStiffness();
  stiffness_ = Eigen::Vector3d(ei, ei, parameters_.torsionalStiffness());
  const int n = parameters_.nodes_per_segment;
  const double h = manipulator_.segment_length / n;
  for (int i = 0; i < manipulator_.num_segments; ++i) {
    for (int k = 0; k < n; ++k) steps_.push_back(Step{i, h});
  }
  node_mass_.assign(steps_.size() + 1, 0.0);
  for (std::size_t k = 0; k < steps_.size(); ++k) {
    const double m = parameters_.linearMass() * steps_[k].h;
    node_mass_[k] += 0.5 * m;
    node_mass_[k + 1] += 0.5 * m;
  }
  node_mass_.back() += parameters_.payload;
  // The straight rod: the first iterate.
  shape_.num_segments = manipulator_.num_segments;
  double s = 0.0;
  shape_.arc_length.push_back(0.0);
  shape_.positions.push_back(Eigen::Vector3d::Zero());
  shape_.rotations.push_back(Eigen::Matrix3d::Identity());
  for (const Step& step : steps_) {
    s += step.h;
    shape_.arc_length.push_back(s);
    shape_.positions.push_back(Eigen::Vector3d(0.0, 0.0, s));
    shape_.rotations.push_back(Eigen::Matrix3d::Identity());
    shape_.curvatures.push_back(Eigen::Vector3d::Zero());
  }
  node_curvatures_.assign(2 * steps_.size(), Eigen::Vector3d::Zero());
  for (int j = 0; j < 3; ++j) {
    const double sigma = 2.0 * kPi * j / 3.0;
    routing_[j] =
        manipulator_.tendon_radius * Eigen::Vector3d(std::cos(sigma), std::sin(sigma), 0.0);
    routing_hat_[j] = hat(routing_[j]);
    routing_hat_squared_[j] = routing_hat_[j] * routing_hat_[j];
  }
  tensions_ = Eigen::VectorXd::Zero(3 * manipulator_.num_segments);
  stretch_ = Eigen::VectorXd::Constant(3 * manipulator_.num_segments, -1e-3);  // all slack
  solved_state_ = Eigen::VectorXd::Zero(3 * manipulator_.num_segments);
}

bool CosseratRod::loaded() const {
  return !parameters_.gravity().isZero(0.0) &&
         (parameters_.linearMass() > 0.0 || parameters_.payload > 0.0);
}

Eigen::Vector3d CosseratRod::routing(int tendon) const {
  if (tendon < 0 || tendon > 2) {
    throw std::invalid_argument("tendon " + std::to_string(tendon) + " is out of range: [0, 2]");
  }
  return routing_[tendon];
}

Eigen::Vector3d CosseratRod::pulls(int segment, const Eigen::VectorXd& tensions) const {
  // The tendons at one angle share r and t: only their summed tension matters.
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  for (int i = segment; i < manipulator_.num_segments; ++i) a += tensions.segment<3>(3 * i);
  return a;
}

Eigen::Vector3d CosseratRod::internalMoment(const Eigen::Vector3d& u, int segment,
                                            const Eigen::VectorXd& tensions) const {
  const Eigen::Vector3d a = pulls(segment, tensions);
  Eigen::Vector3d m = stiffness_.cwiseProduct(u);
  for (int j = 0; j < 3; ++j) {
    if (a[j] == 0.0) continue;
    const Eigen::Vector3d w = Eigen::Vector3d::UnitZ() + u.cross(routing_[j]);
    m += a[j] * routing_[j].cross(w.normalized());
  }
  return m;
}

void CosseratRod::balance(const Eigen::Vector3d& body_moment, const Eigen::Vector3d& pulls,
                          Eigen::Vector3d* u) const {
  for (int iteration = 0; iteration < 30; ++iteration) {
    Eigen::Matrix3d jacobian = stiffness_.asDiagonal();
    Eigen::Vector3d f = stiffness_.cwiseProduct(*u) - body_moment;
    for (int j = 0; j < 3; ++j) {
      if (pulls[j] == 0.0) continue;
      const Eigen::Vector3d& r = routing_[j];
      const Eigen::Vector3d w = Eigen::Vector3d::UnitZ() + u->cross(r);
      // A tendon at the backbone's far side of a bend sharper than 1 / d has no path.
      if (!(w.z() > 1e-6)) {
        throw RodSolveError("Cosserat rod: a bend of curvature " + std::to_string(u->norm()) +
                            " 1/m folds the tendons at " + std::to_string(120 * j) +
                            " deg around the backbone (kappa d >= 1)");
      }
      const double norm = w.norm();
      const Eigen::Vector3d v = r.cross(w / norm);  // r x t
      f += pulls[j] * v;
      // d t / d u = (I - t t^T) / |w| d(u x r)/du, and d(u x r)/du = -hat(r); with
      // t^T hat(r) = -(r x t)^T: hat(r) (I - t t^T) hat(r) = hat(r)^2 + v v^T.
      jacobian -= pulls[j] / norm * (routing_hat_squared_[j] + v * v.transpose());
    }
    // The Jacobian is K plus a positive semi-definite part: the closed-form 3 x 3 inverse.
    const Eigen::Vector3d step = jacobian.inverse() * f;
    *u -= step;
    // Newton converges quadratically: after a step of 1e-9 the error is far below 1e-13.
    if (step.norm() <= 1e-9 * (1.0 + u->norm())) return;
  }
}

std::vector<Eigen::Vector3d> CosseratRod::externalMoments(const RodShape& shape) const {
  const Eigen::Vector3d g = parameters_.gravity();
  const std::size_t nodes = shape.positions.size();
  std::vector<Eigen::Vector3d> moments(nodes, Eigen::Vector3d::Zero());
  Eigen::Vector3d distal_weight = node_mass_.back() * g;  // of the nodes beyond the one below
  for (std::size_t k = nodes - 1; k-- > 0;) {
    const Eigen::Vector3d lever = shape.positions[k + 1] - shape.positions[k];
    moments[k] = moments[k + 1] + lever.cross(distal_weight);
    distal_weight += node_mass_[k] * g;
  }
  return moments;
}

void CosseratRod::integrate(const std::vector<Eigen::Vector3d>& moments,
                            const Eigen::VectorXd& tensions, RodShape* shape) {
  Eigen::Matrix3d rotation, integral;
  for (std::size_t k = 0; k < steps_.size(); ++k) {
    const Step& step = steps_[k];
    const Eigen::Matrix3d& r_k = shape->rotations[k];
    // Heun on SO(3): u at this node, then at the next with the rotation that u predicts.
    const Eigen::Vector3d a = pulls(step.segment, tensions);
    Eigen::Vector3d u_a = node_curvatures_[2 * k];
    // The end's warm start: this start plus the change over the step the last time.
    Eigen::Vector3d u_b = node_curvatures_[2 * k + 1] - u_a;
    balance(r_k.transpose() * moments[k], a, &u_a);
    exponentials(step.h * u_a, &rotation, &integral);
    const Eigen::Matrix3d predicted = r_k * rotation;
    u_b += u_a;
    balance(predicted.transpose() * moments[k + 1], a, &u_b);
    const Eigen::Vector3d u = 0.5 * (u_a + u_b);
    exponentials(step.h * u, &rotation, &integral);
    node_curvatures_[2 * k] = u_a;
    node_curvatures_[2 * k + 1] = u_b;
    shape->curvatures[k] = u;
    shape->positions[k + 1] = shape->positions[k] + step.h * r_k * integral.col(2);
    shape->rotations[k + 1] = r_k * rotation;
  }
}

const RodShape& CosseratRod::solve(const Eigen::VectorXd& tensions) {
  return solveWithin(tensions, parameters_.tolerance);
}

const RodShape& CosseratRod::solveWithin(const Eigen::VectorXd& tensions, double tolerance) {
  validation::requireSize("Cosserat rod tensions", tensions.size(), 3 * manipulator_.num_segments);
  for (Eigen::Index k = 0; k < tensions.size(); ++k) {
    validation::requireInRange("Cosserat rod tension[" + std::to_string(k) + "]", tensions[k],
                               0.0, std::numeric_limits<double>::max());
  }
  RodShape next = shape_;
  double relaxation = 1.0;
  double last_displacement = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Vector3d> moments = externalMoments(shape_);
  for (iterations_ = 1; iterations_ <= parameters_.max_iterations; ++iterations_) {
    integrate(moments, tensions, &next);
    double displacement = 0.0;
    for (std::size_t k = 0; k < next.positions.size(); ++k) {
      displacement = std::max(displacement, (next.positions[k] - shape_.positions[k]).norm());
    }
    shape_ = next;
    if (displacement < tolerance) break;
    // A growing change means the iteration overshoots (a heavy load): relax the moments.
    if (displacement > last_displacement) relaxation = std::max(relaxation / 2.0, 1.0 / 64.0);
    last_displacement = displacement;
    const std::vector<Eigen::Vector3d> updated = externalMoments(shape_);
    bool unchanged = true;  // no loads: the moments are zero whatever the shape
    for (std::size_t k = 0; k < moments.size(); ++k) {
      unchanged = unchanged && updated[k] == moments[k];
      moments[k] += relaxation * (updated[k] - moments[k]);
    }
    if (unchanged) break;
  }
  if (iterations_ > parameters_.max_iterations) {
    throw RodSolveError("Cosserat rod: no equilibrium within " +
                        std::to_string(parameters_.max_iterations) + " iterations");
  }
  // The residual of the moment balance with the loads of the final shape.
  const std::vector<Eigen::Vector3d> final_moments = externalMoments(shape_);
  residual_ = 0.0;
  for (std::size_t k = 0; k < steps_.size(); ++k) {
    const Eigen::Vector3d lhs =
        internalMoment(node_curvatures_[2 * k], steps_[k].segment, tensions);
    residual_ =
        std::max(residual_, (lhs - shape_.rotations[k].transpose() * final_moments[k]).norm());
  }
  return shape_;
}

Eigen::VectorXd CosseratRod::commandedLengths(const Eigen::VectorXd& deviations) const {
  const int n = manipulator_.num_segments;
  Eigen::VectorXd lengths(3 * n);
  Eigen::Vector3d proximal = Eigen::Vector3d::Zero();  // per angle, through the segments so far
  const Eigen::Vector3d nominal = Eigen::Vector3d::Constant(manipulator_.segment_length);
  for (int i = 0; i < n; ++i) {
    proximal += nominal + deviations.segment<3>(3 * i);
    lengths.segment<3>(3 * i) = proximal;
  }
  return lengths;
}

Eigen::VectorXd CosseratRod::sensorPositions() const {
  const int n = manipulator_.num_segments;
  const std::size_t per_segment = steps_.size() / static_cast<std::size_t>(n);
  Eigen::VectorXd sensors(3 * n);
  for (int i = 0; i < n; ++i) {
    const std::size_t end = per_segment * static_cast<std::size_t>(i + 1);
    sensors.segment<3>(3 * i) =
        shape_.positions[end] + shape_.rotations[end] * parameters_.sensorOffset();
  }
  return sensors;
}

Eigen::VectorXd CosseratRod::pathLengths() const { return pathLengths(shape_); }

Eigen::VectorXd CosseratRod::pathLengths(const RodShape& shape) const {
  const int n = manipulator_.num_segments;
  // Per segment and angle: the path of a tendon at that angle along the segment.
  Eigen::MatrixXd per_segment = Eigen::MatrixXd::Zero(n, 3);
  for (std::size_t k = 0; k < steps_.size(); ++k) {
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d w = Eigen::Vector3d::UnitZ() + shape.curvatures[k].cross(routing_[j]);
      per_segment(steps_[k].segment, j) += steps_[k].h * w.norm();
    }
  }
  Eigen::VectorXd lengths(3 * n);
  Eigen::RowVector3d proximal = Eigen::RowVector3d::Zero();
  for (int i = 0; i < n; ++i) {
    proximal += per_segment.row(i);
    lengths.segment<3>(3 * i) = proximal.transpose();
  }
  return lengths;
}

Eigen::VectorXd CosseratRod::tensionsOf(const Eigen::VectorXd& stretch,
                                        Eigen::VectorXd* slopes) const {
  Eigen::VectorXd t(stretch.size());
  slopes->resize(stretch.size());
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    t[k] = parameters_.tendon_stiffness * softplus(stretch[k], &(*slopes)[k]);
  }
  return t;
}

Eigen::VectorXd CosseratRod::lengthResidual(const Eigen::VectorXd& stretch,
                                            const Eigen::VectorXd& commanded,
                                            double shape_tolerance) {
  Eigen::VectorXd slopes;
  solveWithin(tensionsOf(stretch, &slopes), shape_tolerance);
  return stretch - (pathLengths() - commanded);
}

const RodShape& CosseratRod::solveForState(const Eigen::VectorXd& deviations) {
  const int size = 3 * manipulator_.num_segments;
  validation::requireSize("Cosserat rod state", deviations.size(), size);
  const double length = manipulator_.segment_length;
  for (Eigen::Index k = 0; k < deviations.size(); ++k) {
    validation::requireInRange("Cosserat rod state[" + std::to_string(k) + "]", deviations[k],
                               std::nextafter(-length, 0.0), std::nextafter(length, 0.0));
  }
  double largest_error = 0.0;
  if (walkTo(deviations, kExactLength, &largest_error)) return shape_;
  // Newton stalled short of the exact lengths (a tendon on the slack-taut switch): the nearest
  // shape within an actuator's resolution is taken, and counted.
  if (walkTo(deviations, kLengthResolution, &largest_error)) {
    ++approximate_solves_;
    return shape_;
  }
  throw RodSolveError(
      "Cosserat rod: no tendon tensions meet the commanded lengths (largest length error " +
      std::to_string(largest_error) + " m)");
}

bool CosseratRod::walkTo(const Eigen::VectorXd& deviations, double tolerance,
                         double* largest_error) {
  // A state far from the last solved one (the first of a trial, a jump) may be out of Newton's
  // reach from there: then the way is walked in 2, 4, ... steps, each from the one before.
  const Eigen::VectorXd from = solved_state_;
  for (int pieces = 1; pieces <= 64; pieces *= 2) {
    bool reached = true;
    for (int k = 1; k <= pieces && reached; ++k) {
      const Eigen::VectorXd waypoint = from + (deviations - from) * (double(k) / pieces);
      reached = solveNear(waypoint, tolerance, largest_error);
    }
    if (reached) return true;
  }
  return false;
}

Eigen::MatrixXd CosseratRod::lengthJacobian(const Eigen::VectorXd& stretch) {
  // The path's response to T comes from differences of 1e-4 N (a path moves by about 1e-7 m).
  // Under loads each probe is a fixed point of its own, from this shape, so that the Jacobian
  // includes how the weights' moments follow the shape (a few per cent under gravity): the
  // steps' predictor is then good to second order.
  constexpr double kProbe = 1e-4;  // [N]
  const int size = 3 * manipulator_.num_segments;
  Eigen::VectorXd slopes;
  const Eigen::VectorXd t = tensionsOf(stretch, &slopes);
  solveWithin(t, kProbeTolerance);  // the base of the differences, to their precision
  const RodShape base_shape = shape_;
  const std::vector<Eigen::Vector3d> warm_start = node_curvatures_;
  const Eigen::VectorXd base_paths = pathLengths();
  Eigen::MatrixXd jacobian = Eigen::MatrixXd::Identity(size, size);
  for (int c = 0; c < size; ++c) {
    Eigen::VectorXd probe = t;
    probe[c] += kProbe;
    shape_ = base_shape;
    node_curvatures_ = warm_start;
    solveWithin(probe, kProbeTolerance);
    const Eigen::VectorXd dpath = (pathLengths() - base_paths) / kProbe;
    jacobian.col(c) -= parameters_.tendon_stiffness * slopes[c] * dpath;
  }
  shape_ = base_shape;
  node_curvatures_ = warm_start;
  ++jacobian_evaluations_;
  return jacobian;
}

bool CosseratRod::solveNear(const Eigen::VectorXd& deviations, double tolerance,
                            double* largest_error) {
  const RodShape saved_shape = shape_;  // restored if this state is out of reach
  const std::vector<Eigen::Vector3d> saved_curvatures = node_curvatures_;
  const Eigen::VectorXd commanded = commandedLengths(deviations);
  // The unknowns are the tendons' stretches e, T = k softplus(e) >= 0 whatever e is: a
  // quasi-Newton solve of G(e) = e - (path(T(e)) - commanded) = 0 needs no bounds. Its Jacobian
  // is carried from step to step (Broyden updates) and made anew by finite differences only
  // where the iteration slows, so that a plant step costs a few rod solves, not 3N + 1 per
  // iteration.
  // The rod's shape is solved only as far as the length error at hand needs: a shape off by
  // x moves a path by less than x, so a hundredth of the error is enough.
  const auto shape_tolerance = [&](double length_error) {
    if (!loaded()) return parameters_.tolerance;  // one integration is the exact solve
    return std::max(parameters_.tolerance, std::min(1e-2 * length_error, 1e-6));
  };
  Eigen::MatrixXd jacobian = length_jacobian_;
  Eigen::VectorXd e = stretch_;
  Eigen::VectorXd g;
  bool shape_is_e = true;  // shape_ is that of T(e)
  double solved_within = parameters_.tolerance;  // how far shape_ is solved [m]
  if (jacobian.size() != 0) {
    // Predictor: G moves by the change of the commanded lengths; the last Jacobian cancels it.
    const Eigen::VectorXd change = commanded - solved_commanded_;
    const Eigen::VectorXd predicted = e - jacobian.partialPivLu().solve(change);
    solved_within = shape_tolerance(change.cwiseAbs().maxCoeff());
    try {
      g = lengthResidual(predicted, commanded, solved_within);
      // The predictor's own secant pair (G at the last stretches was its residual plus the
      // change): the Jacobian learns along the arm's motion, not only along the corrections.
      broydenUpdate(predicted - e, g - solved_residual_ - change, &jacobian);
      e = predicted;
    } catch (const std::runtime_error&) {
      g.resize(0);  // tensions that fold a tendon: start from the last stretches instead
    }
  }
  if (g.size() == 0) {
    solved_within = parameters_.tolerance;
    g = lengthResidual(e, commanded, solved_within);
  }
  bool fresh = false;  // the Jacobian is a finite-difference one at e, not an update
  bool refresh = jacobian.size() == 0;
  for (int iteration = 0; iteration < 50 && g.cwiseAbs().maxCoeff() >= tolerance;
       ++iteration) {
    if (refresh) {
      jacobian = lengthJacobian(e);  // leaves shape_ that of T(e), fully solved
      fresh = true;
      refresh = false;
      shape_is_e = true;
      solved_within = kProbeTolerance;
    }
    const Eigen::VectorXd step = jacobian.partialPivLu().solve(-g);
    const double within = shape_tolerance(g.cwiseAbs().maxCoeff());
    double alpha = 1.0;
    Eigen::VectorXd candidate, candidate_g;  // the last step that could be evaluated
    for (int line = 0; line < 40; ++line, alpha *= 0.5) {
      const Eigen::VectorXd trial = e + alpha * step;
      Eigen::VectorXd trial_g;
      try {
        trial_g = lengthResidual(trial, commanded, within);
      } catch (const std::runtime_error&) {
        shape_is_e = false;  // a solve broken off: shape_ is no longer any evaluated step's
        continue;  // tensions that fold a tendon (or have no equilibrium): a shorter step
      }
      candidate = trial;
      candidate_g = trial_g;
      shape_is_e = true;
      solved_within = within;
      if (candidate_g.norm() < g.norm()) break;
    }
    if (candidate_g.size() == 0) {
      if (fresh) break;  // no step could be evaluated even with a fresh Jacobian
      refresh = true;
      continue;
    }
    broydenUpdate(candidate - e, candidate_g - g, &jacobian);
    // Less than halving G: the Jacobian is off (a tendon switched between slack and taut).
    refresh = candidate_g.norm() > 0.5 * g.norm();
    fresh = false;
    e = candidate;
    g = candidate_g;
  }
  *largest_error = g.cwiseAbs().maxCoeff();
  if (!(*largest_error < tolerance)) {
    shape_ = saved_shape;
    node_curvatures_ = saved_curvatures;
    length_jacobian_.resize(0, 0);  // the next attempt starts from finite differences
    return false;
  }
  Eigen::VectorXd slopes;
  tensions_ = tensionsOf(e, &slopes);
  // The shape the caller gets is solved to the full tolerance (a step or two from here).
  if (!shape_is_e || solved_within > parameters_.tolerance) solve(tensions_);
  stretch_ = e;
  solved_state_ = deviations;
  solved_commanded_ = commanded;
  solved_residual_ = g;
  length_jacobian_ = jacobian;
  length_error_ = *largest_error;
  return true;
}

}  // namespace continuum_navigation
