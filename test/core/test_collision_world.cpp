// Body-obstacle distances with FCL: closed forms at a straight arm, gradient against finite
// differences, overlap handling (what FCL itself returns there, obstacles that reach the backbone
// or contain the arm), several shapes and obstacles, bad inputs; segment-segment distances
// (closestPoints / segmentDistance).
#include "continuum_navigation/collision_world.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

using namespace continuum_navigation;

namespace {
constexpr double kBody = 0.015;

struct Fixture {
  Kinematics kinematics{ManipulatorParameters{}};
  CollisionWorld world{kinematics, kBody};
  ChainState chain{kinematics};

  void setState(const Eigen::VectorXd& q) {
    chain.update(q);
    world.updateBody(chain);
  }
};

Eigen::VectorXd bentState() {
  Eigen::VectorXd q(9);
  q << 0.006, -0.004, -0.002, -0.003, 0.005, -0.002, 0.002, 0.002, -0.004;
  return q;
}
}  // namespace

TEST(CollisionWorld, SphereBesideStraightArmMatchesClosedForm) {
  Fixture f;
  f.setState(Eigen::VectorXd::Zero(9));
  f.world.setObstacles({Obstacle::sphere("s", 0.01, {0.05, 0.0, 0.18})});
  const BodyDistance d = f.world.distance(0);
  EXPECT_FALSE(d.overlapping);
  EXPECT_NEAR(d.distance, 0.05 - 0.01 - kBody, 1e-9);
  EXPECT_LT((d.body_point - Eigen::Vector3d(kBody, 0.0, 0.18)).norm(), 1e-9);
  EXPECT_LT((d.obstacle_point - Eigen::Vector3d(0.04, 0.0, 0.18)).norm(), 1e-9);
  EXPECT_LT((d.normal - Eigen::Vector3d(-1.0, 0.0, 0.0)).norm(), 1e-9);
  EXPECT_EQ(d.backbone_point.segment, 1);
  EXPECT_NEAR(d.backbone_point.fraction, 0.5, 1e-9);
  EXPECT_LT((d.backbone_position - Eigen::Vector3d(0.0, 0.0, 0.18)).norm(), 1e-9);
  EXPECT_NEAR(f.world.clearance(0), d.distance, 0.0);
}

TEST(CollisionWorld, BoxCylinderCapsuleBesideStraightArm) {
  Fixture f;
  f.setState(Eigen::VectorXd::Zero(9));
  Obstacle box;
  box.id = "box";
  box.shape = ObstacleShape::BOX;
  box.dimensions = {0.02, 0.04, 0.04};
  box.pose.translation() = Eigen::Vector3d(0.06, 0.0, 0.1);  // near face at x = 0.05
  Obstacle cyl = box;
  cyl.id = "cyl";
  cyl.shape = ObstacleShape::CYLINDER;
  cyl.dimensions = {0.01, 0.05};
  cyl.pose.translation() = Eigen::Vector3d(0.0, -0.07, 0.25);  // surface at y = -0.06
  Obstacle cap = cyl;
  cap.id = "cap";
  cap.shape = ObstacleShape::CAPSULE;
  cap.pose.translation() = Eigen::Vector3d(0.0, 0.0, 0.45);  // lower end at z = 0.415
  f.world.setObstacles({box, cyl, cap});
  EXPECT_NEAR(f.world.distance(0).distance, 0.05 - kBody, 1e-6);
  EXPECT_NEAR(f.world.distance(1).distance, 0.06 - kBody, 1e-6);
  EXPECT_NEAR(f.world.distance(2).distance, 0.45 - 0.025 - 0.01 - 0.36 - kBody, 1e-6);
  EXPECT_NEAR(f.world.minClearance(), 0.05 - kBody, 1e-6);
}

TEST(CollisionWorld, DistanceAgreesWithDenseBackboneSamplingOnCurvedArm) {
  Fixture f;
  f.setState(bentState());
  const Eigen::Vector3d c(0.03, 0.04, 0.2);
  f.world.setObstacles({Obstacle::sphere("s", 0.01, c)});
  double brute = INFINITY;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k <= 2000; ++k) {
      brute = std::min(brute, (f.chain.position({i, k / 2000.0}) - c).norm());
    }
  }
  // The capsules follow chords of the arc: with 10 samples per segment the difference is tiny.
  EXPECT_NEAR(f.world.distance(0).distance, brute - 0.01 - kBody, 2e-5);
}

