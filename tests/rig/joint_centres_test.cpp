// Geometric joint centres on two-bone joints built in code with known answers: a ball (a head of known
// centre in a cup) and a hinge (a condyle cylinder of known axis on a flat facet), plus the reasons given
// when bones are missing or not in contact.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include <gtest/gtest.h>

#include "core/error.h"
#include "rig/articular_patches.h"
#include "rig/joint_centres.h"

namespace ivorybill::rig {
namespace {

using Inside = std::function<int(const glm::dvec3&)>;  // label (0 = none) of a point, mm LPS

// A 0.5 mm grid of `n` voxels a side centred near the origin (moved by `shift`, mm), labelled by `f`; bones named in
// label order.
BoneSeparationResult make_separation(const Inside& f, const std::vector<std::string>& names, int n = 64, double h = 0.5,
                                     const glm::dvec3& shift = glm::dvec3(0.0)) {
  BoneSeparationResult r;
  ImageGeometry& g = r.labels.geometry;
  g.dims = {n, n, n};
  g.spacing = glm::dvec3(h);
  g.origin = glm::dvec3(-0.5 * h * (n - 1)) + shift;
  r.labels.voxels.assign(static_cast<std::size_t>(g.voxel_count()), 0);
  for (std::int64_t k = 0; k < n; ++k)
    for (std::int64_t j = 0; j < n; ++j)
      for (std::int64_t i = 0; i < n; ++i)
        r.labels.at(i, j, k) = static_cast<std::uint8_t>(f(g.index_to_physical(glm::dvec3(i, j, k))));
  for (std::size_t i = 0; i < names.size(); ++i) {
    SeparatedBone b;
    b.label = static_cast<std::uint8_t>(i + 1);
    b.name = names[i];
    r.bones.push_back(b);
  }
  return r;
}

// Ball: head of radius 5 mm at c (off the grid) with a shaft along +x; a cup (shell 6.5-8 mm) over the
// directions within 65 deg of -x.
const glm::dvec3 ball_centre(0.23, -0.41, 0.17);
int ball_joint(const glm::dvec3& p) {
  const glm::dvec3 q = p - ball_centre;
  const double r = glm::length(q);
  if (r <= 5.0) return 1;
  if (q.x > 0.0 && q.y * q.y + q.z * q.z <= 3.0 * 3.0 && q.x < 14.0) return 1;  // shaft
  if (r >= 6.5 && r <= 8.0 && -q.x / r >= std::cos(65.0 * M_PI / 180.0)) return 2;
  return 0;
}

TEST(JointCentres, BallJointEllipsoidOnTheHeadFacingTheCup) {
  const BoneSeparationResult sep = make_separation(ball_joint, {"l_humerus", "l_coracoid"});
  JointCentreOptions o;
  o.joints = {{"l_shoulder", JointKind::ball, {"l_humerus"}, {"l_coracoid", "l_scapula"}, {}}};
  const auto d = geometric_joint_centre_details(sep, o);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].patch.adjacent_used, std::vector<std::string>{"l_coracoid"});  // l_scapula absent: skipped
  EXPECT_GT(d[0].patch.points.size(), 200u);
  const CentreEstimate& e = d[0].estimate;
  ASSERT_TRUE(e.identifiable) << e.reason;
  EXPECT_EQ(e.joint, "l_shoulder");
  EXPECT_EQ(d[0].fit, "ellipsoid");
  std::printf("ball: error %.3f mm, sd %.3f mm, %zu patch points\n", glm::length(e.centre - ball_centre), e.sd_mm(),
              d[0].patch.points.size());
  EXPECT_LT(glm::length(e.centre - ball_centre), 0.3);
  EXPECT_GT(e.sd_mm(), 0.0);
  EXPECT_LT(e.sd_mm(), 0.5);
}

