// Point-to-plane ICP on a synthetic asymmetric bone (an ellipsoid with a condyle bump) moved by a known
// rigid transform: the transform is recovered from a different tessellation with noise, from principal-
// axes starts; failures name the bone.
#include "rig/rigid_registration.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "support/test_support.h"
#include "surface/voxel_surface.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
constexpr double pi = 3.14159265358979323846;

// A closed UV-sphere mesh deformed into a long bone: semi-axes (20, 5, 3.5) mm with a bump toward d0.
TriMesh bone_mesh(int nlat, int nlon) {
  TriMesh m;
  const dvec3 a(20.0, 5.0, 3.5), d0 = glm::normalize(dvec3(1.0, 0.6, 0.3));
  auto pos = [&](double th, double ph) {
    const dvec3 d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    const dvec3 dd = glm::normalize(d * dvec3(1.0, 1.0, 1.0));
    const double bump = 1.0 + 0.35 * std::exp(-glm::dot(dd - d0, dd - d0) / 0.15);
    return dvec3(d.z * a.x, d.x * a.y, d.y * a.z) * bump;
  };
  m.vertices.push_back(pos(0.0, 0.0));
  for (int i = 1; i < nlat; ++i)
    for (int j = 0; j < nlon; ++j) m.vertices.push_back(pos(pi * i / nlat, 2 * pi * j / nlon));
  m.vertices.push_back(pos(pi, 0.0));
  const int south = static_cast<int>(m.vertices.size()) - 1;
  auto v = [&](int i, int j) { return 1 + (i - 1) * nlon + (j % nlon); };
  for (int j = 0; j < nlon; ++j) m.triangles.push_back({0, v(1, j), v(1, j + 1)});
  for (int i = 1; i < nlat - 1; ++i)
    for (int j = 0; j < nlon; ++j) {
      m.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      m.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  for (int j = 0; j < nlon; ++j) m.triangles.push_back({south, v(nlat - 1, j + 1), v(nlat - 1, j)});
  return m;
}

TriMesh moved(TriMesh m, const RigidTransform& t) {
  for (auto& p : m.vertices) p = t.apply(p);
  return m;
}

std::vector<dvec3> noisy_vertices(const TriMesh& m, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  std::vector<dvec3> p;
  for (const auto& v : m.vertices) p.push_back(v + dvec3(g(rng), g(rng), g(rng)));
  return p;
}

const RigidTransform truth{axis_angle_rotation(dvec3(0.3, 1.0, 0.5), 70.0 * pi / 180.0), dvec3(15.0, -8.0, 30.0)};

TEST(RigidRegistration, RecoversAKnownTransformFromPrincipalAxesStarts) {
  const TriMesh target = moved(bone_mesh(60, 90), truth);
  const auto source = noisy_vertices(bone_mesh(41, 67), 0.05, 1);  // another tessellation
  RigidRegistrationOptions o;
  o.bone = "humerus_left";
  const RigidRegistrationResult r = register_rigid(source, target, o);
  EXPECT_TRUE(r.converged);
  const double rot_err = rotation_angle_deg(glm::transpose(truth.rotation) * r.transform.rotation);
  const dvec3 probe(20.0, 0.0, 0.0);  // the bone's distal end
  const double end_err = glm::length(r.transform.apply(probe) - truth.apply(probe));
  EXPECT_LT(rot_err, 0.1);
  EXPECT_LT(end_err, 0.05);
  EXPECT_NEAR(r.rotation_deg, 70.0, 0.1);
  EXPECT_LT(r.rms_mm, 0.1);
  EXPECT_GT(r.overlap_fraction, 0.99);
  EXPECT_GT(r.start, 0);  // 70 deg away: a principal-axes start, not the identity
  EXPECT_GT(r.rotation_sd_deg, 0.0);
  EXPECT_LT(rot_err, 5.0 * r.rotation_sd_deg + 0.01);
  std::printf("ICP: %d points, %d rounds, %.1f ms, rotation error %.4f deg (sd %.4f), end error %.4f mm, RMS %.3f mm\n",
              r.points_used, r.iterations, r.solve_ms, rot_err, r.rotation_sd_deg, end_err, r.rms_mm);
}

TEST(RigidRegistration, StartsFromTheGivenTransform) {
  const TriMesh target = moved(bone_mesh(50, 70), truth);
  const auto source = noisy_vertices(bone_mesh(37, 53), 0.05, 2);
  RigidTransform guess = truth;
  guess.rotation = axis_angle_rotation(dvec3(1, 0, 0), 8.0 * pi / 180.0) * guess.rotation;
  guess.translation += dvec3(1.5, -1.0, 0.5);
  const RigidRegistrationResult r = register_rigid(source, target, {}, guess);
  EXPECT_EQ(r.start, 0);
  EXPECT_LT(rotation_angle_deg(glm::transpose(truth.rotation) * r.transform.rotation), 0.1);
  EXPECT_LT(glm::length(r.transform.translation - truth.translation), 0.1);
  // A guard against a hang or an accidental O(n^2), not a benchmark: measured 36 ms with a start, so 1 s (over 25x)
  // leaves room for a loaded shared machine.
  EXPECT_LT(r.solve_ms, ivorybill::testing::time_limit(1000.0));
}

TEST(RigidRegistration, FailuresNameTheBone) {
  const TriMesh target = moved(bone_mesh(40, 60), truth);
  RigidRegistrationOptions o;
  o.bone = "ulna_right";
  // Points of a different, much larger shape cannot be brought onto the bone.
  std::vector<dvec3> ball;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < 2000; ++i) ball.push_back(60.0 * glm::normalize(dvec3(g(rng), g(rng), g(rng))));
  try {
    register_rigid(ball, target, o);
    FAIL() << "no error";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("ulna_right: rigid registration"), std::string::npos) << e.what();
    std::printf("%s\n", e.what());
  }
  o.max_iterations = 2;
  o.start_rounds = 1;
  try {
    register_rigid(noisy_vertices(bone_mesh(30, 40), 0.05, 4), target, o);
    FAIL() << "no error";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("did not converge"), std::string::npos) << e.what();
  }
  EXPECT_THROW(register_rigid(std::vector<dvec3>(5, dvec3(0.0)), target, o), InvalidInputError);
  EXPECT_THROW(register_rigid(ball, TriMesh{}, o), InvalidInputError);
}

