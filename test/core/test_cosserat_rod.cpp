// Cosserat-rod model of the tendon-driven arm against closed forms: arcs under tendon tension
// (and the constant-curvature kinematics they are), a cantilever under a tip force and under its
// own weight, convergence under refinement, the equilibrium residual, straight and bent extremes.
#include "continuum_navigation/kinematics.hpp"
#include "continuum_navigation/simulation/cosserat_rod.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using namespace continuum_navigation;

namespace {

ManipulatorParameters arm(int segments) {
  ManipulatorParameters m;
  m.num_segments = segments;
  return m;
}

CosseratRodParameters weightless() {
  CosseratRodParameters p;
  p.gravity_z = 0.0;
  return p;
}

/// Tip of a planar arc of curvature kappa and length s bending toward +x from the z axis.
Eigen::Vector3d arcTip(double kappa, double s) {
  return Eigen::Vector3d((1.0 - std::cos(kappa * s)) / kappa, 0.0, std::sin(kappa * s) / kappa);
}

}  // namespace

TEST(CosseratRod, OneTendonBendsTheSegmentIntoTheArcOfKappaTdOverEI) {
  CosseratRod rod(arm(1), weightless());
  const double tension = 3.0;  // [N] on tendon 1 (sigma = 0, +x)
  const RodShape& shape = rod.solve(Eigen::Vector3d(tension, 0.0, 0.0));
  const double kappa = tension * 0.0134 / rod.parameters().bendingStiffness();
  EXPECT_LT((shape.tip(0) - arcTip(kappa, 0.12)).norm(), 1e-12);
  EXPECT_LT(rod.residual(), 1e-12);
  EXPECT_EQ(rod.iterations(), 1);  // no loads: the moments are known from the start
}

TEST(CosseratRod, ADistalTendonBendsEverySegmentItCrosses) {
  // Only segment 2's tendon 1 pulls: both segments carry its moment, one arc of length 2 L.
  CosseratRod rod(arm(2), weightless());
  Eigen::VectorXd tensions = Eigen::VectorXd::Zero(6);
  tensions[3] = 2.0;
  const RodShape& shape = rod.solve(tensions);
  const double kappa = 2.0 * 0.0134 / rod.parameters().bendingStiffness();
  EXPECT_LT((shape.tip(0) - arcTip(kappa, 0.12)).norm(), 1e-12);
  EXPECT_LT((shape.tip(1) - arcTip(kappa, 0.24)).norm(), 1e-12);
}

TEST(CosseratRod, WithoutLoadsItIsTheConstantCurvatureArm) {
  // Any tensions without gravity: each segment is an arc, the kinematics of the same curvature
  // (tendon deviations l_j = -d kappa L cos(sigma_j - phi)) puts every tip at the same point.
  const ManipulatorParameters m = arm(3);
  CosseratRod rod(m, weightless());
  Eigen::VectorXd tensions(9);
  tensions << 1.5, 0.0, 0.4, 0.0, 2.0, 0.7, 0.3, 0.3, 0.0;
  const RodShape& shape = rod.solve(tensions);
  Eigen::VectorXd state(9);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d u = shape.curvatures[i * rod.parameters().nodes_per_segment];
    EXPECT_LT(std::abs(u.z()), 1e-12) << "no torsion";
    // u = kappa (-sin phi, cos phi, 0) bends toward (cos phi, sin phi).
    const double kappa = std::hypot(u.x(), u.y());
    const double phi = std::atan2(-u.x(), u.y());
    for (int j = 0; j < 3; ++j) {
      state[3 * i + j] = -m.tendon_radius * kappa * m.segment_length *
                         std::cos(2.0 * M_PI * j / 3.0 - phi);
    }
  }
  const Kinematics kinematics(m);
  const Eigen::VectorXd tips = ChainState(kinematics, state).tipPositions();
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT((shape.tip(i) - tips.segment<3>(3 * i)).norm(), 1e-9) << "tip " << i;
  }
}