// Hinge: condyle cylinder of radius 3 mm along z (length 10 mm) through c, shaft up +y; a facet bone
// (slab) 1.5 mm below it, as long as the condyle.
const glm::dvec3 hinge_centre(0.31, 0.12, -0.27);
int hinge_joint(const glm::dvec3& p) {
  const glm::dvec3 q = p - hinge_centre;
  if (std::abs(q.z) <= 5.0 && q.x * q.x + q.y * q.y <= 9.0) return 1;
  if (q.y > 0.0 && q.y < 13.0 && q.x * q.x + q.z * q.z <= 2.0 * 2.0) return 1;  // shaft
  if (q.y <= -4.5 && q.y >= -7.0 && std::abs(q.x) <= 6.0 && std::abs(q.z) <= 5.0) return 2;
  return 0;
}

TEST(JointCentres, HingeAxisOnTheCondyleFacingTheFacet) {
  const BoneSeparationResult sep = make_separation(hinge_joint, {"l_humerus", "l_radius"});
  JointCentreOptions o;
  o.joints = {{"l_elbow", JointKind::hinge, {"l_humerus"}, {"l_radius", "l_ulna"}, {}}};
  o.hinge_end_cap_fraction = 0.0;  // the contact patch and cylinder
  const auto d = geometric_joint_centre_details(sep, o);
  ASSERT_EQ(d.size(), 1u);
  const CentreEstimate& e = d[0].estimate;
  ASSERT_TRUE(e.identifiable) << e.reason;
  EXPECT_EQ(d[0].fit, "cylinder");
  // Across the axis the centre is the fitted axis; along it, the middle of the facet (z = c.z).
  std::printf("hinge: across-axis error %.3f mm, along %.3f mm, sd %.3f mm\n",
              std::hypot(e.centre.x - hinge_centre.x, e.centre.y - hinge_centre.y), e.centre.z - hinge_centre.z,
              e.sd_mm());
  EXPECT_LT(std::hypot(e.centre.x - hinge_centre.x, e.centre.y - hinge_centre.y), 0.3);
  EXPECT_LT(std::abs(e.centre.z - hinge_centre.z), 0.5);
  // The along-axis sd is the facet's extent / sqrt(12) (~10 mm / 3.5), far above the across-axis sd.
  EXPECT_GT(e.sd_mm(), 2.0);
  EXPECT_LT(e.sd_mm(), 3.5);
  EXPECT_LT(std::sqrt(e.covariance[0][0]), 0.5);
}

// Centroid, main axis and extent of each bone from its voxels, as separate_bones gives them.
void add_bone_features(BoneSeparationResult& r) {
  const auto& g = r.labels.geometry;
  for (auto& b : r.bones) {
    std::vector<glm::dvec3> pts;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i)
          if (r.labels.at(i, j, k) == b.label) pts.push_back(g.index_to_physical(glm::dvec3(i, j, k)));
    glm::dvec3 c(0.0);
    for (const auto& p : pts) c += p;
    c /= static_cast<double>(pts.size());
    glm::dmat3 m(0.0);
    for (const auto& p : pts) m += glm::outerProduct(p - c, p - c);
    m /= static_cast<double>(pts.size());
    glm::dvec3 v(1.0, 0.3, 0.2);  // power iteration: the largest principal axis
    for (int it = 0; it < 200; ++it) v = glm::normalize(m * v);
    b.centroid = c;
    b.main_axis = v;
    b.length_mm = std::sqrt(12.0 * glm::dot(v, m * v));
    b.volume_mm3 = static_cast<double>(pts.size()) * g.voxel_volume_mm3();
    b.voxel_count = static_cast<std::int64_t>(pts.size());
  }
}

// A folded elbow: a humerus (shaft of radius 2.5 mm along x, 60 mm, ending in a condyle capsule of radius 2.6 mm
// along z centred at c) and a forearm rod of radius 1.8 mm folded back along the shaft, touching it over its
// length.
// The contact patch is mostly shaft; the end cap of the humerus away from the girdle is the condyle.
const glm::dvec3 elbow_centre(0.21, -0.13, 0.08);
int folded_elbow(const glm::dvec3& p) {
  const glm::dvec3 q = p - elbow_centre;
  if (q.x * q.x + q.y * q.y <= 2.6 * 2.6 && std::abs(q.z) <= 2.3) return 1;                        // condyle
  if (glm::length(glm::dvec3(q.x, q.y, std::max(0.0, std::abs(q.z) - 2.3))) <= 2.6) return 1;      // its caps
  if (q.x <= -3.0 && q.x >= -60.0 && q.y * q.y + q.z * q.z <= 2.5 * 2.5) return 1;                 // shaft
  if (q.x >= -55.0 && q.x <= 1.5 && (q.y - 4.7) * (q.y - 4.7) + q.z * q.z <= 1.8 * 1.8) return 2;  // forearm
  if (q.x <= -62.0 && q.x >= -66.0 && q.y * q.y + q.z * q.z <= 4.0 * 4.0) return 3;                // girdle
  return 0;
}