TEST(CollisionWorld, GradientMatchesFiniteDifferences) {
  Fixture f;
  const Eigen::VectorXd q = bentState();
  f.setState(q);
  const Eigen::Vector3d c(0.035, -0.02, 0.15);
  f.world.setObstacles({Obstacle::sphere("s", 0.01, c)});
  const BodyDistance d0 = f.world.distance(0);
  ASSERT_GT(d0.distance, 0.0);
  std::mt19937 rng(3);
  std::normal_distribution<double> gauss;
  const double h = 1e-6;
  for (int trial = 0; trial < 10; ++trial) {
    // Moving the obstacle by e changes rho by -normal . e.
    const Eigen::Vector3d e = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
    f.world.setObstacles({Obstacle::sphere("s", 0.01, c + h * e)});
    const double plus = f.world.distance(0).distance;
    f.world.setObstacles({Obstacle::sphere("s", 0.01, c - h * e)});
    const double minus = f.world.distance(0).distance;
    EXPECT_NEAR((plus - minus) / (2 * h), -d0.normal.dot(e), 1e-5);
  }
  f.world.setObstacles({Obstacle::sphere("s", 0.01, c)});
  // Moving the body by dq changes rho by normal . (J(backbone point) dq) (d rho / d p).
  const Eigen::Matrix3Xd jac = f.chain.jacobian(d0.backbone_point);
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd dq(9);
    for (int i = 0; i < 9; ++i) dq[i] = gauss(rng);
    dq.normalize();
    f.setState(q + h * dq);
    const double plus = f.world.distance(0).distance;
    f.setState(q - h * dq);
    const double minus = f.world.distance(0).distance;
    const double predicted = d0.normal.dot(jac * dq);
    EXPECT_NEAR((plus - minus) / (2 * h), predicted, 2e-2 * std::abs(predicted) + 2e-4);
  }
}

TEST(CollisionWorld, OverlapGivesSignedDepthAndFiniteDirection) {
  Fixture f;
  f.setState(Eigen::VectorXd::Zero(9));
  // Sphere surface 5 mm inside the body surface, backbone not reached.
  f.world.setObstacles({Obstacle::sphere("s", 0.01, {0.0, 0.02, 0.1})});
  BodyDistance d = f.world.distance(0);
  EXPECT_TRUE(d.overlapping);
  EXPECT_NEAR(d.distance, 0.02 - 0.01 - kBody, 1e-9);
  EXPECT_LT((d.normal - Eigen::Vector3d(0.0, -1.0, 0.0)).norm(), 1e-9);
  EXPECT_EQ(d.backbone_point.segment, 0);
  EXPECT_NEAR(d.backbone_point.fraction, 0.1 / 0.12, 1e-9);
  // Sphere centred on the backbone: the deepest overlap; still a unit normal, no NaN.
  f.world.setObstacles({Obstacle::sphere("s", 0.01, {0.0, 0.0, 0.2})});
  d = f.world.distance(0);
  EXPECT_TRUE(d.overlapping);
  EXPECT_NEAR(d.distance, -0.01 - kBody, 1e-9);
  EXPECT_TRUE(d.normal.allFinite());
  EXPECT_NEAR(d.normal.norm(), 1.0, 1e-12);
  EXPECT_TRUE(d.body_point.allFinite());
  // A box overlapping the body but not the backbone: axis distance - body radius.
  Obstacle box;
  box.id = "box";
  box.shape = ObstacleShape::BOX;
  box.dimensions = {0.02, 0.02, 0.02};
  box.pose.translation() = Eigen::Vector3d(0.02, 0.0, 0.3);  // near face at x = 0.01
  f.world.setObstacles({box});
  d = f.world.distance(0);
  EXPECT_TRUE(d.overlapping);
  EXPECT_NEAR(d.distance, 0.01 - kBody, 1e-6);
  EXPECT_LT((d.normal - Eigen::Vector3d(-1.0, 0.0, 0.0)).norm(), 1e-6);
}

