// SCoRE and SARA on synthetic bone poses of known joint centre / hinge axis, the two-pose degeneracy,
// and inverse-covariance combination of geometric and functional estimates.
#include "rig/functional_joints.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "rig/sphere_fit.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;
constexpr double pi = 3.14159265358979323846;

glm::dmat3 random_rotation(std::mt19937& rng, double max_deg) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.3, 1.0);
  return axis_angle_rotation(dvec3(g(rng), g(rng), g(rng)), u(rng) * max_deg * pi / 180.0);
}

// Poses of a ball joint at `centre` (reference pose 0 = identity for both bones: the reference scan's
// frame): the parent moves rigidly, the child rotates about the joint; translations get N(0, sigma).
void ball_joint_poses(const dvec3& centre, int poses, double sigma, unsigned seed, std::vector<RigidTransform>& a,
                      std::vector<RigidTransform>& b) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  a = {RigidTransform{}};
  b = {RigidTransform{}};
  for (int k = 1; k < poses; ++k) {
    RigidTransform ta{random_rotation(rng, 20.0), dvec3(5.0 * k, -3.0, 2.0 * k)};
    const glm::dmat3 rb = ta.rotation * random_rotation(rng, 60.0);
    // Child pose: its frame point `centre` lands where the parent's does.
    RigidTransform tb{rb, ta.apply(centre) - rb * centre};
    ta.translation += dvec3(g(rng), g(rng), g(rng));
    tb.translation += dvec3(g(rng), g(rng), g(rng));
    a.push_back(ta);
    b.push_back(tb);
  }
}

TEST(Score, RecoversTheCentreFromThreeOrMorePoses) {
  const dvec3 c(30.0, -15.0, 120.0);
  std::vector<RigidTransform> a, b;
  ball_joint_poses(c, 4, 0.0, 1, a, b);
  FunctionalJointOptions o;
  o.joint = "shoulder_left";
  const ScoreResult exact = score_centre(a, b, o);
  ASSERT_TRUE(exact.estimate.identifiable) << exact.estimate.reason;
  EXPECT_LT(glm::length(exact.estimate.centre - c), 1e-9);
  EXPECT_LT(exact.rms_mm, 1e-9);
  EXPECT_FALSE(exact.line_only);

  // With noise: error consistent with the reported sd over seeds.
  double e2 = 0.0, s2 = 0.0;
  const int seeds = 40;
  for (int s = 0; s < seeds; ++s) {
    ball_joint_poses(c, 5, 0.1, 10 + s, a, b);
    const ScoreResult r = score_centre(a, b, o);
    ASSERT_TRUE(r.estimate.identifiable) << r.estimate.reason;
    e2 += std::pow(glm::length(r.estimate.centre - c), 2);
    s2 += std::pow(r.estimate.sd_mm(), 2);
  }
  const double ratio = std::sqrt(e2 / seeds) / std::sqrt(s2 / seeds);
  EXPECT_GT(ratio, 0.3);
  EXPECT_LT(ratio, 3.0);
  EXPECT_LT(std::sqrt(e2 / seeds), 0.5);  // 0.14 mm per equation, rotations of 20-60 deg
  std::printf("SCoRE, 5 poses, 0.1 mm pose noise: rms error %.3f mm, error / sd = %.2f\n", std::sqrt(e2 / seeds),
              ratio);
}

TEST(Score, TwoPosesGiveALineNotAPoint) {
  const dvec3 c(30.0, -15.0, 120.0);
  std::vector<RigidTransform> a, b;
  ball_joint_poses(c, 2, 0.0, 2, a, b);
  FunctionalJointOptions o;
  o.joint = "elbow_left";
  o.prior = c + dvec3(1.0, 2.0, -1.5);  // e.g. the geometric fit
  o.pose_sd_mm = 0.1;
  const ScoreResult r = score_centre(a, b, o);
  EXPECT_FALSE(r.estimate.identifiable);
  EXPECT_TRUE(r.line_only);
  EXPECT_NE(r.estimate.reason.find("line"), std::string::npos) << r.estimate.reason;
  // The true centre lies on the reported line, and the point is the line's closest to the prior.
  const dvec3 d = r.line_direction, p = r.estimate.centre;
  EXPECT_NEAR(glm::length(d), 1.0, 1e-12);
  EXPECT_LT(glm::length(glm::cross(c - p, d)), 1e-6);
  EXPECT_NEAR(glm::dot(*o.prior - p, d), 0.0, 1e-6);
  // The line's direction is the relative rotation axis (in the reference frame, pose 0 = identity).
  const glm::dmat3 rel = glm::transpose(a[1].rotation) * b[1].rotation;
  const dvec3 w(rel[1][2] - rel[2][1], rel[2][0] - rel[0][2], rel[0][1] - rel[1][0]);
  EXPECT_GT(std::abs(glm::dot(glm::normalize(w), d)), 1.0 - 1e-9);
  // Along the line: unidentified; across: the pose sd scale.
  EXPECT_GT(glm::dot(d, r.estimate.covariance * d), 0.5 * unidentified_variance_mm2);
  EXPECT_THROW(r.estimate.throw_if_unidentifiable(), SolverError);
}

