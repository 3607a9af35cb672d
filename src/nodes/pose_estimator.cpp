// Multi-stage EKF pose estimator (Algorithm 1) on the EM tracker frames.
// Topics, frames and parameters: docs/ros.md.
#include "continuum_navigation/ros/pose_estimator.hpp"
#include "continuum_navigation/ros/node_main.hpp"

int main(int argc, char** argv) {
  using namespace continuum_navigation::ros_glue;
  return runNode<PoseEstimator>(argc, argv, "pose_estimator");
}