TEST(CollisionWorld, CapsuleThroughTheBackbonePushesAwayFromItsAxis) {
  Fixture f;
  f.setState(Eigen::VectorXd::Zero(9));
  // A capsule lying along x, its axis 4 mm beside the backbone (which it crosses): the push is
  // away from its axis (+y), the depth |axis gap| - radius - body radius, exact.
  Obstacle rod;
  rod.id = "rod";
  rod.shape = ObstacleShape::CAPSULE;
  rod.dimensions = {0.01, 0.08};
  rod.pose.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rod.pose.translation() = Eigen::Vector3d(0.01, -0.004, 0.15);
  f.world.setObstacles({rod});
  const BodyDistance d = f.world.distance(0);
  EXPECT_TRUE(d.overlapping);
  EXPECT_NEAR(d.distance, 0.004 - 0.01 - kBody, 1e-9);
  EXPECT_LT((d.normal - Eigen::Vector3d::UnitY()).norm(), 1e-9);
  EXPECT_NEAR(d.backbone_position.z(), 0.15, 1e-9);
}

namespace {
/// FCL 0.7's own distance between a shape at the origin and one at `at` [m], and the nearest
/// points it reports.
double fclDistance(const std::shared_ptr<fcl::CollisionGeometryd>& a,
                   const std::shared_ptr<fcl::CollisionGeometryd>& b, const Eigen::Vector3d& at,
                   Eigen::Vector3d* on_a = nullptr) {
  fcl::CollisionObjectd object_a(a), object_b(b);
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.translation() = at;
  object_b.setTransform(t);
  object_a.computeAABB();
  object_b.computeAABB();
  fcl::DistanceRequestd request(true);
  fcl::DistanceResultd result;
  fcl::distance(&object_a, &object_b, request, result);
  if (on_a) *on_a = result.nearest_points[0];
  return result.min_distance;
}
}  // namespace

TEST(CollisionWorld, FclReportsMinusOneForOverlapsNotADepth) {
  // What CollisionWorld works around: a body capsule (and a radius-0 axis capsule) against an
  // obstacle that overlaps or contains it gives -1 with zero nearest points for sphere, box and
  // cylinder, whatever the depth; capsule-capsule gives a signed distance. Separated: exact.
  const auto body = std::make_shared<fcl::Capsuled>(kBody, 0.1);
  const auto axis = std::make_shared<fcl::Capsuled>(0.0, 0.1);
  const Eigen::Vector3d off(0.1, 0.2, 0.3);
  Eigen::Vector3d point;
  EXPECT_EQ(fclDistance(body, std::make_shared<fcl::Sphered>(10.0), off, &point), -1.0);
  EXPECT_EQ(point, Eigen::Vector3d::Zero());
  EXPECT_EQ(fclDistance(axis, std::make_shared<fcl::Sphered>(10.0), off), -1.0);
  const auto small = std::make_shared<fcl::Sphered>(0.01);
  EXPECT_EQ(fclDistance(body, small, {0.02, 0.0, 0.0}), -1.0);   // 5 mm deep
  EXPECT_EQ(fclDistance(body, small, {0.002, 0.0, 0.0}), -1.0);  // inside the body
  EXPECT_NEAR(fclDistance(body, small, {0.026, 0.0, 0.0}), 0.001, 1e-12);
  EXPECT_EQ(fclDistance(body, std::make_shared<fcl::Boxd>(20.0, 20.0, 20.0), off), -1.0);
  EXPECT_EQ(fclDistance(axis, std::make_shared<fcl::Boxd>(20.0, 20.0, 20.0), off), -1.0);
  EXPECT_EQ(fclDistance(body, std::make_shared<fcl::Boxd>(0.02, 0.02, 0.02), {0.02, 0.0, 0.0}),
            -1.0);
  EXPECT_EQ(fclDistance(body, std::make_shared<fcl::Cylinderd>(10.0, 20.0), off), -1.0);
  const double capsules = fclDistance(body, std::make_shared<fcl::Capsuled>(10.0, 20.0), off);
  EXPECT_NEAR(capsules, std::hypot(0.1, 0.2) - 10.0 - kBody, 1e-9);
}

