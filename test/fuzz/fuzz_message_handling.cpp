/**
 * @file fuzz_message_handling.cpp
 * @brief libFuzzer target over the message handling of the pose estimator and the avoidance
 *        controller: bytes -> messages (ros::serialization) -> fromMsg() -> MultiStageEkf::step()
 *        and AvoidanceController::step(), on pipelines that persist across inputs.
 *
 * An input is a sequence of records (records.hpp). Each record goes to two pipelines, N = 3 and
 * N = 1, with default parameters; each runs the estimator and the controller in a closed loop as
 * the nodes do: an accepted tracker frame is an estimator step, whose estimate (the message the
 * estimator node publishes) is a controller step, whose command is the estimator's next input.
 *
 * Checked on every step (a failure aborts, so that libFuzzer keeps the input):
 * - the estimate, its covariances and epsilon are finite, the estimate within its state bound,
 *   and the controller's fromMsg() accepts the estimate message;
 * - the command has 3 N finite entries within the velocity limit, keeps every tendon that is
 *   within its length limits within them after one period, and its message is accepted;
 * - the core throws nothing but std::invalid_argument, the nodes' bad-input case.
 *
 * Not modelled, since they only drop an input or zero a command: the nodes' time gates (stale
 * frames, command and estimate timeouts, the hold on a rejected obstacle array). Every accepted
 * message is passed on, and the estimator always uses the latest command.
 */
#include "records.hpp"
#include "seed_corpus.hpp"

#include "continuum_navigation/avoidance_controller.hpp"
#include "continuum_navigation/multi_stage_ekf.hpp"
#include "continuum_navigation/ros/conversions.hpp"

#include <continuum_navigation/TargetState.h>
#include <geometry_msgs/PointStamped.h>

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

namespace cn = continuum_navigation;
using cn::fuzz::RecordType;