TEST(CosseratRod, CantileverUnderATipForceIsWithinTwoPercentOfFL3Over3EI) {
  CosseratRodParameters p = weightless();
  p.backbone_density = 0.0;
  // 1 g, horizontal gravity: a tip force of 9.8 mN, a deflection of 4 % of the length, where the
  // linear beam theory of the closed form holds (at 20 % the elastica is 4 % below it).
  p.payload = 0.001;
  p.gravity_x = -9.81;
  CosseratRod rod(arm(3), p);
  const RodShape& shape = rod.solve(Eigen::VectorXd::Zero(9));
  const double length = 0.36, force = 0.001 * 9.81;
  const double expected = force * std::pow(length, 3) / (3.0 * p.bendingStiffness());
  const double deflection = -shape.tip(2).x();
  EXPECT_NEAR(deflection, expected, 0.02 * expected);
  EXPECT_GT(expected, 0.01);  // over a centimetre: the test is not of a vanishing load
  EXPECT_LT(rod.residual(), 1e-9);
}

TEST(CosseratRod, HorizontalArmSagsUnderItsOwnWeightAsWL4Over8EI) {
  CosseratRodParameters p;
  p.gravity_z = 0.0;
  p.gravity_x = -9.81;  // mounted horizontally
  CosseratRod rod(arm(3), p);
  const RodShape& shape = rod.solve(Eigen::VectorXd::Zero(9));
  const double w = p.linearMass() * 9.81;
  const double expected = w * std::pow(0.36, 4) / (8.0 * p.bendingStiffness());
  EXPECT_NEAR(-shape.tip(2).x(), expected, 0.02 * expected);
  EXPECT_NEAR(expected, 0.020, 0.001);  // the default arm's 2.0 cm (docs/cosserat.md)
}

TEST(CosseratRod, RefinementConvergesAtSecondOrder) {
  // Gravity and tensions: curvature varies along the rod, so the steps matter.
  Eigen::VectorXd tensions(9);
  tensions << 1.0, 0.0, 0.0, 0.0, 0.8, 0.0, 0.0, 0.0, 0.5;
  Eigen::Vector3d tips[4];
  const int nodes[4] = {5, 10, 20, 40};
  for (int k = 0; k < 4; ++k) {
    CosseratRodParameters p;
    p.gravity_z = 0.0;
    p.gravity_x = -9.81;
    p.payload = 0.01;
    p.nodes_per_segment = nodes[k];
    CosseratRod rod(arm(3), p);
    tips[k] = rod.solve(tensions).tip(2);
  }
  const double e1 = (tips[1] - tips[0]).norm(), e2 = (tips[2] - tips[1]).norm(),
               e3 = (tips[3] - tips[2]).norm();
  EXPECT_GT(e1 / e2, 3.0) << e1 << " " << e2;
  EXPECT_GT(e2 / e3, 3.0) << e2 << " " << e3;
  EXPECT_LT(e3, 1e-5);  // 40 nodes per segment (the default) is within 10 um
}

TEST(CosseratRod, StraightAndStronglyBentRodsStayFinite) {
  CosseratRod straight(arm(3), weightless());
  const RodShape& shape = straight.solve(Eigen::VectorXd::Zero(9));
  EXPECT_EQ(shape.tip(2).x(), 0.0);
  EXPECT_EQ(shape.tip(2).y(), 0.0);
  EXPECT_NEAR(shape.tip(2).z(), 0.36, 1e-14);
  // A half turn per segment: kappa L = pi (kappa d = 0.35).
  CosseratRod bent(arm(1), weightless());
  const double tension = M_PI / 0.12 * bent.parameters().bendingStiffness() / 0.0134;
  const RodShape& half_turn = bent.solve(Eigen::Vector3d(tension, 0.0, 0.0));
  EXPECT_TRUE(half_turn.tip(0).allFinite());
  EXPECT_NEAR(half_turn.tip(0).z(), 0.0, 1e-9);
  EXPECT_NEAR(half_turn.tip(0).x(), 2.0 * 0.12 / M_PI, 1e-9);
}