TEST(CollisionWorld, ObstaclesThatReachTheBackboneOrContainTheArm) {
  Fixture f;
  f.setState(bentState());
  const std::vector<Eigen::Vector3d>& samples = f.world.samplePositions();
  // A 10 m sphere containing the whole arm: the depth from the closest backbone point to its
  // centre, exact for a sphere; a unit normal; reaches the backbone.
  const Eigen::Vector3d centre(0.1, 0.2, 0.3);
  double closest = INFINITY;
  for (std::size_t k = 0; k + 1 < samples.size(); ++k) {
    closest = std::min(closest, segmentDistance(samples[k], samples[k + 1], centre, centre));
  }
  f.world.setObstacles({Obstacle::sphere("huge", 10.0, centre)});
  BodyDistance d = f.world.distance(0);
  EXPECT_TRUE(d.overlapping);
  EXPECT_TRUE(d.reaches_backbone);
  EXPECT_NEAR(d.distance, closest - 10.0 - kBody, 1e-9);
  EXPECT_NEAR(d.normal.norm(), 1.0, 1e-12);
  EXPECT_TRUE(d.body_point.allFinite() && d.obstacle_point.allFinite());
  // A 20 m box and a 10 m cylinder around it: -body_radius (no depth for these shapes).
  Obstacle box;
  box.id = "box";
  box.shape = ObstacleShape::BOX;
  box.dimensions = {20.0, 20.0, 20.0};
  Obstacle cylinder = box;
  cylinder.shape = ObstacleShape::CYLINDER;
  cylinder.dimensions = {10.0, 20.0};
  for (const Obstacle& o : {box, cylinder}) {
    f.world.setObstacles({o});
    d = f.world.distance(0);
    EXPECT_TRUE(d.overlapping) << shapeName(o.shape);
    EXPECT_TRUE(d.reaches_backbone) << shapeName(o.shape);
    EXPECT_EQ(d.distance, -kBody) << shapeName(o.shape);
    EXPECT_NEAR(d.normal.norm(), 1.0, 1e-12);
  }
  // A 5 mm sphere on the backbone, inside the body: reaches it, depth 5 mm + body radius.
  const ChainState& chain = f.chain;
  f.world.setObstacles({Obstacle::sphere("inner", 0.005, chain.position({1, 0.5}))});
  d = f.world.distance(0);
  EXPECT_TRUE(d.reaches_backbone);
  EXPECT_NEAR(d.distance, -0.005 - kBody, 1e-5);
  // Overlapping the body surface but not the backbone, and apart: it does not.
  const Eigen::Vector3d side = chain.pose({1, 0.5}).linear().col(0);
  f.world.setObstacles({Obstacle::sphere("shallow", 0.01, chain.position({1, 0.5}) + 0.02 * side),
                        Obstacle::sphere("apart", 0.01, chain.position({1, 0.5}) + 0.03 * side)});
  d = f.world.distance(0);
  EXPECT_TRUE(d.overlapping);
  EXPECT_FALSE(d.reaches_backbone);
  EXPECT_NEAR(d.distance, 0.02 - 0.01 - kBody, 1e-5);  // to the sampled backbone polyline
  d = f.world.distance(1);
  EXPECT_FALSE(d.overlapping);
  EXPECT_FALSE(d.reaches_backbone);
}

