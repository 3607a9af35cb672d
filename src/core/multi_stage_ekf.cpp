#include "continuum_navigation/multi_stage_ekf.hpp"

#include "continuum_navigation/chi_square.hpp"
#include "continuum_navigation/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace continuum_navigation {

namespace {
const EstimatorParameters& validated(const EstimatorParameters& parameters, double L) {
  parameters.validate(L);
  return parameters;
}
}  // namespace

MultiStageEkf::MultiStageEkf(const Kinematics& kinematics, const EstimatorParameters& parameters)
    : kinematics_(&kinematics),
      parameters_(validated(parameters, kinematics.parameters().segment_length)),
      num_segments_(kinematics.numSegments()),
      ekf_(kinematics, parameters.process_noise, parameters.measurement_noise,
           parameters.state_bound_fraction * kinematics.parameters().segment_length),
      full_chain_(kinematics),
      innovation_test_(parameters_.activation_window, parameters_.activation_confidence) {
  configureEkf();
  reset();
}

void MultiStageEkf::configureEkf() {
  ekf_.setNoise(parameters_.process_noise, parameters_.measurement_noise);
  ekf_.setActuationNoise(parameters_.actuation_noise);
  if (ekf_.numModes() != parameters_.process_noise_modes) {
    std::vector<double> scales(static_cast<std::size_t>(parameters_.process_noise_modes));
    for (std::size_t j = 0; j < scales.size(); ++j) {
      scales[j] = std::pow(parameters_.process_noise_mode_ratio, static_cast<double>(j));
    }
    ekf_.setProcessNoiseModes(scales, parameters_.process_noise_mode_switch,
                              parameters_.process_noise_mode_nominal_switch);
  }
  ekf_.setUpdateIterations(parameters_.update_iterations, parameters_.iteration_tolerance);
  ekf_.setSensorOffset(parameters_.sensorOffset());
  // A newly activated segment is not gated during its first activation_window samples.
  const double gate = parameters_.outlier_gate_confidence > 0.0
                          ? chiSquareQuantile(3.0, parameters_.outlier_gate_confidence)
                          : 0.0;
  ekf_.setOutlierGate(gate, parameters_.outlier_reacquire_readings,
                      parameters_.initial_covariance, parameters_.activation_window);
}

void MultiStageEkf::retune(const EstimatorParameters& parameters) {
  parameters.validate(kinematics_->parameters().segment_length);
  requireStartupFieldsUnchanged(parameters_, parameters);
  parameters_ = parameters;
  configureEkf();
  innovation_test_.setConfidence(parameters_.activation_confidence);
}

void MultiStageEkf::reset() {
  reset(Eigen::VectorXd::Constant(3 * num_segments_, parameters_.init_state));
}

void MultiStageEkf::reset(const Eigen::VectorXd& init_state) {
  validation::requireSize("estimator initial state", init_state.size(), 3 * num_segments_);
  const double bound = parameters_.state_bound_fraction * kinematics_->parameters().segment_length;
  for (Eigen::Index i = 0; i < init_state.size(); ++i) {
    validation::requireInRange("estimator initial state[" + std::to_string(i) + "]", init_state[i],
                               -bound, bound);
  }
  const int n0 = parameters_.activation == ActivationCriterion::kAllSegments ? num_segments_ : 1;
  placeholders_ = init_state;
  ekf_.reset(placeholders_.head(3 * n0),
             parameters_.initial_covariance * Eigen::MatrixXd::Identity(3 * n0, 3 * n0));
  activation_step_.assign(num_segments_, -1);
  for (int i = 0; i < n0; ++i) activation_step_[i] = 0;
  innovation_windows_.clear();
  window_next_.assign(num_segments_, 0);
  innovation_test_.reset(num_segments_);
  tip_traces_.clear();
  rejected_ = 0;
  missing_ = 0;
  steps_ = 0;
  last_residual_norm_.setZero(num_segments_);
  used_.assign(num_segments_, false);
  refreshOutputs(Eigen::VectorXd::Zero(3 * num_segments_), used_);
}

void MultiStageEkf::step(const Eigen::VectorXd& u, const TrackerFrame& frame) {
  step(u, frame.positions, frame.valid);
}

