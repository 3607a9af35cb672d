#include "continuum_navigation/manipulator_parameters.hpp"

#include "continuum_navigation/validation.hpp"

namespace continuum_navigation {

void ManipulatorParameters::visitFields(FieldVisitor& visitor) {
  visitor.field("num_segments", &num_segments);
  visitor.field("segment_length", &segment_length);
  visitor.field("tendon_radius", &tendon_radius);
  visitor.field("samples_per_segment", &samples_per_segment);
  visitor.field("psps_per_segment", &psps_per_segment);
}

void ManipulatorParameters::validate() const {
  using namespace validation;
  requireIntInRange("manipulator.num_segments", num_segments, 1, 32);
  requirePositive("manipulator.segment_length", segment_length);
  requirePositive("manipulator.tendon_radius", tendon_radius);
  requireIntInRange("manipulator.samples_per_segment", samples_per_segment, 1, 1000);
  requireIntInRange("manipulator.psps_per_segment", psps_per_segment, 1, 1000);
}

}  // namespace continuum_navigation
