#include "continuum_navigation/manipulator_parameters.hpp"

#include "continuum_navigation/validation.hpp"

#include <cmath>

namespace continuum_navigation {

void ManipulatorParameters::visitFields(FieldVisitor& visitor) {
  visitor.field("num_segments", &num_segments);
  visitor.field("segment_length", &segment_length);
  visitor.field("tendon_radius", &tendon_radius);
  visitor.field("samples_per_segment", &samples_per_segment);
  visitor.field("psps_per_segment", &psps_per_segment);
  visitor.field("dt", &dt);
  visitor.field("tendon_min", &tendon_min);
  visitor.field("tendon_max", &tendon_max);
  visitor.field("tendon_velocity_max", &tendon_velocity_max);
  visitor.field("body_radius", &body_radius);
}

void ManipulatorParameters::validate() const {
  using namespace validation;
  requireIntInRange("manipulator.num_segments", num_segments, 1, 32);
  requirePositive("manipulator.segment_length", segment_length);
  requirePositive("manipulator.tendon_radius", tendon_radius);
  requireIntInRange("manipulator.samples_per_segment", samples_per_segment, 1, 1000);
  requireIntInRange("manipulator.psps_per_segment", psps_per_segment, 1, 1000);
  requireInRange("manipulator.dt", dt, 1e-6, 1.0);
  // A tendon of positive length at either limit, so that the kinematics stays defined.
  requireInRange("manipulator.tendon_min", tendon_min, -segment_length * (1.0 - 1e-9), 0.0);
  requireInRange("manipulator.tendon_max", tendon_max, std::nextafter(tendon_min, 1.0),
                 segment_length);
  requireInRange("manipulator.tendon_velocity_max", tendon_velocity_max, 1e-9, 10.0);
  requireInRange("manipulator.body_radius", body_radius, 1e-6, 1.0);
}

}  // namespace continuum_navigation