TEST(CollisionWorld, ObjectsAreMovedAndRebuiltOnlyWhenNeeded) {
  Fixture f;
  f.setState(Eigen::VectorXd::Zero(9));
  f.world.setObstacles({Obstacle::sphere("a", 0.01, {0.05, 0.0, 0.1}),
                        Obstacle::sphere("b", 0.01, {0.0, 0.06, 0.3})});
  EXPECT_EQ(f.world.numObstacles(), 2u);
  EXPECT_EQ(f.world.numCapsules(), 30);
  EXPECT_NEAR(f.world.distance(1).distance, 0.06 - 0.01 - kBody, 1e-9);
  // New radius of b (rebuild), new position of a (move).
  f.world.setObstacles({Obstacle::sphere("a", 0.01, {0.07, 0.0, 0.1}),
                        Obstacle::sphere("b", 0.02, {0.0, 0.06, 0.3})});
  EXPECT_NEAR(f.world.distance(0).distance, 0.07 - 0.01 - kBody, 1e-9);
  EXPECT_NEAR(f.world.distance(1).distance, 0.06 - 0.02 - kBody, 1e-9);
  // Body moved: bending pushes the tip away in some direction; distances follow the new pose.
  f.setState(bentState());
  const Eigen::Vector3d tip = f.chain.position(tipOf(2));
  f.world.setObstacles({Obstacle::sphere("a", 0.01, tip + Eigen::Vector3d(0.0, 0.0, 0.05))});
  EXPECT_NEAR(f.world.distance(0).distance, 0.05 - 0.01 - kBody, 1e-6);
  f.world.setObstacles({});
  EXPECT_EQ(f.world.numObstacles(), 0u);
  EXPECT_TRUE(std::isinf(f.world.minClearance()));
}

TEST(CollisionWorld, RejectsBadInputs) {
  const Kinematics kinematics{ManipulatorParameters{}};
  EXPECT_THROW(CollisionWorld(kinematics, 0.0), std::invalid_argument);
  EXPECT_THROW(CollisionWorld(kinematics, std::nan("")), std::invalid_argument);
  CollisionWorld world(kinematics, kBody);
  world.setObstacles({Obstacle::sphere("s", 0.01, Eigen::Vector3d::Zero())});
  EXPECT_THROW(world.distance(0), std::logic_error);
  const ChainState partial(kinematics, Eigen::VectorXd::Zero(6));
  EXPECT_THROW(world.updateBody(partial), std::invalid_argument);
  world.updateBody(ChainState(kinematics, Eigen::VectorXd::Zero(9)));
  EXPECT_THROW(world.distance(1), std::out_of_range);
  EXPECT_THROW(world.setObstacles({Obstacle::sphere("s", -0.01, Eigen::Vector3d::Zero())}),
               std::invalid_argument);
}

TEST(SegmentDistance, MatchesClosedForms) {
  const Eigen::Vector3d o = Eigen::Vector3d::Zero(), x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY(), z = Eigen::Vector3d::UnitZ();
  // Skew segments crossing above each other: the distance of their lines.
  EXPECT_NEAR(segmentDistance(-x, x, 2 * z - y, 2 * z + y), 2.0, 1e-15);
  // Parallel and overlapping, parallel and apart along their direction.
  EXPECT_NEAR(segmentDistance(o, x, y, y + 2 * x), 1.0, 1e-15);
  EXPECT_NEAR(segmentDistance(o, x, 3 * x + y, 4 * x + y), std::sqrt(5.0), 1e-15);
  // End point to interior, and the closest points at two end points.
  EXPECT_NEAR(segmentDistance(o, x, 0.5 * x + y, 0.5 * x + 3 * y), 1.0, 1e-15);
  EXPECT_NEAR(segmentDistance(o, x, 2 * x + z, 2 * x + 5 * z), std::sqrt(2.0), 1e-15);
  // Degenerate segments: point-segment and point-point.
  EXPECT_NEAR(segmentDistance(2 * y, 2 * y, -x, x), 2.0, 1e-15);
  EXPECT_NEAR(segmentDistance(-x, x, 2 * y, 2 * y), 2.0, 1e-15);
  EXPECT_NEAR(segmentDistance(x, x, y, y), std::sqrt(2.0), 1e-15);
  // Against a dense sampling of both segments.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d p0(uni(rng), uni(rng), uni(rng)), p1(uni(rng), uni(rng), uni(rng));
    const Eigen::Vector3d q0(uni(rng), uni(rng), uni(rng)), q1(uni(rng), uni(rng), uni(rng));
    double sampled = INFINITY;
    for (int a = 0; a <= 400; ++a) {
      for (int b = 0; b <= 400; ++b) {
        sampled =
            std::min(sampled, (p0 + (p1 - p0) * (a / 400.0) - q0 - (q1 - q0) * (b / 400.0)).norm());
      }
    }
    const double exact = segmentDistance(p0, p1, q0, q1);
    EXPECT_LE(exact, sampled + 1e-12);
    EXPECT_GE(exact, sampled - 1e-2);  // the sampling is 1/400 of segments up to 3.5 long
  }
}