void MultiStageEkf::step(const Eigen::VectorXd& u, const TrackerFrame& frame, double interval) {
  if (!std::isfinite(interval) || interval <= 0.0) {
    throw std::invalid_argument("estimator interval " + std::to_string(interval) +
                                " s is out of range: expected a finite value > 0");
  }
  stepOver(u, frame.positions, frame.valid, interval);
}

void MultiStageEkf::step(const Eigen::VectorXd& u, const Eigen::VectorXd& y,
                         const std::vector<bool>& valid) {
  stepOver(u, y, valid, parameters_.dt);
}

void MultiStageEkf::stepOver(const Eigen::VectorXd& u, const Eigen::VectorXd& y,
                             const std::vector<bool>& valid, double interval) {
  const int big_n = num_segments_;
  validation::requireSize("estimator input u", u.size(), 3 * big_n);
  validation::requireFinite("estimator input u", u);
  validation::requireSize("estimator measurement y", y.size(), 3 * big_n);
  if (static_cast<int>(valid.size()) != big_n) {
    throw std::invalid_argument("estimator measurement has " + std::to_string(valid.size()) +
                                " validity flags, expected " + std::to_string(big_n));
  }
  for (int i = 0; i < big_n; ++i) {
    const bool finite = y.segment<3>(3 * i).allFinite();
    used_[i] = valid[i] && finite;
    if (!valid[i]) {
      ++missing_;
    } else if (!finite) {
      ++rejected_;
    }
  }

  // Inactive placeholders follow the input (Eq. 6) so that InitState() of a segment activated
  // while the arm moves starts from init_state plus the commanded displacement.
  const double bound = parameters_.state_bound_fraction * kinematics_->parameters().segment_length;
  placeholders_ = (placeholders_ + interval * u).cwiseMax(-bound).cwiseMin(bound);

  const int n = activeSegments();
  ekf_.predict(u.head(3 * n), interval, interval / parameters_.dt);
  std::vector<bool> used_active(used_.begin(), used_.begin() + n);
  ekf_.update(y.head(3 * n), used_active);
  // A reading the outlier gate dropped counts as not used: not in the activation test, not in
  // epsilon (Eq. 15).
  for (int i = 0; i < n; ++i) {
    if (ekf_.gatedInLastUpdate(i)) used_active[i] = used_[i] = false;
  }
  ++steps_;
  if (n < big_n && activationTestPasses(y, used_active)) activateNextSegment();
  refreshOutputs(y, used_);
}

bool MultiStageEkf::activationTestPasses(const Eigen::VectorXd& y, const std::vector<bool>& used) {
  const int n = activeSegments();
  const int last = n - 1;
  switch (parameters_.activation) {
    case ActivationCriterion::kAllSegments:
      return false;
    case ActivationCriterion::kSingleSample: {
      // Algorithm 1, lines 12-16: e = y_hat_{k|k} - y_k of the last active tip.
      if (!used[last]) return false;
      const Eigen::Vector3d e = ekf_.chain().position(tipOf(last)) - y.segment<3>(3 * last);
      return e.norm() < parameters_.activation_threshold;
    }
    case ActivationCriterion::kFilteredResidual:
      return filteredResidualPasses(used);
    case ActivationCriterion::kNormalisedInnovation:
      return normalisedInnovationPasses(used);
  }
  return false;
}

bool MultiStageEkf::filteredResidualPasses(const std::vector<bool>& used) {
  // Moving average of the prior innovation of every active tip over its last activation_window
  // readings: the sensor noise averages down by sqrt(window), the estimation error does not.
  const int n = activeSegments();
  const int window = parameters_.activation_window;
  innovation_windows_.resize(n);
  bool all_small = true;
  for (int i = 0; i < n; ++i) {
    std::vector<Eigen::Vector3d>& w = innovation_windows_[i];
    if (used[i]) {
      const Eigen::Vector3d nu = ekf_.priorInnovation().segment<3>(3 * i);
      if (static_cast<int>(w.size()) < window) {
        w.push_back(nu);
      } else {
        w[static_cast<std::size_t>(window_next_[i])] = nu;
      }
      window_next_[i] = (window_next_[i] + 1) % window;
    }
    if (static_cast<int>(w.size()) < window) {
      all_small = false;
      continue;
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& v : w) mean += v;
    mean /= window;
    all_small = all_small && mean.norm() < parameters_.activation_threshold;
  }
  if (!all_small) return false;
  const double tip_stddev = std::sqrt(ekf_.tipCovariance(n - 1).trace() / 3.0);
  return tip_stddev < parameters_.activation_tip_stddev;
}