TEST(CosseratRod, BadInputsAreRefusedByName) {
  CosseratRod rod(arm(2), weightless());
  EXPECT_THROW(rod.solve(Eigen::VectorXd::Zero(5)), std::invalid_argument);
  Eigen::VectorXd negative = Eigen::VectorXd::Zero(6);
  negative[4] = -1.0;
  try {
    rod.solve(negative);
    ADD_FAILURE() << "a negative tension was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tension[4]"), std::string::npos) << e.what();
  }
  CosseratRodParameters p;
  p.backbone_radius = 0.0;
  EXPECT_THROW(CosseratRod(arm(2), p), std::invalid_argument);
}

namespace {
/// A state whose deviations sum to zero in every segment: no segment is commanded to change
/// length, which an inextensible backbone cannot.
Eigen::VectorXd balancedState(int segments, unsigned seed, double range) {
  std::srand(seed);
  Eigen::VectorXd state(3 * segments);
  for (int i = 0; i < segments; ++i) {
    Eigen::Vector3d l = range * Eigen::Vector3d::Random();
    state.segment<3>(3 * i) = l - Eigen::Vector3d::Constant(l.mean());
  }
  return state;
}

double largestTipGap(const ManipulatorParameters& m, const RodShape& shape,
                     const Eigen::VectorXd& state) {
  const Kinematics kinematics(m);
  const Eigen::VectorXd tips = ChainState(kinematics, state).tipPositions();
  double gap = 0.0;
  for (int i = 0; i < m.num_segments; ++i) {
    gap = std::max(gap, (shape.tip(i) - tips.segment<3>(3 * i)).norm());
  }
  return gap;
}
}  // namespace

TEST(CosseratRod, CommandedLengthsAreTheConstantCurvaturePaths) {
  CosseratRod rod(arm(2), weightless());
  Eigen::VectorXd state(6);
  state << 0.001, -0.002, 0.003, -0.004, 0.005, 0.0;
  const Eigen::VectorXd c = rod.commandedLengths(state);
  EXPECT_DOUBLE_EQ(c[0], 0.12 + 0.001);
  EXPECT_DOUBLE_EQ(c[4], 0.24 - 0.002 + 0.005);  // beside tendon 2 of segment 1, then its own
}

TEST(CosseratRod, LengthDrivenRodAgreesWithTheKinematicsUpToTheTendonStretch) {
  // Without loads, a taut tendon is longer than commanded by T / k, and the tensions a bend
  // takes reach the proximal segments through the tendons that cross them: the rod follows the
  // constant-curvature arm to within what those stretches allow, closer with stiffer tendons.
  const ManipulatorParameters m = arm(3);
  const Eigen::VectorXd state = balancedState(3, 5, 0.008);
  CosseratRodParameters soft = weightless(), stiff = weightless();
  stiff.tendon_stiffness = 2e5;
  CosseratRod soft_rod(m, soft), stiff_rod(m, stiff);
  const double soft_gap = largestTipGap(m, soft_rod.solveForState(state), state);
  const double stiff_gap = largestTipGap(m, stiff_rod.solveForState(state), state);
  EXPECT_LT(soft_gap, 5e-3);
  EXPECT_LT(stiff_gap, soft_gap / 5.0) << soft_gap << " " << stiff_gap;
  EXPECT_GT(soft_rod.tensions().maxCoeff(), 0.5);  // it bends by tension, not by accident
  const Eigen::VectorXd stretch = soft_rod.pathLengths() - soft_rod.commandedLengths(state);
  for (int k = 0; k < 9; ++k) {
    if (soft_rod.tensions()[k] > 1e-6) {
      // Within the solve's tolerance on the stretch (1e-8 m).
      EXPECT_NEAR(stretch[k], soft_rod.tensions()[k] / soft.tendon_stiffness, 2e-8) << k;
    } else {
      EXPECT_LE(stretch[k], 1e-9) << "a slack tendon is not longer than commanded: " << k;
    }
  }
}

