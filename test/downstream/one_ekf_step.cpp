// One multi-stage EKF step on a three-segment arm, built against the installed core library
// alone. Prints the tip error before and after and exits 0 only if the step brought the first
// tip estimate closer to its measurement.
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"

#include <Eigen/Core>

#include <cstdio>
#include <vector>

int main() {
  using namespace continuum_navigation;
  const ManipulatorParameters manipulator;  // Table I
  const Kinematics kinematics(manipulator);
  MultiStageEkf estimator(kinematics, EstimatorParameters{});

  const int n = 3 * manipulator.num_segments;
  Eigen::VectorXd true_state = Eigen::VectorXd::Zero(n);
  true_state.head<3>() << 0.01, -0.005, -0.005;  // first segment bent [m]
  const Eigen::VectorXd measured = kinematics.evaluate(true_state).tipPositions();

  const double before = (estimator.tipPositions().head<3>() - measured.head<3>()).norm();
  estimator.step(Eigen::VectorXd::Zero(n), measured,
                 std::vector<bool>(manipulator.num_segments, true));
  const double after = (estimator.tipPositions().head<3>() - measured.head<3>()).norm();

  std::printf("tip 1 error before %.3f mm, after one step %.3f mm\n", before * 1e3, after * 1e3);
  return after < before ? 0 : 1;
}