// A body of revolution (an ellipsoid with equal minor axes, no bump): its spin about the long axis is free,
// so the rotation tolerance may never be met; the displacement tolerance settles it, and the axis and the
// ends are recovered whatever the spin.
TEST(RigidRegistration, ABodyOfRevolutionConvergesOnTheDisplacementTolerance) {
  auto rod = [](int nlat, int nlon) {
    TriMesh m = bone_mesh(nlat, nlon);
    // Re-make the vertices on a spheroid of semi-axes (20, 4, 4) along x.
    for (auto& v : m.vertices) {
      const dvec3 d = glm::normalize(v / dvec3(20.0, 5.0, 3.5));
      v = d * dvec3(20.0, 4.0, 4.0);
    }
    return m;
  };
  const TriMesh target = moved(rod(60, 90), truth);
  const auto source = noisy_vertices(rod(41, 67), 0.05, 5);
  RigidRegistrationOptions o;
  o.bone = "radius_left";
  o.convergence_displacement_mm = 0.01;
  const RigidRegistrationResult r = register_rigid(source, target, o);
  EXPECT_TRUE(r.converged);
  // The ends (on the axis) land where they belong, up to the end-for-end flip a spheroid cannot tell.
  const dvec3 a(20.0, 0.0, 0.0), b(-20.0, 0.0, 0.0);
  const double direct =
      std::max(glm::length(r.transform.apply(a) - truth.apply(a)), glm::length(r.transform.apply(b) - truth.apply(b)));
  const double flipped =
      std::max(glm::length(r.transform.apply(a) - truth.apply(b)), glm::length(r.transform.apply(b) - truth.apply(a)));
  EXPECT_LT(std::min(direct, flipped), 0.2);
  EXPECT_LT(r.rms_mm, 0.1);
  std::printf("spheroid: %d rounds, end error %.3f mm, spin sd %.2f deg\n", r.iterations, std::min(direct, flipped),
              r.rotation_sd_deg);
}