TEST(Score, RejectsTooLittleMotionAndBadInput) {
  std::vector<RigidTransform> a(3), b(3);
  b[1].rotation = axis_angle_rotation(dvec3(0, 0, 1), 1.0 * pi / 180.0);
  FunctionalJointOptions o;
  o.joint = "wrist_right";
  const ScoreResult r = score_centre(a, b, o);
  EXPECT_FALSE(r.estimate.identifiable);
  EXPECT_NE(r.estimate.reason.find("rotate at most 1.00 deg"), std::string::npos) << r.estimate.reason;
  try {
    score_centre(std::vector<RigidTransform>(3), std::vector<RigidTransform>(2), o);
    FAIL();
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("wrist_right: SCoRE"), std::string::npos) << e.what();
  }
  EXPECT_THROW(score_centre(std::vector<RigidTransform>(1), std::vector<RigidTransform>(1), o), InvalidInputError);
  std::vector<RigidTransform> bad(2);
  bad[1].rotation = glm::dmat3(2.0);
  EXPECT_THROW(score_centre(bad, std::vector<RigidTransform>(2), o), InvalidInputError);
}

TEST(Sara, RecoversAHingeAxis) {
  const dvec3 p0(10.0, 20.0, 30.0), axis = glm::normalize(dvec3(0.2, 0.9, -0.3));
  std::vector<RigidTransform> a = {RigidTransform{}}, b = {RigidTransform{}};
  std::mt19937 rng(5);
  for (int k = 1; k < 5; ++k) {
    const RigidTransform ta{random_rotation(rng, 25.0), dvec3(k, 2.0 * k, -k)};
    const glm::dmat3 rb = ta.rotation * axis_angle_rotation(axis, (20.0 * k) * pi / 180.0);
    a.push_back(ta);
    b.push_back({rb, ta.apply(p0) - rb * p0});
  }
  FunctionalJointOptions o;
  o.joint = "elbow_left";
  o.prior = p0 + 3.0 * axis + dvec3(0.5, 0.0, 0.0);
  const SaraResult r = sara_axis(a, b, o);
  ASSERT_TRUE(r.identifiable) << r.reason;
  EXPECT_GT(std::abs(glm::dot(r.axis, axis)), 1.0 - 1e-9);
  EXPECT_LT(glm::length(glm::cross(r.point - p0, axis)), 1e-6);
  EXPECT_LT(r.hinge_ratio, 1e-6);
  EXPECT_LT(r.axis_spread_deg, 1e-4);
  // SCoRE on the same hinge motion sees only a line.
  const ScoreResult s = score_centre(a, b, o);
  EXPECT_TRUE(s.line_only);
  EXPECT_NE(s.estimate.reason.find("coaxial"), std::string::npos) << s.estimate.reason;
  // A ball joint's motion has no fixed axis.
  std::vector<RigidTransform> ba, bb;
  ball_joint_poses(p0, 5, 0.0, 3, ba, bb);
  const SaraResult nb = sara_axis(ba, bb, o);
  EXPECT_FALSE(nb.identifiable);
  EXPECT_NE(nb.reason.find("not a hinge"), std::string::npos) << nb.reason;
}