TEST(JointCentres, HingeEndCapFindsTheCondylesOfAFoldedElbow) {
  // 1 mm voxels, as the sample phantom's; the grid spans x from -70 to +10 mm.
  BoneSeparationResult sep =
      make_separation(folded_elbow, {"l_humerus", "l_ulna", "l_coracoid"}, 80, 1.0, glm::dvec3(-30.0, 0.0, 0.0));
  add_bone_features(sep);
  JointCentreOptions o;
  o.joints = {{"l_elbow", JointKind::hinge, {"l_humerus"}, {"l_radius", "l_ulna"}, {"l_coracoid", "l_scapula"}}};
  const auto cap = geometric_joint_centre_details(sep, o);  // default: the end cap (0.12 of the length)
  ASSERT_EQ(cap.size(), 1u);
  const CentreEstimate& e = cap[0].estimate;
  ASSERT_TRUE(e.identifiable) << e.reason;
  EXPECT_EQ(cap[0].fit, "end_cap_sphere");
  const double err = glm::length(e.centre - elbow_centre);
  std::printf("folded elbow: end cap error %.3f mm, sd %.3f mm, %zu points\n", err, e.sd_mm(),
              cap[0].patch.points.size());
  EXPECT_LT(err, 1.0);  // a voxel
  EXPECT_LT(err, 3.0 * e.sd_mm());
  // The joint's end is the one away from the girdle: the cap (0.12 of ~67 mm) lies at x > -6 mm.
  for (const auto& p : cap[0].patch.points) EXPECT_GT(p.x, elbow_centre.x - 6.5);
  o.hinge_end_cap_fraction = 0.0;
  const auto contact = geometric_joint_centre_details(sep, o);
  const double contact_err = glm::length(contact[0].estimate.centre - elbow_centre);
  std::printf("folded elbow: contact patch + cylinder error %.3f mm (%s)\n", contact_err,
              contact[0].estimate.identifiable ? "identifiable" : contact[0].estimate.reason.c_str());
  EXPECT_TRUE(!contact[0].estimate.identifiable || contact_err > 3.0 * err);
  // No adjacent bone: unidentifiable with the reason, even with an end cap.
  o.hinge_end_cap_fraction = 0.12;
  o.joints[0].adjacent = {"l_radius"};
  const auto none = geometric_joint_centre_details(sep, o);
  EXPECT_FALSE(none[0].estimate.identifiable);
  EXPECT_NE(none[0].estimate.reason.find("l_radius"), std::string::npos) << none[0].estimate.reason;
}

// A forearm in one piece (radius and ulna not told apart, named the radioulna) is the elbow's adjacent bone in the
// default table, as the radius and ulna are.
TEST(JointCentres, TheDefaultElbowFitsAForearmInOnePiece) {
  BoneSeparationResult sep =
      make_separation(folded_elbow, {"l_humerus", "l_radioulna", "l_coracoid"}, 80, 1.0, glm::dvec3(-30.0, 0.0, 0.0));
  add_bone_features(sep);
  JointCentreOptions o;
  const auto table = default_joint_table();
  const auto elbow = std::find_if(table.begin(), table.end(), [](const JointSpec& j) { return j.joint == "l_elbow"; });
  ASSERT_NE(elbow, table.end());
  o.joints = {*elbow};
  const auto d = geometric_joint_centre_details(sep, o);
  ASSERT_EQ(d.size(), 1u);
  ASSERT_TRUE(d[0].estimate.identifiable) << d[0].estimate.reason;
  EXPECT_EQ(d[0].patch.adjacent_used, std::vector<std::string>{"l_radioulna"});
  EXPECT_LT(glm::length(d[0].estimate.centre - elbow_centre), 1.0);
}