TEST(CosseratRod, LengthenedTendonsGoSlackAndShortenedOnesPullEvenly) {
  CosseratRod rod(arm(1), weightless());
  rod.solveForState(Eigen::Vector3d::Constant(0.002));  // every tendon paid out: all slack
  EXPECT_EQ(rod.tensions().maxCoeff(), 0.0);
  EXPECT_NEAR(rod.shape().tip(0).z(), 0.12, 1e-12);
  rod.solveForState(Eigen::Vector3d::Constant(-1e-4));  // all pulled in by 0.1 mm: stretched
  EXPECT_NEAR(rod.tensions().minCoeff(), 1e-4 * 2e4, 1e-3);
  EXPECT_NEAR(rod.tensions().maxCoeff(), 1e-4 * 2e4, 1e-3);
  EXPECT_LT(rod.shape().tip(0).head<2>().norm(), 1e-9);  // equal pulls: straight
}

TEST(CosseratRod, LengthDrivenRodSagsUnderGravity) {
  CosseratRodParameters p;
  p.gravity_z = 0.0;
  p.gravity_x = -9.81;
  const ManipulatorParameters m = arm(3);
  CosseratRod rod(m, p);
  const Eigen::VectorXd state = balancedState(3, 9, 0.006);
  rod.solveForState(state);
  EXPECT_LT(rod.residual(), 1e-9);
  const double gap = largestTipGap(m, rod.shape(), state);
  EXPECT_GT(gap, 1e-3);  // the model does not know gravity
  EXPECT_LT(gap, 0.05);
}

TEST(CosseratRod, SensorsSitOnTheEndDisksOffTheBackbone) {
  CosseratRodParameters p = weightless();
  p.sensor_offset_x = 0.004;
  p.sensor_offset_y = 0.0;
  CosseratRod rod(arm(1), p);
  rod.solve(Eigen::Vector3d::Zero());
  EXPECT_LT((rod.sensorPositions() - Eigen::Vector3d(0.004, 0.0, 0.12)).norm(), 1e-12);
  // A quarter turn toward +x: the end disk's x axis points down (-z), so does the offset.
  const double tension = M_PI / 2.0 / 0.12 * rod.parameters().bendingStiffness() / 0.0134;
  rod.solve(Eigen::Vector3d(tension, 0.0, 0.0));
  const Eigen::Vector3d tip = rod.shape().tip(0);
  EXPECT_LT((rod.sensorPositions() - (tip + Eigen::Vector3d(0.0, 0.0, -0.004))).norm(), 1e-9);
}

TEST(CosseratRod, WhereNewtonStallsTheLengthsAreMetWithinTheActuatorsResolution) {
  // Tendons a hundred times stiffer than the default: the length solve stalls a few um short of
  // its 1e-8 m, and the shape within kLengthResolution is taken and counted.
  CosseratRodParameters p = weightless();
  p.tendon_stiffness = 2e6;
  CosseratRod rod(arm(3), p);
  rod.solveForState(balancedState(3, 9, 0.006));
  EXPECT_EQ(rod.approximateSolves(), 1);
  EXPECT_GT(rod.lengthError(), 1e-8);
  EXPECT_LT(rod.lengthError(), kLengthResolution);
  EXPECT_LT(rod.residual(), 1e-9);
  // The default stiffness meets the lengths exactly.
  CosseratRod soft(arm(3), weightless());
  soft.solveForState(balancedState(3, 9, 0.006));
  EXPECT_EQ(soft.approximateSolves(), 0);
  EXPECT_LT(soft.lengthError(), 1e-8);
}

TEST(CosseratRodParameters, AMountTurnsGravityKeepingItsMagnitude) {
  CosseratRodParameters p;
  p.setMount("horizontal");
  EXPECT_EQ(p.gravity(), Eigen::Vector3d(-9.81, 0.0, 0.0));
  p.gravity_x = 0.0;
  p.gravity_y = 3.0;
  p.gravity_z = 4.0;
  p.setMount("hanging");
  EXPECT_EQ(p.gravity(), Eigen::Vector3d(0.0, 0.0, 5.0));
  p.setMount("upright");
  EXPECT_EQ(p.gravity(), Eigen::Vector3d(0.0, 0.0, -5.0));
  try {
    p.setMount("sideways");
    FAIL() << "an unknown mount was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cosserat.mount"), std::string::npos) << e.what();
  }
  EXPECT_EQ(p.gravity(), Eigen::Vector3d(0.0, 0.0, -5.0));
}