bool MultiStageEkf::normalisedInnovationPasses(const std::vector<bool>& used) {
  const int n = activeSegments();
  bool consistent = true;
  for (int i = 0; i < n; ++i) {
    if (used[i]) {
      innovation_test_.add(i, ekf_.priorInnovation().segment<3>(3 * i),
                           ekf_.priorInnovationCovariance(i));
    }
    consistent = consistent && innovation_test_.passes(i);
  }
  // The newest tip's posterior: known better than a single reading says (relative to R), or
  // settled (its trace changed by less than activation_covariance_settled over the last window:
  // where Q keeps it above the ratio, waiting longer does not lower it).
  const double trace = ekf_.tipCovariance(n - 1).trace();
  tip_traces_.push_back(trace);
  if (static_cast<int>(tip_traces_.size()) > parameters_.activation_window) {
    tip_traces_.pop_front();
  }
  if (!consistent) return false;
  if (trace / (3.0 * parameters_.measurement_noise) < parameters_.activation_covariance_ratio) {
    return true;
  }
  if (static_cast<int>(tip_traces_.size()) < parameters_.activation_window) return false;
  const auto [lo, hi] = std::minmax_element(tip_traces_.begin(), tip_traces_.end());
  return *hi - *lo < parameters_.activation_covariance_settled * *hi;
}

void MultiStageEkf::activateNextSegment() {
  const int n = activeSegments();
  // Algorithm 1, lines 3-5: InitState(), Add(q_n), Initialize(n) keeping the converged block.
  ekf_.addSegment(placeholders_.segment<3>(3 * n),
                  parameters_.initial_covariance * Eigen::Matrix3d::Identity());
  activation_step_[n] = static_cast<long>(steps_);
  tip_traces_.clear();  // the newest tip is another one now
}

const ChainState& MultiStageEkf::allSegments() const {
  // With all segments active the EKF's posterior chain is the full chain.
  return fullyActive() ? ekf_.chain() : full_chain_;
}

Eigen::VectorXd MultiStageEkf::fullState() const {
  Eigen::VectorXd x = placeholders_;
  x.head(ekf_.state().size()) = ekf_.state();
  return x;
}

void MultiStageEkf::refreshOutputs(const Eigen::VectorXd& y, const std::vector<bool>& used) {
  if (!fullyActive()) full_chain_.update(fullState());
  const ChainState& chain = allSegments();
  tip_positions_ = chain.tipPositions();
  estimation_error_ = 0.0;
  const Eigen::Vector3d offset = parameters_.sensorOffset();
  for (int i = 0; i < num_segments_; ++i) {
    if (used[i]) {
      // The residual is the sensor's: where the estimate puts it against where it was read.
      last_residual_norm_[i] = (chain.attachedPosition(i, offset) - y.segment<3>(3 * i)).norm();
    }
    estimation_error_ += last_residual_norm_[i];
  }
  // A finite reading can lie too far to square (beyond ~1e154 m), or the sum can overflow. Any
  // epsilon above Omega closes the gate of Eq. 15: the largest finite value says as much.
  estimation_error_ = std::min(estimation_error_, std::numeric_limits<double>::max());
}

Eigen::Matrix3d MultiStageEkf::tipCovariance(int i) const {
  if (i < 0 || i >= num_segments_) {
    throw std::invalid_argument("tip index " + std::to_string(i) +
                                " is out of range: expected [0, " +
                                std::to_string(num_segments_ - 1) + "]");
  }
  return positionCovariance(tipOf(i));
}

Eigen::Matrix3d MultiStageEkf::positionCovariance(const BackbonePoint& point) const {
  const Eigen::Matrix3Xd j = allSegments().jacobian(point);
  const Eigen::Index n3 = ekf_.state().size();
  // Coefficient-wise products: with 3 rows a general matrix product's blocking costs more than
  // its arithmetic (the pose estimator does this for every backbone sample at each frame).
  const Eigen::Matrix3Xd jp = j.leftCols(n3).lazyProduct(ekf_.covariance());
  Eigen::Matrix3d cov = jp.lazyProduct(j.leftCols(n3).transpose());
  if (j.cols() > n3) {
    const auto rest = j.rightCols(j.cols() - n3);
    cov += parameters_.initial_covariance * rest * rest.transpose();
  }
  return cov;
}

}  // namespace continuum_navigation
