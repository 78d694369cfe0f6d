// Bone-heat skinning weights on capsules with bones along their axis (monotonic along the axis, 0.5 at the
// joint, 1 far from it, partition of unity, never negative, at most four influences), visibility (a bone
// behind a wall or outside the skin is not the vertex's source), a far-away piece and an unused bone named in
// warnings, the rigid nearest-bone baseline, and dense painted weights checked and truncated.
#include "motion/skin_weights.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "motion/segment_visibility.h"
#include "skin_test_meshes.h"

namespace ivorybill::motion {
namespace {

using ::testing::HasSubstr;

// The weight of `joint` at vertex v (0 when it is not among the vertex's influences).
double weight_of(const SkinBinding& b, std::size_t v, const std::string& joint) {
  const auto j = std::find(b.joints.begin(), b.joints.end(), joint) - b.joints.begin();
  double w = 0.0;
  for (int k = 0; k < kMaxInfluences; ++k)
    if (b.weight[v][k] > 0.0f && b.joint_index[v][k] == j) w += b.weight[v][k];
  return w;
}

void expect_valid_binding(const SkinBinding& b, std::size_t vertices) {
  ASSERT_EQ(b.vertex_count(), vertices);
  ASSERT_EQ(b.joint_index.size(), vertices);
  for (std::size_t v = 0; v < vertices; ++v) {
    double sum = 0.0;
    for (int k = 0; k < kMaxInfluences; ++k) {
      EXPECT_GE(b.weight[v][k], 0.0f) << "vertex " << v;
      EXPECT_LT(b.joint_index[v][k], b.joints.size());
      if (k > 0) {
        EXPECT_GE(b.weight[v][k - 1], b.weight[v][k]) << "vertex " << v << ": largest first";
      }
      if (b.weight[v][k] == 0.0f) {
        EXPECT_EQ(b.joint_index[v][k], 0) << "vertex " << v;
      }
      sum += b.weight[v][k];
    }
    EXPECT_NEAR(sum, 1.0, 1e-6) << "vertex " << v;
  }
}

// An oblique capsule 100 mm long (radius 10) with bones a (first half of the axis) and b (second half).
struct TwoBoneCapsule {
  glm::dvec3 start{3.0, -7.0, 11.0};
  glm::dvec3 axis = glm::normalize(glm::dvec3(1.0, 2.0, 2.0));
  double length = 100.0;
  TriMesh mesh = testing::capsule(start, start + length * axis, 10.0, 32, 41, 8);
  std::vector<SkinBone> bones{{"a", start, start + 0.5 * length* axis},
                              {"b", start + 0.5 * length* axis, start + length* axis}};
  double along(const glm::dvec3& p) const { return glm::dot(p - start, axis); }
};

TEST(BoneHeat, TwoBonesAlongACapsuleBlendSmoothlyAtTheJoint) {
  const TwoBoneCapsule c;
  ASSERT_GT(testing::signed_volume(c.mesh), 0.0);  // outward-oriented
  std::vector<std::string> warnings;
  BoneHeatReport report;
  const SkinBinding w = bone_heat_weights(c.mesh, c.bones, {}, &warnings, &report);
  EXPECT_THAT(warnings, ::testing::IsEmpty());
  EXPECT_EQ(report.fallback_vertices, 0u);
  EXPECT_EQ(report.pieces, 1u);
  EXPECT_EQ(w.joints, (std::vector<std::string>{"a", "b"}));
  expect_valid_binding(w, c.mesh.vertex_count());
  // Average weight of a per ring (vertices at one distance along the axis), in order along the axis.
  std::map<long, std::pair<double, int>> rings;
  for (std::size_t v = 0; v < c.mesh.vertex_count(); ++v) {
    auto& r = rings[std::lround(c.along(c.mesh.vertices[v]) * 1000.0)];
    r.first += weight_of(w, v, "a");
    ++r.second;
    EXPECT_NEAR(weight_of(w, v, "a") + weight_of(w, v, "b"), 1.0, 1e-6);
  }
  double previous = 2.0;
  for (const auto& [key, r] : rings) {
    const double mean = r.first / r.second, s = key / 1000.0;
    EXPECT_LE(mean, previous + 1e-6) << "weight of a rises at " << s << " mm";
    previous = mean;
    if (std::abs(s - 50.0) < 1e-6) {
      EXPECT_NEAR(mean, 0.5, 0.1) << "at the joint";
    }
    if (s <= 15.0) {
      EXPECT_GT(mean, 0.95) << "at " << s << " mm";
    }
    if (s >= 85.0) {
      EXPECT_LT(mean, 0.05) << "at " << s << " mm";
    }
  }
  // Every vertex, not just ring means: the far ends are bound to their bone alone.
  for (std::size_t v = 0; v < c.mesh.vertex_count(); ++v) {
    const double s = c.along(c.mesh.vertices[v]);
    if (s < 0.0) {
      EXPECT_GT(weight_of(w, v, "a"), 0.99);
    }
    if (s > 100.0) {
      EXPECT_GT(weight_of(w, v, "b"), 0.99);
    }
    if (std::abs(s - 50.0) < 1e-6) {
      EXPECT_NEAR(weight_of(w, v, "a"), 0.5, 0.02);
    }
  }
  EXPECT_GT(report.total_seconds, 0.0);
}

TEST(BoneHeat, ManyBonesKeepTheFourLargestInfluences) {
  // Eight 12.5 mm bones along the capsule: short against the radius, so more than four have heat at a vertex.
  const TwoBoneCapsule c;
  std::vector<SkinBone> bones;
  for (int i = 0; i < 8; ++i)
    bones.push_back({"j" + std::to_string(i), c.start + 12.5 * i * c.axis, c.start + 12.5 * (i + 1) * c.axis});
  std::vector<std::string> warnings;
  const SkinBinding w = bone_heat_weights(c.mesh, bones, {}, &warnings);
  EXPECT_THAT(warnings, ::testing::IsEmpty());
  expect_valid_binding(w, c.mesh.vertex_count());
  int full = 0;
  for (std::size_t v = 0; v < c.mesh.vertex_count(); ++v) full += w.weight[v][3] > 0.0f;
  EXPECT_GT(full, 100);  // four influences in use at many vertices: the truncation was exercised
  // Traces below min_weight are dropped: no kept weight is smaller (renormalising only raises them).
  for (std::size_t v = 0; v < c.mesh.vertex_count(); ++v)
    for (int k = 0; k < kMaxInfluences; ++k)
      if (w.weight[v][k] > 0.0f) {
        EXPECT_GE(w.weight[v][k], BoneHeatOptions{}.min_weight) << "vertex " << v;
      }
  // Without the threshold, every vertex keeps four (the heat reaches every bone).
  BoneHeatOptions all;
  all.min_weight = 0.0;
  const SkinBinding traces = bone_heat_weights(c.mesh, bones, all, nullptr);
  for (std::size_t v = 0; v < c.mesh.vertex_count(); ++v) EXPECT_GT(traces.weight[v][3], 0.0f) << "vertex " << v;
  // The largest weight belongs to the bone the vertex lies beside.
  for (std::size_t v = 0; v < c.mesh.vertex_count(); ++v) {
    const double s = c.along(c.mesh.vertices[v]);
    const int beside = std::clamp(static_cast<int>(s / 12.5), 0, 7);
    if (std::abs(s - 12.5 * (beside + 0.5)) < 3.0) {
      EXPECT_EQ(w.joints[w.joint_index[v][0]], "j" + std::to_string(beside)) << "at " << s << " mm";
    }
  }
}

TEST(BoneHeat, BoneOutsideTheSkinIsNotTheSourceOfTheSkinFacingIt) {
  // A body capsule (radius 10) with its bone on the axis and a thin arm capsule (radius 2) 1 mm above it with
  // its own bone: the body's top is nearer the arm's bone (3 mm) than its own (10 mm), but the segment to it
  // leaves the body.
  const glm::dvec3 o(0, 0, 0), x(1, 0, 0), up(0, 1, 0);
  const TriMesh body = testing::capsule(o, o + 100.0 * x, 10.0, 32, 41, 8);
  const TriMesh arm = testing::capsule(o + 13.0 * up, o + 13.0 * up + 100.0 * x, 2.0, 16, 41, 4);
  const TriMesh skin = testing::joined(body, arm);
  const std::vector<SkinBone> bones{{"body", o, o + 100.0 * x}, {"arm", o + 13.0 * up, o + 13.0 * up + 100.0 * x}};
  std::vector<std::string> warnings;
  BoneHeatReport report;
  const SkinBinding heat = bone_heat_weights(skin, bones, {}, &warnings, &report);
  EXPECT_EQ(report.pieces, 2u);
  EXPECT_EQ(report.fallback_vertices, 0u);
  expect_valid_binding(heat, skin.vertex_count());
  const SkinBinding nearest = nearest_bone_weights(skin, bones);
  expect_valid_binding(nearest, skin.vertex_count());
  int misbound_by_nearest = 0;
  for (std::size_t v = 0; v < body.vertex_count(); ++v) {
    EXPECT_NEAR(weight_of(heat, v, "body"), 1.0, 1e-6) << "body vertex " << v;
    misbound_by_nearest += weight_of(nearest, v, "arm") == 1.0;
  }
  EXPECT_GT(misbound_by_nearest, 50);
  for (std::size_t v = body.vertex_count(); v < skin.vertex_count(); ++v)
    EXPECT_NEAR(weight_of(heat, v, "arm"), 1.0, 1e-6) << "arm vertex " << v;

  // The wall test itself: from the body's top straight to the arm's axis crosses the arm's skin; to the body's
  // own axis it does not.
  const SegmentVisibility visibility(skin);
  std::int32_t top = -1;
  for (std::size_t v = 0; v < body.vertex_count(); ++v)
    if (std::abs(body.vertices[v].x - 50.0) < 1e-9 && body.vertices[v].y > 9.999) top = static_cast<std::int32_t>(v);
  ASSERT_GE(top, 0);
  const glm::dvec3 p = skin.vertices[top], inside = p - glm::dvec3(0.0, 1e-3, 0.0);
  EXPECT_FALSE(visibility.clear(p, glm::dvec3(50.0, 13.0, p.z), top));
  EXPECT_TRUE(visibility.clear(p, glm::dvec3(50.0, 0.0, 0.0), top));
  EXPECT_TRUE(visibility.clear(p, glm::dvec3(50.0, 10.5, p.z), top));  // into the 1 mm gap, skipping its own faces
  // Started a hair inside, the same segments meet the vertex's own faces when they leave the body.
  EXPECT_FALSE(visibility.clear(inside, glm::dvec3(50.0, 10.5, p.z)));
  EXPECT_TRUE(visibility.clear(inside, glm::dvec3(50.0, 0.0, 0.0)));
}

TEST(BoneHeat, FarPieceAndUnusedBoneAreNamedInWarnings) {
  const TwoBoneCapsule c;
  const glm::dvec3 far_centre = c.start + 300.0 * glm::normalize(glm::dvec3(0.0, 1.0, -1.0));
  const TriMesh speck = testing::icosphere(2, 4.0, far_centre);  // 162 vertices
  const TriMesh skin = testing::joined(c.mesh, speck);
  std::vector<SkinBone> bones = c.bones;
  bones.push_back({"c", c.start - 500.0 * c.axis, c.start - 480.0 * c.axis});  // nowhere near any skin
  std::vector<std::string> warnings;
  BoneHeatReport report;
  const SkinBinding w = bone_heat_weights(skin, bones, {}, &warnings, &report);
  expect_valid_binding(w, skin.vertex_count());
  EXPECT_EQ(report.pieces, 2u);
  EXPECT_EQ(report.unreached_pieces, 1u);
  EXPECT_EQ(report.fallback_vertices, 162u);  // the speck's vertices see no bone from inside it
  EXPECT_EQ(report.joints_without_vertices, 1u);
  const std::string all = fmt::format("{}", fmt::join(warnings, "\n"));
  EXPECT_THAT(all, HasSubstr(fmt::format("a skin piece of 162 vertices around ({:.1f}, {:.1f}, {:.1f}) mm LPS",
                                         far_centre.x, far_centre.y, far_centre.z)));
  EXPECT_THAT(all, HasSubstr("joint 'c' moves no skin vertex"));
  EXPECT_THAT(all, HasSubstr("162 of "));
  // The speck rides wholly on the bone nearest to it; the capsule keeps its blend.
  std::string nearest_joint;
  {
    double best = 1e300;
    for (const SkinBone& b : bones) {
      const glm::dvec3 d = b.end - b.start;
      const double t = std::clamp(glm::dot(far_centre - b.start, d) / glm::dot(d, d), 0.0, 1.0);
      const double dist = glm::length(b.start + t * d - far_centre);
      if (dist < best) best = dist, nearest_joint = b.joint;
    }
  }
  for (std::size_t v = c.mesh.vertex_count(); v < skin.vertex_count(); ++v)
    EXPECT_EQ(weight_of(w, v, nearest_joint), 1.0) << "speck vertex " << v;
  // With the speck alone in range the piece is not named.
  BoneHeatOptions lenient;
  lenient.max_piece_bone_distance_mm = 1000.0;
  warnings.clear();
  bone_heat_weights(skin, c.bones, lenient, &warnings, &report);
  EXPECT_EQ(report.unreached_pieces, 1u);  // it still sees no bone from inside
  EXPECT_THAT(fmt::format("{}", fmt::join(warnings, "\n")), HasSubstr("no vertex sees one from inside"));
}

TEST(BoneHeat, TwoBonesOfOneJointAddUp) {
  const TwoBoneCapsule c;
  std::vector<SkinBone> bones = c.bones;
  bones[1].joint = "a";
  const SkinBinding w = bone_heat_weights(c.mesh, bones, {}, nullptr);
  EXPECT_EQ(w.joints, std::vector<std::string>{"a"});
  for (std::size_t v = 0; v < c.mesh.vertex_count(); ++v) EXPECT_NEAR(w.weight[v][0], 1.0, 1e-6);
}

// Points on a bone's surface (zero-length bones of its joint, as trunk_surface_points makes them) hold the skin
// near that surface: a vertex 10 mm before the joint takes much less of the next bone's weight than with the
// axis alone, while the joint itself still blends.
TEST(BoneHeat, SurfacePointsOfABoneHoldTheSkinNearItAgainstTheNextBone) {
  const TwoBoneCapsule c;
  const glm::dvec3 side = glm::normalize(glm::cross(c.axis, glm::dvec3(0.0, 0.0, 1.0)));
  const glm::dvec3 up = glm::cross(c.axis, side);
  std::vector<SkinBone> with_surface = c.bones;
  for (int k = 0; k <= 16; ++k)  // rings of a bone surface of radius 7 along the first half
    for (int a = 0; a < 12; ++a) {
      const double t = 2.0 * 3.14159265358979323846 * a / 12.0;
      const glm::dvec3 p = c.start + (3.0 * k) * c.axis + 7.0 * (std::cos(t) * side + std::sin(t) * up);
      with_surface.push_back({"a", p, p});
    }
  const SkinBinding axis_only = bone_heat_weights(c.mesh, c.bones, {}, nullptr);
  const SkinBinding surface = bone_heat_weights(c.mesh, with_surface, {}, nullptr);
  expect_valid_binding(surface, c.mesh.vertex_count());
  EXPECT_EQ(surface.joints, (std::vector<std::string>{"a", "b"}));
  auto ring_mean = [&](const SkinBinding& w, double s, const std::string& joint) {
    double sum = 0.0;
    int count = 0;
    for (std::size_t v = 0; v < c.mesh.vertex_count(); ++v)
      if (std::abs(c.along(c.mesh.vertices[v]) - s) < 1e-6) sum += weight_of(w, v, joint), ++count;
    return count > 0 ? sum / count : -1.0;
  };
  const double before = ring_mean(axis_only, 40.0, "b"), after = ring_mean(surface, 40.0, "b");
  EXPECT_GT(before, 0.05) << "the axis alone lets the next bone's weight reach 10 mm before the joint";
  EXPECT_LT(after, 0.5 * before) << "axis only " << before << ", with the surface " << after;
  // The blend moves past the surface's end (48 mm) and is still a blend: some ring beyond takes half of each
  // (57.5 mm when written; the axis alone puts it at the joint, 50 mm).
  double half_at = -1.0;
  for (double s = 50.0; s <= 70.0 && half_at < 0.0; s += 2.5)
    if (const double m = ring_mean(surface, s, "b"); m > 0.3 && m < 0.7) half_at = s;
  EXPECT_GT(half_at, 0.0) << "no ring between 50 and 70 mm blends the two bones";
}

TEST(BoneHeat, BadInputAndOptionsAreRefused) {
  const TwoBoneCapsule c;
  EXPECT_THROW(bone_heat_weights(TriMesh{}, c.bones, {}, nullptr), InvalidInputError);
  EXPECT_THROW(bone_heat_weights(c.mesh, {}, {}, nullptr), InvalidInputError);
  std::vector<SkinBone> bad = c.bones;
  bad[0].end.x = std::nan("");
  EXPECT_THROW(bone_heat_weights(c.mesh, bad, {}, nullptr), InvalidInputError);
  TriMesh broken = c.mesh;
  broken.triangles[5][1] = static_cast<std::int32_t>(broken.vertex_count());
  EXPECT_THROW(bone_heat_weights(broken, c.bones, {}, nullptr), InvalidInputError);
  BoneHeatOptions o;
  o.heat_constant = 0.0;
  EXPECT_THROW(bone_heat_weights(c.mesh, c.bones, o, nullptr), ConfigError);
  o = {};
  o.tie_tolerance = -0.1;
  EXPECT_THROW(bone_heat_weights(c.mesh, c.bones, o, nullptr), ConfigError);
  o = {};
  o.min_weight = 0.3;
  EXPECT_THROW(bone_heat_weights(c.mesh, c.bones, o, nullptr), ConfigError);
}

TEST(DenseWeights, AreTruncatedToFourAndRenormalised) {
  const std::vector<std::string> joints{"a", "b", "c", "d", "e"};
  // Vertex 0: five influences, the smallest dropped. Vertex 1: one joint only, unnormalised.
  const std::vector<std::vector<float>> w{{0.1f, 0.0f}, {0.3f, 0.0f}, {0.2f, 2.0f}, {0.25f, 0.0f}, {0.15f, 0.0f}};
  const SkinBinding b = binding_from_dense(joints, w);
  expect_valid_binding(b, 2);
  EXPECT_EQ(b.joints, joints);
  EXPECT_EQ(b.joint_index[0], (std::array<std::uint16_t, 4>{1, 3, 2, 4}));
  EXPECT_NEAR(b.weight[0][0], 0.3 / 0.9, 1e-7);
  EXPECT_NEAR(b.weight[0][3], 0.15 / 0.9, 1e-7);
  EXPECT_EQ(b.joint_index[1][0], 2);
  EXPECT_EQ(b.weight[1][0], 1.0f);
  EXPECT_EQ(b.weight[1][1], 0.0f);
}

TEST(DenseWeights, BadValuesAreRefusedNamingJointVertexAndValue) {
  auto message = [](const std::vector<std::string>& j, const std::vector<std::vector<float>>& w) {
    try {
      binding_from_dense(j, w);
    } catch (const InvalidInputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message({"l_ulna", "l_wrist"}, {{0.5f, 1.0f, 0.2f}, {0.5f, -0.25f, 0.8f}}),
              HasSubstr("joint 'l_wrist' vertex 1 has weight -0.25"));
  EXPECT_THAT(message({"l_ulna", "l_wrist"}, {{0.5f, 1.0f}, {0.5f, std::nanf("")}}),
              HasSubstr("joint 'l_wrist' vertex 1 has weight nan"));
  EXPECT_THAT(message({"l_ulna", "l_wrist"}, {{0.5f, 1.0f}, {0.5f, INFINITY}}), HasSubstr("vertex 1 has weight inf"));
  EXPECT_THAT(message({"l_ulna", "l_wrist"}, {{0.5f, 1.0f, 1.0f}, {0.5f, 0.0f}}),
              HasSubstr("joint 'l_wrist' has weights for 2 vertices, joint 'l_ulna' for 3"));
  EXPECT_THAT(message({"l_ulna", "l_wrist"}, {{0.5f, 0.0f}, {0.5f, 0.0f}}),
              HasSubstr("vertex 1 has weight 0 for every joint"));
  EXPECT_THAT(message({"l_ulna", "l_ulna"}, {{0.5f}, {0.5f}}), HasSubstr("'l_ulna' is listed twice"));
  EXPECT_THAT(message({"l_ulna"}, {{0.5f}, {0.5f}}), HasSubstr("1 joint names but 2 weight arrays"));
  EXPECT_THAT(message({}, {}), HasSubstr("no joints"));
}

}  // namespace
}  // namespace ivorybill::motion
