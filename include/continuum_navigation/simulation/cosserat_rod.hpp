/**
 * @file cosserat_rod.hpp
 * @brief Quasi-static Cosserat-rod model of the multi-segment tendon-driven arm under tendon
 *        tensions, gravity and a tip payload: a truth that is not the constant-curvature model
 *        (docs/cosserat.md).
 *
 * The backbone is a Kirchhoff rod (inextensible, unshearable; bending stiffness E I about both
 * cross-section axes, torsional stiffness G J, no precurvature). Tendon j of segment i runs at
 * radius d and angle sigma_j (kinematics.md) in the body frame of every cross-section from the
 * base to the end disk of segment i, where it terminates. Cutting the arm at arc length s through
 * the backbone and the tendons that cross the cut, the distal part is in equilibrium under the
 * backbone's internal moment, the tendon tensions at the cut (each along its tendon's tangent)
 * and the weight of the distal backbone and payload; with the constitutive law m = R K u this
 * gives, in the body frame at s,
 *
 *   K u + sum_{tendons crossing s} T_k r_k x t_k(u) = R^T M_e(s),   t_k = (e_z + u x r_k) / |.|,
 *
 * M_e(s) the moment of the distal weights about p(s). Without external loads u is constant within
 * a segment: each segment is a circular arc (constant curvature) whose curvature the tensions of
 * every tendon that crosses it set. With loads, M_e depends on the distal shape, and the shape is
 * found by a fixed-point iteration on M_e (solve()).
 */
#pragma once

#include "continuum_navigation/manipulator_parameters.hpp"
#include "continuum_navigation/parameter_fields.hpp"

#include <Eigen/Core>

#include <stdexcept>
#include <string>
#include <vector>

namespace continuum_navigation {

/**
 * @brief Material, discretisation and loads of the Cosserat rod (group `cosserat`). Defaults:
 *        the nitinol backbone of the two-segment benchmark robot of Rao et al., "How to model
 *        tendon-driven continuum robots and benchmark modelling performance", Front. Robot. AI
 *        7, 2021 (E = 54 GPa, backbone radius 0.7 mm), on this package's geometry (Table I:
 *        L = 0.12 m, d = 13.4 mm). Mounted horizontally, the unloaded N = 3 arm's tip sags by
 *        2.0 cm under the backbone's own weight (docs/cosserat.md).
 */
struct CosseratRodParameters {
  double youngs_modulus = 54e9;    ///< E [Pa], in [1e3, 1e12]
  double poisson_ratio = 0.33;     ///< nu [-], in [0, 0.5): G = E / (2 (1 + nu))
  double backbone_radius = 7e-4;   ///< r of the solid circular backbone [m], in [1e-5, 0.1]
  double backbone_density = 6450;  ///< rho of the backbone [kg/m^3], >= 0 (nitinol)
  double added_linear_mass = 0.0;  ///< disks and tendons, smeared along the backbone [kg/m], >= 0
  double payload = 0.0;            ///< mass at the tip [kg], >= 0
  /// Axial stiffness of each tendon from its actuator to its end disk [N/m], in [1, 1e9]: a
  /// 0.35 mm steel cable (E A about 1e4 N) of about 0.5 m. solveForState() stretches a taut
  /// tendon by T / tendon_stiffness beyond its commanded length.
  double tendon_stiffness = 2e4;
  /// Where each segment's EM sensor sits, in the frame of its end disk (z along the backbone, x
  /// toward tendon 1) [m], each in [-0.1, 0.1]: rigidly attached to the disk, by default 4 mm
  /// beside the backbone (a small EM sensor glued to the disk; the constant-curvature estimator
  /// assumes it on the backbone).
  double sensor_offset_x = 0.0;
  double sensor_offset_y = 0.004;
  double sensor_offset_z = 0.0;
  double gravity_x = 0.0;          ///< gravity in the base frame [m/s^2] (default: upright)
  double gravity_y = 0.0;          ///< (with gravity_z = 0 and |g| = 9.81: mounted horizontally)
  double gravity_z = -9.81;
  int nodes_per_segment = 40;      ///< integration steps per segment [-], in [1, 10000]
  double tolerance = 1e-10;        ///< fixed point: largest node displacement per iteration [m]
  int max_iterations = 200;        ///< fixed point iterations [-], in [1, 100000]

  double bendingStiffness() const;    ///< E I [N m^2]
  double torsionalStiffness() const;  ///< G J [N m^2]
  double linearMass() const;          ///< rho A + added_linear_mass [kg/m]
  Eigen::Vector3d gravity() const;    ///< [m/s^2], base frame
  Eigen::Vector3d sensorOffset() const;  ///< [m], end-disk frame
  /**
   * @brief Turns gravity, keeping its magnitude, for a mount of the base: "upright" (-z),
   *        "horizontal" (-x) or "hanging" (+z).
   * @throws std::invalid_argument naming `cosserat.mount` on another name.
   */
  void setMount(const std::string& mount);