// A plate that holds the base (Obstacle::touches_base): the capsules within one body radius of
// the base, which touch it in any configuration, are not checked; the rest of the body is.
TEST(CollisionWorld, APlateUnderTheBaseIgnoresTheCapsulesAtTheBase) {
  const Kinematics kin{ManipulatorParameters{}};
  CollisionWorld world(kin, 0.015);
  // Samples every 12 mm: those at 0 and 12 mm start capsules within 15 mm of the base.
  EXPECT_EQ(world.baseCapsules(), 2);
  Obstacle plate;
  plate.id = "plate";
  plate.shape = ObstacleShape::BOX;
  plate.dimensions = {0.6, 0.6, 0.02};
  plate.pose.translation() = Eigen::Vector3d(0.0, 0.0, -0.01);  // top face at z = 0
  world.updateBody(kin.evaluate(Eigen::VectorXd::Zero(9)));
  world.setObstacles({plate});
  EXPECT_LE(world.clearance(0), 0.0);  // the base capsule's cap reaches below z = 0
  plate.touches_base = true;
  world.setObstacles({plate});
  // The straight arm: the lowest capsule checked starts at 24 mm, its cap reaches 9 mm down.
  EXPECT_NEAR(world.clearance(0), 0.024 - 0.015, 5e-4);  // FCL's box-capsule GJK: ~0.2 mm
  // The arm bent over until its middle reaches below the plate's top: a collision again.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  for (int i = 0; i < 3; ++i) q.segment<3>(3 * i) = Eigen::Vector3d(-0.03, 0.015, 0.015);
  world.updateBody(kin.evaluate(q));
  EXPECT_LT(world.clearance(0), 0.0);
  EXPECT_TRUE(std::isfinite(world.distance(0).distance));
}

TEST(CollisionWorld, ABodyGivenByItsSamplesIsTheBodyOfThoseSamples) {
  // The chain's own samples give the chain's distances; the samples shifted 1 cm away from a
  // sphere (another model's body, e.g. a sagging rod) give 1 cm more.
  Fixture f;
  f.setState(bentState());
  const std::vector<Obstacle> sphere = {Obstacle::sphere("s", 0.01, {0.05, 0.01, 0.18})};
  f.world.setObstacles(sphere);
  const BodyDistance from_chain = f.world.distance(0);
  std::vector<Eigen::Vector3d> samples;
  for (const BackbonePoint& p : f.world.samplePoints()) samples.push_back(f.chain.position(p));
  CollisionWorld given(f.kinematics, kBody);
  given.setObstacles(sphere);
  given.updateBody(samples);
  EXPECT_DOUBLE_EQ(given.distance(0).distance, from_chain.distance);
  EXPECT_EQ(given.distance(0).backbone_point.segment, from_chain.backbone_point.segment);
  EXPECT_DOUBLE_EQ(given.distance(0).backbone_point.fraction, from_chain.backbone_point.fraction);
  for (Eigen::Vector3d& p : samples) p.x() -= 0.01;
  given.updateBody(samples);
  EXPECT_GT(given.distance(0).distance, from_chain.distance + 0.009);
  EXPECT_LT(given.distance(0).distance, from_chain.distance + 0.0101);
  // The wrong number of samples, or one not finite, is refused.
  samples.pop_back();
  EXPECT_THROW(given.updateBody(samples), std::invalid_argument);
  samples.push_back(Eigen::Vector3d(0.0, std::nan(""), 0.3));
  EXPECT_THROW(given.updateBody(samples), std::invalid_argument);
}