// A folded shoulder: the humeral head (radius 4 mm at c) on a shaft of radius 3 mm along +x, 56 mm, and a scapula
// rod of radius 1.5 mm along the shaft, touching it from the head to mid-shaft, with a coracoid plate at the head.
// The contact patch holds the shaft beside the scapula; the head's cap toward the girdle holds the head.
const glm::dvec3 head_centre(0.27, -0.18, 0.33);
int folded_shoulder(const glm::dvec3& p) {
  const glm::dvec3 q = p - head_centre;
  if (glm::length(q) <= 4.0 || (q.x > 0.0 && q.x <= 56.0 && q.y * q.y + q.z * q.z <= 3.0 * 3.0)) return 1;
  if (q.x >= -2.0 && q.x <= 30.0 && (q.y - 5.0) * (q.y - 5.0) + q.z * q.z <= 1.5 * 1.5) return 2;  // scapula
  if (q.x >= -7.5 && q.x <= -5.5 && q.y * q.y + q.z * q.z <= 5.0 * 5.0) return 3;                  // coracoid
  return 0;
}

TEST(JointCentres, BallEndCapFitsTheHumeralHeadOfAFoldedShoulder) {
  BoneSeparationResult sep = make_separation(folded_shoulder, {"l_humerus", "l_scapula", "l_coracoid"}, 80, 1.0,
                                             glm::dvec3(25.0, 0.0, 0.0));  // x from -14.5 to 64.5 mm
  add_bone_features(sep);
  JointCentreOptions o;
  o.joints = {default_joint_table().front()};  // l_shoulder: the cap toward the coracoid and scapula
  ASSERT_EQ(o.joints[0].joint, "l_shoulder");
  const auto cap = geometric_joint_centre_details(sep, o);
  ASSERT_TRUE(cap[0].estimate.identifiable) << cap[0].estimate.reason;
  EXPECT_EQ(cap[0].fit, "end_cap_sphere");
  const double err = glm::length(cap[0].estimate.centre - head_centre);
  o.ball_end_cap_fraction = 0.0;
  const auto contact = geometric_joint_centre_details(sep, o);
  ASSERT_TRUE(contact[0].estimate.identifiable) << contact[0].estimate.reason;
  const double contact_err = glm::length(contact[0].estimate.centre - head_centre);
  std::printf("folded shoulder: head cap error %.3f mm (sd %.3f), contact patch %.3f mm (%s)\n", err,
              cap[0].estimate.sd_mm(), contact_err, contact[0].fit.c_str());
  EXPECT_LT(err, 0.5);  // half a voxel
  EXPECT_GT(contact_err, 2.0 * err);
  // The cap lies at the head: within a tenth of the humerus's ~60 mm of its extreme toward the girdle.
  for (const auto& p : cap[0].patch.points) EXPECT_LT(p.x, head_centre.x - 4.0 + 6.5);
}

// The same shoulder with no joint space: the separation gave the head's pole (the last 1.5 mm toward the coracoid) to
// the coracoid's piece. The cut face, flat against the coracoid's label, pulls a sphere fitted to the whole cap toward
// the shaft; the centre comes from the head's free surface.
int cut_shoulder(const glm::dvec3& p) {
  const glm::dvec3 q = p - head_centre;
  if (glm::length(q) <= 4.0 && q.x < -2.5) return 3;  // the head's pole, in the coracoid's piece
  if (q.x >= -5.5 && q.x <= -2.5 && q.y * q.y + q.z * q.z <= 5.0 * 5.0) return 3;
  const int label = folded_shoulder(p);
  return label == 3 ? 0 : label;
}