// Every start run to convergence: the same answer as the default two-start search on an asymmetric bone,
// and the start kept is a principal-axes one.
TEST(RigidRegistration, ConvergingEveryStartKeepsTheBestFit) {
  const TriMesh target = moved(bone_mesh(60, 90), truth);
  const auto source = noisy_vertices(bone_mesh(41, 67), 0.05, 6);
  RigidRegistrationOptions o;
  o.converge_every_start = true;
  o.starts_kept = 5;
  const RigidRegistrationResult r = register_rigid(source, target, o);
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.start, 0);
  EXPECT_LT(rotation_angle_deg(glm::transpose(truth.rotation) * r.transform.rotation), 0.1);
  const dvec3 probe(20.0, 0.0, 0.0);
  EXPECT_LT(glm::length(r.transform.apply(probe) - truth.apply(probe)), 0.05);
  RigidRegistrationOptions bad;
  bad.starts_kept = 0;
  EXPECT_THROW(register_rigid(source, target, bad), ConfigError);
  bad.starts_kept = 2;
  bad.convergence_displacement_mm = -1.0;
  EXPECT_THROW(register_rigid(source, target, bad), ConfigError);
}

// The bone of bone_mesh as voxels of 1 mm on a grid offset by `offset` (mm), moved by `motion`: the voxel-face
// surface two CT scans of one bone give.
TriMesh voxel_bone(const RigidTransform& motion, const dvec3& offset) {
  ImageGeometry g;
  g.dims = {70, 70, 70};
  g.origin = motion.translation - dvec3(35.0) + offset;
  const RigidTransform back = motion.inverse();
  const dvec3 a(20.0, 5.0, 3.5), bump = 17.0 * glm::normalize(dvec3(1.0, 0.25, 0.12));
  return surface::voxel_set_surface(g, {0, 0, 0}, {69, 69, 69},
                                    [&](std::int64_t i, std::int64_t j, std::int64_t k, std::size_t) {
                                      const dvec3 p = back.apply(g.index_to_physical(dvec3(i, j, k)));
                                      return glm::dot(p / a, p / a) <= 1.0 || glm::length(p - bump) <= 4.0;
                                    });
}

// On voxel-face surfaces the rounds that stop on the displacement tolerance stop wherever their path reached, so two
// starts a few degrees apart end apart; polished on the distance field both reach the cost's minimum.
TEST(RigidRegistration, PolishingOnTheFieldReachesTheSameMinimumFromDifferentStarts) {
  const TriMesh target = voxel_bone(truth, dvec3(0.0));
  const std::vector<dvec3> source = voxel_bone(RigidTransform{}, dvec3(0.31, 0.47, 0.23)).vertices;
  const dvec3 ends[2] = {{20.0, 0.0, 0.0}, {-20.0, 0.0, 0.0}};
  auto start = [&](const dvec3& axis) {
    RigidTransform g = truth;
    g.rotation = axis_angle_rotation(axis, 4.0 * pi / 180.0) * g.rotation;
    g.translation += 0.8 * axis;
    return g;
  };
  auto apart = [&](const RigidRegistrationResult& a, const RigidRegistrationResult& b) {
    double d = 0.0;
    for (const dvec3& e : ends) d = std::max(d, glm::length(a.transform.apply(e) - b.transform.apply(e)));
    return d;
  };
  RigidRegistrationOptions o;
  o.convergence_displacement_mm = 0.05;
  const auto x = register_rigid(source, target, o, start({1, 0, 0}));
  const auto y = register_rigid(source, target, o, start({0, 0.6, 0.8}));
  o.polish_on_field = true;
  const auto px = register_rigid(source, target, o, start({1, 0, 0}));
  const auto py = register_rigid(source, target, o, start({0, 0.6, 0.8}));
  double err = 0.0;
  for (const dvec3& e : ends) err = std::max(err, glm::length(px.transform.apply(e) - truth.apply(e)));
  std::printf("ends apart: rounds only %.4f mm, polished %.5f mm; polished end error %.4f mm\n", apart(x, y),
              apart(px, py), err);
  EXPECT_GT(apart(x, y), 0.02);
  EXPECT_LT(apart(px, py), 0.1 * apart(x, y));
  EXPECT_LT(err, 0.3);
}