TEST(CollisionWorld, TheLowerBoundNeverExceedsTheDistanceAndIsTightFarAway) {
  Fixture f;
  f.setState(bentState());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> coordinate(-0.6, 0.6), size(0.005, 0.08);
  std::vector<Obstacle> obstacles;
  for (int i = 0; i < 200; ++i) {
    Obstacle o;
    o.id = "o" + std::to_string(i);
    o.shape = static_cast<ObstacleShape>(i % 4);
    o.dimensions = o.shape == ObstacleShape::SPHERE ? std::vector<double>{size(rng)}
                   : o.shape == ObstacleShape::BOX
                       ? std::vector<double>{size(rng), size(rng), size(rng)}
                       : std::vector<double>{size(rng), size(rng)};
    o.pose.linear() = Eigen::AngleAxisd(coordinate(rng) * 5.0, Eigen::Vector3d(1.0, 2.0, 3.0)
                                                                   .normalized())
                          .toRotationMatrix();
    o.pose.translation() = Eigen::Vector3d(coordinate(rng), coordinate(rng), coordinate(rng) + 0.3);
    obstacles.push_back(o);
  }
  f.world.setObstacles(obstacles);
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const double exact = f.world.distance(i).distance;
    const double bound = f.world.distanceLowerBound(i);
    EXPECT_LE(bound, exact + 1e-12) << obstacles[i].id;
  }
  // A sphere straight above the tip: its bounding sphere is the sphere, and the tip segment's
  // box ends at the tip, so the bound is exact there.
  const Eigen::Vector3d tip = f.chain.position(tipOf(2));
  const Eigen::Vector3d above = tip + Eigen::Vector3d(0.0, 0.0, 0.5);
  f.world.setObstacles({Obstacle::sphere("far", 0.01, above)});
  EXPECT_GT(f.world.distanceLowerBound(0), 0.5 - 0.01 - kBody - 0.05);
  EXPECT_THROW(f.world.distanceLowerBound(1), std::out_of_range);
}

TEST(CollisionWorld, ASpheresClearanceInClosedFormIsItsDistance) {
  // Separated, overlapping the body and reaching the backbone: the closed form of clearance()
  // agrees with distance() (FCL, and the axis on overlap) to rounding.
  Fixture f;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> tendon(-0.02, 0.02), offset(-0.08, 0.08);
  std::uniform_real_distribution<double> radius(0.003, 0.05);
  int overlapping = 0, reaching = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::VectorXd q(9);
    for (int c = 0; c < 9; ++c) q[c] = tendon(rng);
    f.setState(q);
    const Eigen::Vector3d near = f.chain.position(BackbonePoint{trial % 3, 0.5});
    const Eigen::Vector3d centre = near + Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
    f.world.setObstacles({Obstacle::sphere("s", radius(rng), centre)});
    const BodyDistance exact = f.world.distance(0);
    overlapping += exact.overlapping;
    reaching += exact.reaches_backbone;
    EXPECT_NEAR(f.world.clearance(0), exact.distance, 1e-12) << "trial " << trial;
  }
  EXPECT_GT(overlapping, 20);
  EXPECT_GT(reaching, 5);
}

TEST(CollisionWorld, ABadObstacleLeavesTheHeldOnesInPlace) {
  Fixture f;
  f.setState(Eigen::VectorXd::Zero(9));
  f.world.setObstacles({Obstacle::sphere("a", 0.01, {0.05, 0.0, 0.1})});
  Obstacle bad = Obstacle::sphere("b", 0.01, {0.0, 0.06, 0.3});
  bad.linear_velocity.x() = std::nan("");
  // The first equals the one held (not checked again), the second is not valid.
  EXPECT_THROW(f.world.setObstacles({Obstacle::sphere("a", 0.01, {0.05, 0.0, 0.1}), bad}),
               std::invalid_argument);
  EXPECT_EQ(f.world.numObstacles(), 1u);
  EXPECT_NEAR(f.world.distance(0).distance, 0.05 - 0.01 - kBody, 1e-9);
  // Held and unchanged apart from a bad field: checked again, refused.
  Obstacle changed = Obstacle::sphere("a", 0.01, {0.05, 0.0, 0.1});
  changed.reference_time = std::nan("");
  EXPECT_THROW(f.world.setObstacles({changed}), std::invalid_argument);
}