  /// @throws std::invalid_argument naming `cosserat.<field>`, its value and the allowed range.
  void validate() const;
  void visitFields(FieldVisitor& visitor);
  static constexpr const char* kGroup = "cosserat";
};

/// The rod at equilibrium: nodes from the base (s = 0) to the tip, segment-major.
struct RodShape {
  int num_segments = 0;                     ///< N
  std::vector<double> arc_length;           ///< s of each node [m]
  std::vector<Eigen::Vector3d> positions;   ///< p(s), base frame [m]
  std::vector<Eigen::Matrix3d> rotations;   ///< R(s): body frame to base frame
  /// u in the body frame [1/m] of each step k -> k + 1 (the mean of its two ends).
  std::vector<Eigen::Vector3d> curvatures;
  /// Position of the tip of segment i (0-based) [m]. @throws std::invalid_argument.
  Eigen::Vector3d tip(int segment) const;
};

/// Tendon length error [m] that solveForState() accepts where Newton stalls short of its 1e-8 m
/// (a tendon switching between slack and taut, stiff tendons): 0.1 mm, about the resolution of a
/// tendon actuator, and far below what the tracker resolves.
constexpr double kLengthResolution = 1e-4;

/// The rod has no equilibrium for a state (no tensions meet the commanded lengths, a bend that
/// folds a tendon, no convergence): a failure of the plant, not of the caller's input.
class RodSolveError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class CosseratRod {
 public:
  /// @throws std::invalid_argument on invalid parameters.
  CosseratRod(const ManipulatorParameters& manipulator, const CosseratRodParameters& parameters);

  /**
   * @brief The static equilibrium under tendon tensions, gravity and the payload, by a
   *        fixed-point iteration on the external moments, warm-started from the last solution.
   * @param tensions T of the 3N tendons, segment-major as the state [N], finite and >= 0.
   * @throws std::invalid_argument on a wrong size or a negative or non-finite tension;
   *         RodSolveError if the iteration does not converge within max_iterations, or a
   *         tendon would be bent around the backbone (kappa d >= 1).
   */
  const RodShape& solve(const Eigen::VectorXd& tensions);

  /**
   * @brief The equilibrium for the plant's state: tendon deviations l (3N, segment-major, as the
   *        constant-curvature state) set how far each actuator has pulled its tendon. Tendon j
   *        of segment i is commanded to the length its path has on the constant-curvature arm,
   *        sum_{k <= i} (L + l_kj) (it runs beside tendon j of every proximal segment), and
   *        pulls with T = tendon_stiffness max(0, path - commanded): taut when the rod's path is
   *        longer than commanded, slack (T = 0) when shorter (the switch smoothed over 1 um,
   *        so that T is smooth in the path). Quasi-Newton on the 3N stretches (Broyden updates
   *        of the last step's Jacobian; finite-difference sensitivities of the paths to the
   *        tensions where it slows), warm-started from the last solution; a state out of its
   *        reach from there is approached in 2, 4, ... 64 equal steps.
   * @param deviations l [m], finite, each within (-L, L).
   * @throws std::invalid_argument on a wrong size or a value out of range;
   *         RodSolveError if no equilibrium is found.
   */
  const RodShape& solveForState(const Eigen::VectorXd& deviations);
  /// Tensions of the last solve [N].
  const Eigen::VectorXd& tensions() const { return tensions_; }
  /// Largest |path - commanded - stretch| of the last solveForState() [m]: below 1e-8 m, or below
  /// kLengthResolution where Newton stalled short of that.
  double lengthError() const { return length_error_; }
  /// solveForState() calls that stopped at kLengthResolution, not at 1e-8 m, since construction.
  long approximateSolves() const { return approximate_solves_; }
  /// Finite-difference Jacobians of the length solve (3N rod integrations each) since
  /// construction: the other iterations update the last one.
  long jacobianEvaluations() const { return jacobian_evaluations_; }
  /// Every segment's sensor on the last shape, p(tip) + R(tip) sensorOffset(), 3N [m].
  Eigen::VectorXd sensorPositions() const;
  /// Length of every tendon's path from the base to its end disk on the last shape [m].
  Eigen::VectorXd pathLengths() const;
  /// Commanded length of every tendon for a state, sum_{k <= i} (L + l_kj) [m].
  Eigen::VectorXd commandedLengths(const Eigen::VectorXd& deviations) const;

