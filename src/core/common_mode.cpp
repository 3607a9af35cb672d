#include "continuum_navigation/common_mode.hpp"

namespace continuum_navigation {
namespace common_mode {

void remove(Eigen::Ref<Eigen::MatrixXd> columns) {
  for (Eigen::Index s = 0; s + 3 <= columns.cols(); s += 3) {
    const Eigen::VectorXd mean = columns.middleCols<3>(s).rowwise().mean();
    columns.middleCols<3>(s).colwise() -= mean;
  }
}

void remove(Eigen::VectorXd* command) {
  for (Eigen::Index s = 0; s + 3 <= command->size(); s += 3) {
    command->segment<3>(s).array() -= command->segment<3>(s).mean();
  }
}

Eigen::VectorXd holdVelocity(const Eigen::VectorXd& deviations, double pretension, double gain) {
  Eigen::VectorXd u(deviations.size());
  for (Eigen::Index s = 0; s + 3 <= deviations.size(); s += 3) {
    u.segment<3>(s).setConstant(gain * (pretension - deviations.segment<3>(s).mean()));
  }
  return u;
}

}  // namespace common_mode
}  // namespace continuum_navigation