namespace {

// ---------------------------------------------------------------------------------------------
// Deserialisation that cannot be made to allocate more than the input backs.

/// Thrown by BoundedAllocator: a length prefix larger than the input that should hold it.
struct LengthBeyondInput : std::exception {
  const char* what() const noexcept override { return "array length beyond the input"; }
};

/// Most elements one container may hold in the deserialisation under way. Every element takes
/// at least one byte of the input, so a longer array cannot be backed by it.
std::size_t g_element_limit = 0;

/**
 * @brief An allocator that refuses more than g_element_limit elements. ros::serialization
 *        resizes a vector to its length prefix before it reads the elements, so an input with a
 *        length of 4e9 would otherwise make it allocate gigabytes (as it does in roscpp).
 */
template <typename T>
struct BoundedAllocator {
  using value_type = T;
  template <typename U>
  struct rebind {
    using other = BoundedAllocator<U>;
  };
  BoundedAllocator() = default;
  template <typename U>
  BoundedAllocator(const BoundedAllocator<U>&) {}  // NOLINT: allocators convert implicitly
  T* allocate(std::size_t n) {
    if (n > g_element_limit) throw LengthBeyondInput();
    return std::allocator<T>().allocate(n);
  }
  void deallocate(T* p, std::size_t n) { std::allocator<T>().deallocate(p, n); }
  template <typename U>
  bool operator==(const BoundedAllocator<U>&) const {
    return true;
  }
  template <typename U>
  bool operator!=(const BoundedAllocator<U>&) const {
    return false;
  }
};

/**
 * @brief Reads one message from the stream: first into a copy with BoundedAllocator (which
 *        throws on a length the input cannot back), then, known to be safe, into the message.
 * @return false if the bytes are not a message of this type (the rest of the input is dropped).
 */
template <template <typename> class MessageT>
bool read(ros::serialization::IStream* stream, MessageT<std::allocator<void>>* message) {
  g_element_limit = stream->getLength();
  try {
    ros::serialization::IStream probe(stream->getData(), stream->getLength());
    MessageT<BoundedAllocator<void>> bounded;
    ros::serialization::deserialize(probe, bounded);
    ros::serialization::deserialize(*stream, *message);
  } catch (const ros::serialization::StreamOverrunException&) {
    return false;
  } catch (const LengthBeyondInput&) {
    return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// The records since the last reset, written to a file as they are read: whatever ends the process
// (fail(), an abort inside FCL, an ASan report), running the fuzzer on that file replays the
// failure from a fresh process. A run that ends normally removes it.

struct History {
  std::string path;                  // <-artifact_prefix>sequence-<pid>
  int fd = -1;                       // -1: not kept (the file could not be written)
  std::vector<std::uint8_t> record;  // the record being written
  std::uint64_t inputs = 0;          // inputs run in this process
};
History g_history;

/// Every N-th input the pipelines restart, alternately warm and cold: a failure then never
/// needs more history than this, and both starts are fuzzed.
constexpr std::uint64_t kResetPeriod = 1000;

void writeHistory(const std::vector<std::uint8_t>& bytes) {
  if (g_history.fd < 0) return;
  if (write(g_history.fd, bytes.data(), bytes.size()) != static_cast<ssize_t>(bytes.size())) {
    std::fprintf(stderr, "fuzz_message_handling: cannot write %s\n", g_history.path.c_str());
    close(g_history.fd);
    g_history.fd = -1;
  }
}

void openHistory(const std::string& artifact_prefix) {
  g_history.path = artifact_prefix + "sequence-" + std::to_string(getpid());
  g_history.fd = open(g_history.path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND, 0644);
  std::fprintf(stderr, "fuzz_message_handling: records since the last reset go to %s\n",
               g_history.fd < 0 ? "(nowhere: cannot open it)" : g_history.path.c_str());
}

void removeHistory() {
  if (g_history.fd < 0) return;
  close(g_history.fd);
  unlink(g_history.path.c_str());
}

void startHistory(RecordType reset) {
  if (g_history.fd >= 0 && ftruncate(g_history.fd, 0) != 0) g_history.fd = -1;
  g_history.record.clear();
  cn::fuzz::appendRecord(reset, &g_history.record);
  writeHistory(g_history.record);
}

template <typename Message>
void recordMessage(RecordType type, const Message& message) {
  g_history.record.clear();
  cn::fuzz::appendRecord(type, message, &g_history.record);
  writeHistory(g_history.record);
}

[[noreturn]] void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz_message_handling: %s\n", what.c_str());
  std::fprintf(stderr,
               "fuzz_message_handling: every record since the last reset (a fresh process "
               "replays the failure from it): %s\n",
               g_history.fd < 0 ? "(not kept)" : g_history.path.c_str());
  std::abort();
}

// ---------------------------------------------------------------------------------------------
// What the harness saw, printed at exit: shows that the inputs reach the core.

struct Stats {
  std::array<std::uint64_t, cn::fuzz::kRecordTypes> accepted{};
  std::array<std::uint64_t, cn::fuzz::kRecordTypes> rejected{};
  std::uint64_t estimator_steps = 0;
  std::uint64_t estimator_throws = 0;
  std::uint64_t fully_active_steps = 0;  // estimator steps ending with all N segments active
  std::uint64_t controller_steps = 0;
  std::uint64_t controller_throws = 0;
  std::uint64_t gated_commands = 0;  // controller steps with the gate open (w > 0)
};

// ---------------------------------------------------------------------------------------------
// One estimator and one controller, handling messages as the nodes do.

class Pipeline {
 public:
  explicit Pipeline(int num_segments) {
    manipulator_.num_segments = num_segments;
    kinematics_ = std::make_unique<cn::Kinematics>(manipulator_);
    straight_tips_ = kinematics_->evaluate(Eigen::VectorXd::Zero(3 * num_segments)).tipPositions();
    warm_estimator_ = std::make_unique<cn::MultiStageEkf>(*kinematics_, estimator_parameters_);
    // Exact tip positions of the straight pose until every segment is active.
    const std::vector<bool> all_valid(num_segments, true);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3 * num_segments);
    for (int k = 0; k < 1000 && !warm_estimator_->fullyActive(); ++k) {
      warm_estimator_->step(zero, straight_tips_, all_valid);
    }
    if (!warm_estimator_->fullyActive()) fail("the warm start left segments inactive");
    reset(RecordType::kResetCold);
  }

  int N() const { return manipulator_.num_segments; }
  [[noreturn]] void fail(const std::string& what) const {
    ::fail("N = " + std::to_string(N()) + ": " + what);
  }
  const Stats& stats() const { return stats_; }

  void reset(RecordType reset) {
    estimator_ = reset == RecordType::kResetWarm
                     ? std::make_unique<cn::MultiStageEkf>(*warm_estimator_)
                     : std::make_unique<cn::MultiStageEkf>(*kinematics_, estimator_parameters_);
    controller_ = std::make_unique<cn::AvoidanceController>(*kinematics_, avoidance_parameters_);
    command_ = Eigen::VectorXd::Zero(kinematics_->stateSize());
    obstacles_.clear();
    have_target_ = reset == RecordType::kResetWarm;
    // Within reach, off the straight pose: the controller has something to do.
    target_position_ = straight_tips_.tail<3>() + Eigen::Vector3d(0.02, -0.01, -0.01);
    target_velocity_.setZero();
    target_time_ = 0.0;
  }

  /// PoseEstimator::onTipPositions and process(): one estimator step, then the estimate on.
  void tipPositions(const cn::TipPositions& msg) {
    cn::TrackerFrame frame;
    std::string reason;
    if (!cn::ros_glue::fromMsg(msg, N(), &frame, &reason)) {
      reject(RecordType::kTipPositions);
      return;
    }
    accept(RecordType::kTipPositions);
    try {
      estimator_->step(command_, frame);
    } catch (const std::invalid_argument&) {
      ++stats_.estimator_throws;
      return;
    }
    ++stats_.estimator_steps;
    if (estimator_->fullyActive()) ++stats_.fully_active_steps;
    checkEstimator();
    estimate(publishedEstimate(msg.header.stamp), true);
  }

  /// PoseEstimator::onCommand.
  void command(const cn::TendonVelocity& msg) {
    Eigen::VectorXd u;
    std::string reason;
    if (!cn::ros_glue::fromMsg(msg, N(), &u, &reason)) {
      reject(RecordType::kTendonVelocity);
      return;
    }
    accept(RecordType::kTendonVelocity);
    command_ = u;
  }

  /**
   * @brief AvoidanceControllerNode::onEstimate and command(): one controller step toward the
   *        target, with the target and the obstacles moved to the estimate's stamp; the command
   *        goes back to the estimator. own: the estimator's own estimate, which must be accepted.
   */
  void estimate(const cn::TendonState& msg, bool own) {
    cn::ros_glue::TendonStateData data;
    std::string reason;
    if (!cn::ros_glue::fromMsg(msg, N(), &data, &reason)) {
      if (own) fail("the controller rejects the estimator's own estimate: " + reason);
      reject(RecordType::kTendonState);
      return;
    }
    if (!own) accept(RecordType::kTendonState);
    Eigen::VectorXd u = Eigen::VectorXd::Zero(kinematics_->stateSize());
    double gate = 0.0;
    if (have_target_) {
      // The nodes take these differences as ros::Duration, which throws for stamps more than
      // 2^31 s apart; in seconds the core sees the same values and the fuzzer goes on.
      const double t = msg.header.stamp.toSec();
      const Eigen::Vector3d desired = target_position_ + target_velocity_ * (t - target_time_);
      const std::vector<cn::Obstacle> obstacles = cn::obstaclesAt(obstacles_, t);
      cn::AvoidanceDiagnostics diagnostics;
      try {
        u = controller_->step(data.deviations, data.estimation_error, desired, target_velocity_,
                              obstacles, &diagnostics);
        gate = diagnostics.gate;
        ++stats_.controller_steps;
        if (gate > 0.0) ++stats_.gated_commands;
        checkCommand(data.deviations, u);
      } catch (const std::invalid_argument&) {
        ++stats_.controller_throws;
        u.setZero();  // the node commands zero
      }
    }
    std_msgs::Header header;
    header.stamp = msg.header.stamp;
    header.frame_id = "world";
    Eigen::VectorXd command;
    if (!cn::ros_glue::fromMsg(cn::ros_glue::toMsg(u, gate, header), N(), &command, &reason)) {
      fail("the estimator rejects the controller's command: " + reason);
    }
    command_ = command;
  }

  /// AvoidanceControllerNode::onObstacles.
  void obstacles(const cn::ObstacleArray& msg) {
    std::vector<cn::Obstacle> obstacles;
    std::string reason;
    if (!cn::ros_glue::fromMsg(msg, &obstacles, &reason)) {
      reject(RecordType::kObstacleArray);
      return;
    }
    accept(RecordType::kObstacleArray);
    obstacles_ = std::move(obstacles);
  }

  /// AvoidanceControllerNode::onTargetState.
  void targetState(const cn::TargetState& msg) {
    const Eigen::Vector3d p = cn::ros_glue::toEigen(msg.position);
    const Eigen::Vector3d v = cn::ros_glue::toEigen(msg.velocity);
    if (!p.allFinite() || !v.allFinite() || !inWorld(msg.header.frame_id)) {
      reject(RecordType::kTargetState);
      return;
    }
    accept(RecordType::kTargetState);
    setTarget(p, v, msg.header.stamp.toSec());
  }

  /// AvoidanceControllerNode::onTarget.
  void target(const geometry_msgs::PointStamped& msg) {
    const Eigen::Vector3d p = cn::ros_glue::toEigen(msg.point);
    if (!p.allFinite() || !inWorld(msg.header.frame_id)) {
      reject(RecordType::kPointStamped);
      return;
    }
    accept(RecordType::kPointStamped);
    setTarget(p, Eigen::Vector3d::Zero(), msg.header.stamp.toSec());
  }

 private:
  void accept(RecordType type) { ++stats_.accepted[static_cast<int>(type)]; }
  void reject(RecordType type) { ++stats_.rejected[static_cast<int>(type)]; }

  /// The node looks other frames up in tf, which the harness has not: they count as rejected.
  static bool inWorld(const std::string& frame) { return frame.empty() || frame == "world"; }

  /// AvoidanceControllerNode::setTarget: a target that jumped restarts the controller's modes.
  void setTarget(const Eigen::Vector3d& p, const Eigen::Vector3d& v, double t) {
    const Eigen::Vector3d expected = target_position_ + target_velocity_ * (t - target_time_);
    if (!have_target_ || (p - expected).norm() > 1e-3) controller_->resetModes();
    have_target_ = true;
    target_position_ = p;
    target_velocity_ = v;
    target_time_ = t;
  }

  template <typename Derived>
  void requireFinite(const char* what, const Eigen::DenseBase<Derived>& value) const {
    if (!value.allFinite()) fail(std::string(what) + " is not finite");
  }

  void checkEstimator() const {
    const cn::MultiStageEkf& e = *estimator_;
    const int n = e.activeSegments();
    if (n < 1 || n > N()) fail("active segments " + std::to_string(n));
    if (e.state().size() != 3 * n || e.covariance().rows() != 3 * n ||
        e.covariance().cols() != 3 * n) {
      fail("estimate or covariance of the wrong size");
    }
    requireFinite("the estimate", e.state());
    requireFinite("the estimate's covariance", e.covariance());
    requireFinite("the full state", e.fullState());
    requireFinite("the estimated tip positions", e.tipPositions());
    const double bound = estimator_parameters_.state_bound_fraction * manipulator_.segment_length;
    if (e.state().cwiseAbs().maxCoeff() > bound) fail("the estimate leaves its bound");
    if (!std::isfinite(e.estimationError()) || e.estimationError() < 0.0) {
      fail("epsilon = " + std::to_string(e.estimationError()));
    }
  }

  /// The TendonState that PoseEstimator::publish() sends (with ~sample_covariance, the default).
  cn::TendonState publishedEstimate(const ros::Time& stamp) const {
    const cn::MultiStageEkf& e = *estimator_;
    const int n = e.activeSegments();
    cn::ros_glue::TendonStateData data;
    data.num_segments = N();
    data.active_segments = n;
    data.deviations = e.state();
    data.covariance = e.covariance();
    data.tip_positions = e.tipPositions().head(3 * n);
    for (int i = 0; i < n; ++i) data.tip_covariance.push_back(e.tipCovariance(i));
    data.estimation_error = e.estimationError();
    for (const cn::BackbonePoint& point : kinematics_->backboneSamples(n)) {
      data.sample_covariance.push_back(e.positionCovariance(point));
    }
    std_msgs::Header header;
    header.stamp = stamp;
    header.frame_id = "world";
    return cn::ros_glue::toMsg(data, header);
  }

  void checkCommand(const Eigen::VectorXd& q, const Eigen::VectorXd& u) const {
    const cn::AvoidanceParameters& p = controller_->parameters();
    if (u.size() != kinematics_->stateSize()) fail("command of the wrong size");
    requireFinite("the command", u);
    if (u.cwiseAbs().maxCoeff() > p.tendon_velocity_max) {
      fail("command beyond the velocity limit: " + std::to_string(u.cwiseAbs().maxCoeff()));
    }
    for (Eigen::Index j = 0; j < q.size() && j < u.size(); ++j) {
      const bool within = q[j] >= p.tendon_min && q[j] <= p.tendon_max;
      const double next = q[j] + p.dt * u[j];
      if (within && (next < p.tendon_min || next > p.tendon_max)) {
        fail("command takes tendon " + std::to_string(j) + " out of its length limits");
      }
    }
  }

  cn::ManipulatorParameters manipulator_;
  cn::EstimatorParameters estimator_parameters_;
  cn::AvoidanceParameters avoidance_parameters_;
  std::unique_ptr<cn::Kinematics> kinematics_;
  Eigen::VectorXd straight_tips_;
  std::unique_ptr<cn::MultiStageEkf> warm_estimator_;  // all segments active, copied on warm
  std::unique_ptr<cn::MultiStageEkf> estimator_;
  std::unique_ptr<cn::AvoidanceController> controller_;
  Eigen::VectorXd command_;
  std::vector<cn::Obstacle> obstacles_;
  bool have_target_ = false;
  Eigen::Vector3d target_position_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_velocity_ = Eigen::Vector3d::Zero();
  double target_time_ = 0.0;  // [s] stamp of the last target
  Stats stats_;
};

std::vector<std::unique_ptr<Pipeline>> g_pipelines;
bool g_print = false;  // FUZZ_PRINT set: every record read is printed (to look into an input)

const char* const kRecordNames[cn::fuzz::kRecordTypes] = {
    "TipPositions", "TendonVelocity", "TendonState", "ObstacleArray",
    "TargetState",  "PointStamped",   "reset cold",  "reset warm"};

void printStats() {
  if (g_history.inputs == 0) return;
  for (const auto& pipeline : g_pipelines) {
    const Stats& s = pipeline->stats();
    std::fprintf(stderr, "fuzz_message_handling: N = %d:", pipeline->N());
    for (int t = 0; t < 6; ++t) {
      std::fprintf(stderr, " %s %llu/%llu", kRecordNames[t],
                   static_cast<unsigned long long>(s.accepted[t]),
                   static_cast<unsigned long long>(s.accepted[t] + s.rejected[t]));
    }
    std::fprintf(stderr,
                 " accepted; estimator steps %llu (%llu all active, %llu threw), controller "
                 "steps %llu (%llu gate open, %llu threw)\n",
                 static_cast<unsigned long long>(s.estimator_steps),
                 static_cast<unsigned long long>(s.fully_active_steps),
                 static_cast<unsigned long long>(s.estimator_throws),
                 static_cast<unsigned long long>(s.controller_steps),
                 static_cast<unsigned long long>(s.gated_commands),
                 static_cast<unsigned long long>(s.controller_throws));
  }
}

/// Hands one record to every pipeline; false if its bytes are not a message of its type.
bool handle(RecordType type, ros::serialization::IStream* stream) {
  const auto each = [](auto&& call) {
    for (auto& pipeline : g_pipelines) call(*pipeline);
  };
  const auto record = [&](const auto& message) {
    recordMessage(type, message);
    if (g_print) std::cerr << "--- " << kRecordNames[static_cast<int>(type)] << "\n" << message;
  };
  switch (type) {
    case RecordType::kTipPositions: {
      cn::TipPositions m;
      if (!read(stream, &m)) return false;
      record(m);
      each([&](Pipeline& p) { p.tipPositions(m); });
      return true;
    }
    case RecordType::kTendonVelocity: {
      cn::TendonVelocity m;
      if (!read(stream, &m)) return false;
      record(m);
      each([&](Pipeline& p) { p.command(m); });
      return true;
    }
    case RecordType::kTendonState: {
      cn::TendonState m;
      if (!read(stream, &m)) return false;
      record(m);
      each([&](Pipeline& p) { p.estimate(m, false); });
      return true;
    }
    case RecordType::kObstacleArray: {
      cn::ObstacleArray m;
      if (!read(stream, &m)) return false;
      record(m);
      each([&](Pipeline& p) { p.obstacles(m); });
      return true;
    }
    case RecordType::kTargetState: {
      cn::TargetState m;
      if (!read(stream, &m)) return false;
      record(m);
      each([&](Pipeline& p) { p.targetState(m); });
      return true;
    }
    case RecordType::kPointStamped: {
      geometry_msgs::PointStamped m;
      if (!read(stream, &m)) return false;
      record(m);
      each([&](Pipeline& p) { p.target(m); });
      return true;
    }
    case RecordType::kResetCold:
    case RecordType::kResetWarm:
      if (g_print) std::cerr << "--- " << kRecordNames[static_cast<int>(type)] << "\n";
      startHistory(type);
      each([&](Pipeline& p) { p.reset(type); });
      return true;
  }
  return false;
}

void resetAll(RecordType reset) {
  startHistory(reset);
  for (auto& pipeline : g_pipelines) pipeline->reset(reset);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  std::string artifact_prefix;
  for (int i = 1; i < *argc; ++i) {
    const char* flag = "-artifact_prefix=";
    if (std::strncmp((*argv)[i], flag, std::strlen(flag)) == 0) {
      artifact_prefix = (*argv)[i] + std::strlen(flag);
    }
  }
  g_print = std::getenv("FUZZ_PRINT") != nullptr;
  if (g_print) std::cerr.precision(17);  // every double as read
  if (const char* dir = std::getenv("FUZZ_WRITE_SEEDS")) {
    const int written = cn::fuzz::writeSeedCorpus(dir);
    std::fprintf(stderr, "fuzz_message_handling: %d seed inputs written to %s\n", written, dir);
    std::exit(written > 0 ? 0 : 1);
  }
  g_pipelines.push_back(std::make_unique<Pipeline>(3));
  g_pipelines.push_back(std::make_unique<Pipeline>(1));
  openHistory(artifact_prefix);
  startHistory(RecordType::kResetCold);
  std::atexit([] {
    printStats();
    removeHistory();
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (g_history.inputs > 0 && g_history.inputs % kResetPeriod == 0) {
    resetAll(g_history.inputs / kResetPeriod % 2 ? RecordType::kResetWarm : RecordType::kResetCold);
  }
  ++g_history.inputs;
  if (size > 0xffffffffu) return 0;
  // IStream reads only; it takes a non-const pointer.
  ros::serialization::IStream stream(const_cast<std::uint8_t*>(data),
                                     static_cast<std::uint32_t>(size));
  try {
    while (stream.getLength() > 0) {
      const auto type = static_cast<RecordType>(*stream.advance(1) % cn::fuzz::kRecordTypes);
      if (!handle(type, &stream)) break;
    }
  } catch (const std::exception& e) {
    fail(std::string("unexpected exception: ") + e.what());
  } catch (...) {
    fail("unexpected exception of a type not derived from std::exception");
  }
  return 0;
}