TEST(JointCentres, BallEndCapCutIntoBySeparationIsFittedOnItsFreeSurface) {
  BoneSeparationResult sep =
      make_separation(cut_shoulder, {"l_humerus", "l_scapula", "l_coracoid"}, 80, 1.0, glm::dvec3(25.0, 0.0, 0.0));
  add_bone_features(sep);
  JointCentreOptions o;
  o.joints = {default_joint_table().front()};
  const auto cap = geometric_joint_centre_details(sep, o);
  ASSERT_TRUE(cap[0].estimate.identifiable) << cap[0].estimate.reason;
  ASSERT_TRUE(cap[0].fit_report.contains("free_surface_fit")) << cap[0].fit_report.dump();
  EXPECT_EQ(cap[0].fit_report.value("centre_from", ""), "free_surface_fit") << cap[0].fit_report.dump();
  EXPECT_GT(cap[0].fit_report["cut_points"].get<int>(), 20);
  const auto& w = cap[0].fit_report["estimate"]["centre_mm"];
  const glm::dvec3 whole(w[0].get<double>(), w[1].get<double>(), w[2].get<double>());
  const double err = glm::length(cap[0].estimate.centre - head_centre), whole_err = glm::length(whole - head_centre);
  std::printf("cut shoulder: free surface %.3f mm (sd %.3f), whole cap %.3f mm\n", err, cap[0].estimate.sd_mm(),
              whole_err);
  // Measured: 0.23 mm from the free surface, 0.39 from the whole cap (1 mm voxels).
  EXPECT_LT(err, 0.3);
  EXPECT_LT(err, 0.7 * whole_err);
}

// A wrist whose carpal bones are below the resolution: the forearm (two parallel rods) ends 2.5 mm short of the
// joint and the hand (a rod at 145 deg to it) starts 2 mm beyond it, with no contact between them. The
// centre is where the long axes cross.
const glm::dvec3 wrist_centre(0.17, 0.26, -0.11);
int gapped_wrist(const glm::dvec3& p) {
  const glm::dvec3 q = p - wrist_centre;
  if (q.x >= -24.0 && q.x <= -2.5 && (q.y - 2.0) * (q.y - 2.0) + q.z * q.z <= 1.5 * 1.5) return 1;  // radius
  if (q.x >= -26.0 && q.x <= -2.5 && (q.y + 2.0) * (q.y + 2.0) + q.z * q.z <= 1.8 * 1.8) return 2;  // ulna
  const double a = 145.0 * M_PI / 180.0;
  const glm::dvec3 d(std::cos(a), std::sin(a), 0.0);  // the hand folds back over the forearm
  const double t = glm::dot(q, d);
  if (t >= 2.0 && t <= 20.0 && glm::length(q - t * d) <= 1.6) return 3;
  return 0;
}

TEST(JointCentres, HingeWithoutContactFromTheCrossingOfTheLongAxes) {
  BoneSeparationResult sep = make_separation(gapped_wrist, {"l_radius", "l_ulna", "l_carpometacarpus"}, 64, 0.5,
                                             glm::dvec3(-6.0, 0.0, 0.0));  // x from -22 to +10 mm
  add_bone_features(sep);
  JointCentreOptions o;
  o.joints = {{"l_wrist", JointKind::hinge, {"l_radius", "l_ulna"}, {"l_carpometacarpus"}, {}}};
  o.hinge_patch.contact_mm = 2.0;  // the bones are 4.5 mm apart: no contact
  const auto d = geometric_joint_centre_details(sep, o);
  const CentreEstimate& e = d[0].estimate;
  ASSERT_TRUE(e.identifiable) << e.reason;
  EXPECT_EQ(d[0].fit, "axes_crossing");
  const double err = glm::length(e.centre - wrist_centre);
  std::printf("gapped wrist: axes crossing error %.3f mm, sd %.3f mm\n", err, e.sd_mm());
  EXPECT_LT(err, 1.0);  // two voxels: the bones' principal axes of a 0.5 mm voxelisation
  EXPECT_LT(err, 3.0 * e.sd_mm());
  EXPECT_GT(err, 0.3 * e.sd_mm());  // the sd (the rods' spread about the point) is not inflated past use
  o.hinge_axes_fallback = false;
  EXPECT_FALSE(geometric_joint_centre_details(sep, o)[0].estimate.identifiable);
}