TEST(CombineEstimates, WeighsByInformationAndUsesALineAcrossItsAxis) {
  CentreEstimate geo;
  geo.joint = "shoulder_left";
  geo.method = "sphere";
  geo.identifiable = true;
  geo.centre = dvec3(0.1, 0.0, 0.0);
  geo.covariance = glm::dmat3(0.01);  // sd 0.1 mm
  CentreEstimate line;
  line.method = "score";
  line.centre = dvec3(0.0, 0.0, 5.0);  // on the z line through the origin
  line.covariance = glm::dmat3(0.0001);
  line.covariance[2][2] = unidentified_variance_mm2;  // z undetermined
  const CombinedEstimate c = combine_estimates({geo, line});
  ASSERT_TRUE(c.estimate.identifiable) << c.estimate.reason;
  // x, y: mostly the line (100x the information); z: the sphere alone.
  EXPECT_NEAR(c.estimate.centre.x, 0.1 / 101.0, 1e-9);
  EXPECT_NEAR(c.estimate.centre.y, 0.0, 1e-12);
  EXPECT_NEAR(c.estimate.centre.z, 0.0, 1e-9);
  EXPECT_NEAR(c.estimate.covariance[2][2], 0.01, 1e-9);
  EXPECT_NEAR(c.estimate.covariance[0][0], 1.0 / 10100.0, 1e-9);
  EXPECT_TRUE(c.consistent);
  EXPECT_EQ(c.dof, 2);
  EXPECT_EQ(c.estimate.joint, "shoulder_left");
  EXPECT_DOUBLE_EQ(c.covariance_scale, 1.0);
  // Far apart: inconsistent, and the combined covariance says so: scaled by chi2 / dof (Birge).
  geo.centre = dvec3(2.0, 0.0, 0.0);
  const CombinedEstimate far = combine_estimates({geo, line});
  EXPECT_FALSE(far.consistent);
  EXPECT_NEAR(far.covariance_scale, far.chi2 / far.dof, 1e-12);
  EXPECT_GT(far.covariance_scale, 100.0);  // x: 2 mm between them, sd 0.1 and 0.01 mm
  EXPECT_NEAR(far.estimate.covariance[2][2], 0.01 * far.covariance_scale, 1e-9);
  EXPECT_NEAR(far.estimate.covariance[0][0], far.covariance_scale / 10100.0, 1e-9);
  // Two lines along the same axis determine no point.
  const CombinedEstimate two = combine_estimates({line, line});
  EXPECT_FALSE(two.estimate.identifiable);
  EXPECT_NE(two.estimate.reason.find("2 of 3"), std::string::npos) << two.estimate.reason;
}

// The two-scan case end to end: a geometric sphere fit of the head, SCoRE over the two poses (a line,
// given the sphere centre as prior) and their combination, which is tighter across the line.
TEST(CombineEstimates, SphereFitAndTwoPoseScore) {
  const dvec3 c(30.0, -15.0, 120.0);
  std::mt19937 rng(21);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<dvec3> head;
  for (int i = 0; i < 1500; ++i) {
    dvec3 d = glm::normalize(dvec3(g(rng), g(rng), std::abs(g(rng)) + 0.8));  // a cap around +z
    head.push_back(c + (5.0 + 0.15 * g(rng)) * d);
  }
  SphereFitOptions so;
  so.joint = "shoulder_left";
  const SphereFitResult sphere = fit_sphere(head, so);
  ASSERT_TRUE(sphere.identifiable()) << sphere.estimate.reason;
  std::vector<RigidTransform> a, b;
  ball_joint_poses(c, 2, 0.02, 4, a, b);
  FunctionalJointOptions fo;
  fo.joint = "shoulder_left";
  fo.prior = sphere.centre();
  fo.pose_sd_mm = 0.03;
  const ScoreResult score = score_centre(a, b, fo);
  ASSERT_TRUE(score.line_only);
  const CombinedEstimate both = combine_estimates({sphere.estimate, score.estimate});
  ASSERT_TRUE(both.estimate.identifiable) << both.estimate.reason;
  EXPECT_TRUE(both.consistent);
  EXPECT_LT(glm::length(both.estimate.centre - c), 3.0 * both.estimate.sd_mm());
  // Across the line the combination is at least as tight as the sphere; along it, the sphere's.
  const dvec3 d = score.line_direction;
  dvec3 across = glm::normalize(glm::cross(d, dvec3(1.0, 0.0, 0.0)));
  EXPECT_LT(glm::dot(across, both.estimate.covariance * across), glm::dot(across, sphere.estimate.covariance * across));
  EXPECT_NEAR(glm::dot(d, both.estimate.covariance * d), glm::dot(d, sphere.estimate.covariance * d),
              0.05 * glm::dot(d, sphere.estimate.covariance * d) + 1e-6);
  std::printf("sphere error %.3f mm (sd %.3f), combined error %.3f mm (sd %.3f)\n", glm::length(sphere.centre() - c),
              sphere.estimate.sd_mm(), glm::length(both.estimate.centre - c), both.estimate.sd_mm());
}

}  // namespace
}  // namespace ivorybill::rig
