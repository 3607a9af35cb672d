// Prints the backbone of a continuum manipulator for given tendon deviations.
//   print_backbone [l_11 l_12 l_13 ... l_N3]   (deviations in metres; N = count / 3)
#include "continuum_navigation/kinematics.hpp"

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <vector>

int main(int argc, char** argv) {
  using namespace continuum_navigation;
  try {
    std::vector<double> values;
    for (int i = 1; i < argc; ++i) {
      char* end = nullptr;
      values.push_back(std::strtod(argv[i], &end));
      if (end == argv[i] || *end != '\0') {
        std::fprintf(stderr, "print_backbone: '%s' is not a number\n", argv[i]);
        return 2;
      }
    }
    if (values.empty()) values = {-0.008, 0.004, 0.004, 0.0, 0.006, -0.006, 0.005, 0.005, -0.01};
    if (values.size() % 3 != 0) {
      std::fprintf(stderr, "print_backbone: need 3 deviations per segment, got %zu\n",
                   values.size());
      return 2;
    }
    ManipulatorParameters params;
    params.num_segments = static_cast<int>(values.size() / 3);
    const Kinematics kinematics(params);
    const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(values.data(), values.size());
    const ChainState state = kinematics.evaluate(q);
    std::printf("# %d segments, L = %.4f m, d = %.4f m\n", params.num_segments,
                params.segment_length, params.tendon_radius);
    for (int i = 0; i < params.num_segments; ++i) {
      const SegmentConfiguration c = state.configuration(i);
      std::printf("# segment %d: kappa = %8.4f 1/m  phi = %7.4f rad  s = %.5f m\n", i + 1, c.kappa,
                  c.phi, c.length);
    }
    std::printf("# segment fraction      x [m]      y [m]      z [m]\n");
    for (const BackbonePoint& p : kinematics.backboneSamples()) {
      const Eigen::Vector3d x = state.position(p);
      std::printf("  %7d %8.3f %10.5f %10.5f %10.5f\n", p.segment + 1, p.fraction, x.x(), x.y(),
                  x.z());
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "print_backbone: %s\n", e.what());
    return 1;
  }
}