// The linearised rounds (Gauss-Newton/IRLS on the 6x6 normal equations) reach the same minimum as a Ceres
// solve in every round: on a noisy bone (0.15 mm noise, 5 % of the points pushed 1.5-3 mm off the
// surface for the robust loss to discount), both run from the principal-axes starts agree within 0.03 deg
// (a third of the rotation sd, 0.1 deg: measured 0.011 deg, about the long axis) and 0.005 mm at the
// bone's ends (measured 0.0003 mm), and both recover the truth.
TEST(RigidRegistration, LinearisedRoundsConvergeToTheCeresTransform) {
  const TriMesh target = moved(bone_mesh(60, 90), truth);
  auto source = noisy_vertices(bone_mesh(41, 67), 0.15, 7);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(1.5, 3.0);
  for (std::size_t i = 0; i < source.size(); i += 20) source[i] *= 1.0 + u(rng) / glm::length(source[i]);
  RigidRegistrationOptions o;
  RigidRegistrationOptions c = o;
  c.linearised_rounds = false;
  c.coarse_points = 0;
  c.prune_start_ratio = 0.0;
  const RigidRegistrationResult a = register_rigid(source, target, o);
  const RigidRegistrationResult b = register_rigid(source, target, c);
  EXPECT_EQ(a.start, b.start);
  const double dr = rotation_angle_deg(glm::transpose(a.transform.rotation) * b.transform.rotation);
  double dend = 0.0, err = 0.0;
  for (const dvec3 probe : {dvec3(20.0, 0.0, 0.0), dvec3(-20.0, 0.0, 0.0)}) {
    dend = std::max(dend, glm::length(a.transform.apply(probe) - b.transform.apply(probe)));
    err = std::max(err, glm::length(a.transform.apply(probe) - truth.apply(probe)));
  }
  EXPECT_LT(dr, 0.03);
  EXPECT_LT(dr, 0.35 * b.rotation_sd_deg);
  EXPECT_LT(dend, 0.005);
  EXPECT_LT(err, 0.1);
  EXPECT_NEAR(a.rms_mm, b.rms_mm, 1e-3);
  EXPECT_NEAR(a.rotation_sd_deg, b.rotation_sd_deg, 0.05 * b.rotation_sd_deg);
  std::printf(
      "linearised vs Ceres rounds: %.2g deg (sd %.3g), %.2g mm at the ends apart; %d vs %d rounds in all; "
      "error %.3f mm; %.1f vs %.1f ms\n",
      dr, b.rotation_sd_deg, dend, a.rounds_total, b.rounds_total, err, a.solve_ms, b.solve_ms);
}

// The start-pruning rule, and what it does: on the asymmetric bone the principal-axes starts a half turn
// off match far worse than the right one after a round and are dropped, and the answer is the one every
// start run to start_rounds gives.
TEST(RigidRegistration, HopelessStartsArePruned) {
  RigidRegistrationOptions o;  // ratio 4, Cauchy 0.5 mm: floor 0.25 mm^2
  EXPECT_TRUE(start_is_hopeless(4.1, 1.0, o));
  EXPECT_FALSE(start_is_hopeless(3.9, 1.0, o));
  EXPECT_FALSE(start_is_hopeless(0.2, 0.01, o));  // below the loss scale squared: every start matches well
  EXPECT_TRUE(start_is_hopeless(0.3, 0.01, o));
  RigidRegistrationOptions off = o;
  off.prune_start_ratio = 0.0;
  EXPECT_FALSE(start_is_hopeless(100.0, 0.01, off));

  const TriMesh target = moved(bone_mesh(60, 90), truth);
  const auto source = noisy_vertices(bone_mesh(41, 67), 0.05, 9);
  o.starts_kept = 5;
  o.start_rounds = 10;
  off.starts_kept = 5;
  off.start_rounds = 10;
  o.loss.scale_mm = off.loss.scale_mm = 0.1;  // floor 0.01 mm^2: the half-turn starts match within 0.25 mm
  const RigidRegistrationResult a = register_rigid(source, target, o);
  const RigidRegistrationResult b = register_rigid(source, target, off);
  // Of the five, the three half-turn alternatives (the identity, 30 mm away, has no pairs and drops out).
  EXPECT_EQ(a.starts_pruned, 3);
  EXPECT_EQ(b.starts_pruned, 0);
  EXPECT_LT(a.rounds_total, b.rounds_total);
  EXPECT_EQ(a.start, b.start);
  EXPECT_LT(rotation_angle_deg(glm::transpose(a.transform.rotation) * b.transform.rotation), 0.01);
  EXPECT_LT(glm::length(a.transform.translation - b.transform.translation), 0.01);
  std::printf("pruning: %d of 5 starts dropped, %d rounds in all (%d without)\n", a.starts_pruned, a.rounds_total,
              b.rounds_total);
  RigidRegistrationOptions bad;
  bad.prune_start_ratio = 0.5;
  EXPECT_THROW(register_rigid(source, target, bad), ConfigError);
  bad.prune_start_ratio = 4.0;
  bad.coarse_points = 5;
  EXPECT_THROW(register_rigid(source, target, bad), ConfigError);
}

}  // namespace
}  // namespace ivorybill::rig