  /// The last solution.
  const RodShape& shape() const { return shape_; }
  /// Fixed-point iterations of the last solve() [-].
  int iterations() const { return iterations_; }
  /**
   * @brief Equilibrium residual of the last solution [N m]: the largest, over the nodes, of
   *        |K u + sum T r x t - R^T M_e| with M_e recomputed from the final shape.
   */
  double residual() const { return residual_; }

  const CosseratRodParameters& parameters() const { return parameters_; }
  /// Body-frame position of tendon j (0..2) of any segment: d (cos sigma_j, sin sigma_j, 0) [m].
  Eigen::Vector3d routing(int tendon) const;

 private:
  struct Step {
    int segment;  // the segment the step lies in: tendons of segments >= it cross it
    double h;     // [m]
  };
  /// Whether gravity acts on a mass (else the moments are zero and one integration solves).
  bool loaded() const;
  /// Summed tension of the tendons crossing a segment, per angle [N].
  Eigen::Vector3d pulls(int segment, const Eigen::VectorXd& tensions) const;
  /// u at one node from the moment balance (3 x 3 Newton, started from *u).
  void balance(const Eigen::Vector3d& body_moment, const Eigen::Vector3d& pulls,
               Eigen::Vector3d* u) const;
  /// Left-hand side of the balance, K u + sum T r x t.
  Eigen::Vector3d internalMoment(const Eigen::Vector3d& u, int segment,
                                 const Eigen::VectorXd& tensions) const;
  /// Moments of the distal weights about every node, from a shape [N m], base frame.
  std::vector<Eigen::Vector3d> externalMoments(const RodShape& shape) const;
  /// The shape from the base outward, given M_e at every node (Heun steps on SO(3)).
  void integrate(const std::vector<Eigen::Vector3d>& moments, const Eigen::VectorXd& tensions,
                 RodShape* shape);

  ManipulatorParameters manipulator_;
  CosseratRodParameters parameters_;
  Eigen::Vector3d stiffness_;  // diag K: E I, E I, G J
  Eigen::Vector3d routing_[3];      // r_j, body frame [m]
  Eigen::Matrix3d routing_hat_[3];  // hat(r_j)
  Eigen::Matrix3d routing_hat_squared_[3];  // hat(r_j)^2
  std::vector<Step> steps_;
  std::vector<double> node_mass_;  // lumped, trapezoidal [kg]
  Eigen::VectorXd pathLengths(const RodShape& shape) const;
  /// solveForState() from the last solved state: Newton on the stretches; false (and nothing
  /// changed) if it does not converge, with the largest length error reached [m].
  bool solveNear(const Eigen::VectorXd& deviations, double tolerance, double* largest_error);
  /// The walk of solveForState() from the last solved state to `deviations` in 1, 2, ... 64
  /// pieces, each solved to `tolerance` [m]; false if none reached it.
  bool walkTo(const Eigen::VectorXd& deviations, double tolerance, double* largest_error);
  /// d G / d e of the length residual at stretches e by finite differences of the tensions
  /// (3N + 1 rod solves); leaves shape_ that of T(e).
  Eigen::MatrixXd lengthJacobian(const Eigen::VectorXd& stretch);
  /// T = k softplus(e) of stretches e [m], and dsoftplus/de.
  Eigen::VectorXd tensionsOf(const Eigen::VectorXd& stretch, Eigen::VectorXd* slopes) const;
  /// e - (path - commanded) for the shape that the stretches' tensions give, that shape solved
  /// to `shape_tolerance` [m].
  Eigen::VectorXd lengthResidual(const Eigen::VectorXd& stretch, const Eigen::VectorXd& commanded,
                                 double shape_tolerance);
  /// solve() with the fixed point stopped at `tolerance` [m] instead of parameters().tolerance.
  const RodShape& solveWithin(const Eigen::VectorXd& tensions, double tolerance);

  RodShape shape_;
  Eigen::VectorXd tensions_;
  double length_error_ = 0.0;
  long approximate_solves_ = 0;
  Eigen::VectorXd stretch_;       // e of the last solveForState() (warm start)
  Eigen::VectorXd solved_state_;  // its deviations
  Eigen::VectorXd solved_commanded_;  // its commanded tendon lengths [m]
  Eigen::VectorXd solved_residual_;   // G there [m]
  Eigen::MatrixXd length_jacobian_;   // d G / d e there (empty: none yet)
  long jacobian_evaluations_ = 0;
  /// u at the start (2 k) and, predicted, at the end (2 k + 1) of each step k [1/m]: the
  /// warm starts of the next integration's moment balances.
  std::vector<Eigen::Vector3d> node_curvatures_;
  int iterations_ = 0;
  double residual_ = 0.0;
};

}  // namespace continuum_navigation