TEST(JointCentres, MissingBonesAndNoContactAreUnidentifiableWithReasons) {
  const BoneSeparationResult sep = make_separation(ball_joint, {"l_coracoid", "l_ulna"}, 24);
  const auto est = geometric_joint_centres(sep);  // default table: both wings
  ASSERT_EQ(est.size(), 6u);
  EXPECT_EQ(est[0].joint, "l_shoulder");
  EXPECT_FALSE(est[0].identifiable);
  EXPECT_EQ(est[0].reason, "l_humerus not found in the bone mask");
  EXPECT_FALSE(est[2].identifiable);  // l_wrist: l_ulna (label 2, the cup) present, l_carpometacarpus (fitted) absent
  EXPECT_NE(est[2].reason.find("l_carpometacarpus not found in the bone mask"), std::string::npos) << est[2].reason;
  EXPECT_FALSE(est[3].identifiable);
  EXPECT_NE(est[3].reason.find("r_humerus not found"), std::string::npos) << est[3].reason;
  EXPECT_GE(est[0].sd_mm(), 1e3);

  // Two bones 10 mm apart: no contact within 4 mm.
  const BoneSeparationResult far = make_separation(
      [](const glm::dvec3& p) {
        return glm::length(p - glm::dvec3(-6, 0, 0)) < 3 ? 1 : glm::length(p - glm::dvec3(6, 0, 0)) < 3 ? 2 : 0;
      },
      {"a", "b"}, 40);
  const ArticularPatch patch = articular_patch(far, {"a"}, {"b"});
  EXPECT_FALSE(patch.found());
  EXPECT_EQ(patch.reason, "no surface point of a within 4 mm of b");
}

// Two rods side by side touching along their length (a folded wing's shafts): end_radius_mm keeps only
// the contact near their closest ends.
TEST(JointCentres, EndRadiusKeepsContactNearTheBoneEnds) {
  BoneSeparationResult sep = make_separation(
      [](const glm::dvec3& p) {
        if (std::abs(p.x) > 12.0) return 0;
        if (p.y * p.y + p.z * p.z <= 4.0) return 1;
        if ((p.y - 5.0) * (p.y - 5.0) + p.z * p.z <= 4.0) return 2;
        return 0;
      },
      {"a", "b"});
  for (int i = 0; i < 2; ++i) {
    sep.bones[i].centroid = {0.0, 5.0 * i, 0.0};
    sep.bones[i].main_axis = {1.0, 0.0, 0.0};
    sep.bones[i].length_mm = 24.0;
  }
  ArticularPatchOptions o;
  const ArticularPatch all = articular_patch(sep, {"a"}, {"b"}, o);
  ASSERT_TRUE(all.found()) << all.reason;
  double max_x = -1e9;
  for (const auto& p : all.points) max_x = std::max(max_x, p.x);
  EXPECT_GT(max_x, 10.0);
  o.end_radius_mm = 5.0;
  const ArticularPatch end = articular_patch(sep, {"a"}, {"b"}, o);
  ASSERT_TRUE(end.found()) << end.reason;
  EXPECT_NEAR(std::abs(end.joint_location.x), 12.0, 1e-9);
  EXPECT_NEAR(end.joint_location.y, 2.5, 1e-9);
  EXPECT_GT(end.points.size(), 20u);
  for (const auto& p : end.points) EXPECT_LT(glm::length(p - end.joint_location), 5.0 + 1e-9);
  EXPECT_LT(end.points.size(), all.points.size() / 2);
}

TEST(JointCentres, SurfacePointsAreFaceMidpointsAndOptionsAreChecked) {
  // A single voxel has 6 faces, half a voxel from its centre.
  LabelMap m;
  m.geometry.dims = {3, 3, 3};
  m.geometry.spacing = glm::dvec3(2.0);
  m.voxels.assign(27, 0);
  m.at(1, 1, 1) = 5;
  const auto pts = bone_surface_points(m, 5);
  ASSERT_EQ(pts.size(), 6u);
  for (const auto& p : pts) EXPECT_NEAR(glm::length(p - glm::dvec3(2.0)), 1.0, 1e-12);
  EXPECT_EQ(points_near(pts, {glm::dvec3(3.0, 2.0, 2.0)}, 0.01).size(), 1u);
  EXPECT_THROW(points_near(pts, pts, 0.0), ConfigError);
  JointCentreOptions o;
  o.ball_patch.contact_mm = -1.0;
  EXPECT_FALSE(o.validate().empty());
  EXPECT_THROW(geometric_joint_centres(BoneSeparationResult{}, o), ConfigError);
}

}  // namespace
}  // namespace ivorybill::rig
