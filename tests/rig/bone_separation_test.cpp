// Bone separation on masks built in code: balls and rods of known size joined by known necks.
#include "rig/bone_separation.h"

#include <cmath>
#include <functional>

#include <gtest/gtest.h>

#include "core/error.h"

namespace ivorybill::rig {
namespace {

using glm::dvec3;

// A mask on a grid of `dims` voxels of `spacing` mm centred on LPS (0, 0, 0), set where inside(p) holds.
LabelMap make_mask(std::array<std::int64_t, 3> dims, dvec3 spacing, const std::function<bool(const dvec3&)>& inside) {
  LabelMap m;
  m.geometry.dims = dims;
  m.geometry.spacing = spacing;
  m.geometry.origin = -0.5 * spacing * dvec3(dims[0] - 1, dims[1] - 1, dims[2] - 1);
  m.voxels.assign(static_cast<std::size_t>(m.geometry.voxel_count()), 0);
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i)
        if (inside(m.geometry.index_to_physical(dvec3(i, j, k)))) m.at(i, j, k) = 1;
  return m;
}

double segment_distance(const dvec3& p, const dvec3& a, const dvec3& b) {
  const dvec3 ab = b - a;
  const double t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
  return glm::length(p - (a + t * ab));
}

// Two balls of radius 6 mm centred at z = -/+ 9 mm, joined by a rod of radius `neck` along z.
LabelMap dumbbell(double neck) {
  return make_mask({40, 40, 60}, dvec3(0.5), [neck](const dvec3& p) {
    return glm::length(p - dvec3(0, 0, -9)) <= 6 || glm::length(p - dvec3(0, 0, 9)) <= 6 ||
           (std::hypot(p.x, p.y) <= neck && std::abs(p.z) <= 9);
  });
}

// The constriction mechanism alone, without splits at thickness jumps: at these tests' fine voxels (0.5 mm) the
// pipeline's jump ratio (0.7) also cuts the rims off the balls and rods (the dumbbell comes out in 5 pieces),
// which would hide what the merge tree did.
BoneSeparationOptions no_jump_splits() {
  BoneSeparationOptions o;
  o.thickness_jump_ratio = 0.0;
  return o;
}

// Voxels of each label on the side z < 0 and z > 0.
std::array<std::array<std::int64_t, 2>, 3> side_counts(const BoneSeparationResult& r) {
  std::array<std::array<std::int64_t, 2>, 3> n{};
  const auto& g = r.labels.geometry;
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const int l = r.labels.at(i, j, k);
        if (l > 0 && l <= 2) ++n[static_cast<std::size_t>(l)][g.index_to_physical(dvec3(i, j, k)).z > 0];
      }
  return n;
}

TEST(BoneSeparation, SplitsTwoBallsAtANarrowNeck) {
  const BoneSeparationResult r = separate_bones(dumbbell(1.5), std::nullopt, {}, no_jump_splits());
  EXPECT_EQ(r.connected_pieces, 1);
  ASSERT_EQ(r.split_pieces, 2);
  // Each label holds one ball: nearly all of its voxels lie on one side of the neck's middle.
  const auto n = side_counts(r);
  for (int l = 1; l <= 2; ++l) {
    const auto& c = n[static_cast<std::size_t>(l)];
    const double purity = static_cast<double>(std::max(c[0], c[1])) / static_cast<double>(c[0] + c[1]);
    EXPECT_GT(purity, 0.97) << "label " << l;
    // A ball of radius 6 mm is 904.8 mm3; the label holds it and at most half the neck (3 mm * pi * 2.25).
    EXPECT_NEAR(r.bones[static_cast<std::size_t>(l - 1)].volume_mm3, 904.8 + 0.5 * 63.6, 60.0);
  }
}

TEST(BoneSeparation, KeepsOnePieceWhenTheNeckIsNoConstriction) {
  // A neck of 5 mm radius against balls of 6 mm: a saddle of 5/6 of the thinner maximum, above 0.75.
  EXPECT_EQ(separate_bones(dumbbell(5.0), std::nullopt, {}, no_jump_splits()).split_pieces, 1);
  // A tapering rod (radius 4 -> 2 mm over 40 mm) has no saddle at all.
  const LabelMap rod = make_mask({30, 30, 110}, dvec3(0.5), [](const dvec3& p) {
    const double t = std::clamp((p.z + 20) / 40, 0.0, 1.0);
    return std::abs(p.z) <= 20 && std::hypot(p.x, p.y) <= 4 - 2 * t;
  });
  EXPECT_EQ(separate_bones(rod, std::nullopt, {}, no_jump_splits()).split_pieces, 1);
}

TEST(BoneSeparation, SplitsTwoParallelShaftsMergedByPartialVolume) {
  // Radius and ulna of a folded wing at 1 mm voxels: two parallel shafts of radius 2 mm whose axes lie
  // 4.3 mm apart, a 0.3 mm gap that the scanner's blur fills, modelled as the mask of a threshold 0.2 mm
  // outside each surface (voxel centres within 2.2 mm of an axis): the two shafts form one piece joined
  // by a ridge one voxel wide all along, and each cross-section holds two distance maxima.
  const LabelMap m = make_mask({20, 14, 44}, dvec3(1.0), [](const dvec3& p) {
    return std::abs(p.z) <= 20 && (std::hypot(p.x + 2.15, p.y) <= 2.2 || std::hypot(p.x - 2.15, p.y) <= 2.2);
  });
  const BoneSeparationResult r = separate_bones(m, std::nullopt, {}, no_jump_splits());
  EXPECT_EQ(r.connected_pieces, 1);
  ASSERT_EQ(r.split_pieces, 2);
  // Each label holds one shaft: its voxels lie on one side of x = 0 (the ridge voxels, x = +-0.5, go to
  // either), and the halves are equal within the ridge.
  const auto& g = r.labels.geometry;
  std::array<std::array<std::int64_t, 2>, 3> n{};
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const int l = r.labels.at(i, j, k);
        const double x = g.index_to_physical(dvec3(i, j, k)).x;
        if (l > 0 && l <= 2 && std::abs(x) > 1.0) ++n[static_cast<std::size_t>(l)][x > 0];
      }
  for (int l = 1; l <= 2; ++l) {
    const auto& c = n[static_cast<std::size_t>(l)];
    EXPECT_EQ(std::min(c[0], c[1]), 0) << "label " << l << " holds voxels of both shafts";
  }
  EXPECT_NEAR(r.bones[0].volume_mm3 / (r.bones[0].volume_mm3 + r.bones[1].volume_mm3), 0.5, 0.05);
  for (const auto& b : r.bones) EXPECT_GT(std::abs(b.main_axis.z), 0.95);  // each piece is a shaft along z
}

TEST(BoneSeparation, ThicknessJumpSplitsAThinBladeFromAThickBall) {
  // A scapula's blade against a humeral head: a ball of radius 5 mm with a plate 1.5 mm thick, 8 mm wide and
  // 16 mm long growing out of its side, 0.5 mm voxels. No constriction: the distance transform
  // rises monotonically from the blade into the ball, so the merge tree keeps one piece; the local thickness
  // jumps from ~0.75 to ~5 mm where the blade enters the ball.
  const LabelMap m = make_mask({40, 64, 30}, dvec3(0.5), [](const dvec3& p) {
    return glm::length(p - dvec3(0, -6, 0)) <= 5 ||
           (std::abs(p.x) <= 0.75 && std::abs(p.z) <= 4 && p.y >= -6 && p.y <= 10);
  });
  EXPECT_EQ(separate_bones(m, std::nullopt, {}, no_jump_splits()).split_pieces, 1);
  const BoneSeparationResult r = separate_bones(m);  // the default ratio, 0.7
  ASSERT_EQ(r.split_pieces, 2);
  // The blade beyond the ball (y >= 1 mm) is one label, the ball's inside (within 4 mm of its centre) the
  // other; the boundary runs within a voxel or two of where the blade enters the ball's surface.
  const auto& g = r.labels.geometry;
  std::array<std::array<std::int64_t, 3>, 2> n{};  // [blade, ball core] x label 0..2
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i) {
        const int l = r.labels.at(i, j, k);
        const dvec3 p = g.index_to_physical(dvec3(i, j, k));
        if (l > 0 && p.y >= 1.0) ++n[0][static_cast<std::size_t>(l)];
        if (l > 0 && glm::length(p - dvec3(0, -6, 0)) <= 4.0) ++n[1][static_cast<std::size_t>(l)];
      }
  const int blade_label = n[0][1] > n[0][2] ? 1 : 2, ball_label = 3 - blade_label;
  EXPECT_EQ(n[0][static_cast<std::size_t>(ball_label)], 0);   // no blade voxel beyond the ball in the ball
  EXPECT_EQ(n[1][static_cast<std::size_t>(blade_label)], 0);  // no ball core voxel in the blade
  EXPECT_GT(n[0][static_cast<std::size_t>(blade_label)], 0);
  // The ball's piece holds at least 85 % of the ball (523.6 mm3).
  EXPECT_GT(r.bones[static_cast<std::size_t>(ball_label - 1)].volume_mm3, 0.85 * 523.6);
}

TEST(BoneSeparation, LandmarksSplitTouchingRodsMidwayAndNameThem) {
  // Two capsules of radius 2.5 mm, axes from z = -20 to -1 and 1 to 20: they touch without a constriction
  // (as the phantom's vertebrae do), so only landmarks can separate them.
  const LabelMap m = make_mask({24, 24, 100}, dvec3(0.5), [](const dvec3& p) {
    return segment_distance(p, dvec3(0, 0, -20), dvec3(0, 0, -1)) <= 2.5 ||
           segment_distance(p, dvec3(0, 0, 1), dvec3(0, 0, 20)) <= 2.5;
  });
  EXPECT_EQ(separate_bones(m, std::nullopt, {}, no_jump_splits()).split_pieces, 1);
  const BoneSeparationResult r =
      separate_bones(m, std::nullopt, {{"cervical_1", {0, 0, -10.5}}, {"cervical_2", {0.4, 0, 10.5}}});
  ASSERT_EQ(r.split_pieces, 2);
  const SeparatedBone* a = r.find("cervical_1");
  const SeparatedBone* b = r.find("cervical_2");
  ASSERT_TRUE(a && b);
  EXPECT_TRUE(a->from_seed);
  EXPECT_EQ(a->reason, "landmark");
  // The boundary lies midway between the landmarks (z = 0) within a voxel: each half holds half the volume.
  EXPECT_NEAR(a->volume_mm3 / (a->volume_mm3 + b->volume_mm3), 0.5, 0.02);
  const auto& g = r.labels.geometry;
  const double a_top = g.index_to_physical(dvec3(0, 0, static_cast<double>(a->bbox_max[2]))).z;
  const double b_bottom = g.index_to_physical(dvec3(0, 0, static_cast<double>(b->bbox_min[2]))).z;
  EXPECT_NEAR(a_top, 0.0, 0.8);  // voxel centres at +/-0.25 mm; landmarks snapped to voxels 0.25 mm off
  EXPECT_NEAR(b_bottom, 0.0, 0.8);
}

TEST(BoneSeparation, LandmarkFarFromTheMaskIsAMissingBoneOrAnError) {
  const LabelMap m = dumbbell(1.5);
  const std::vector<BoneSeed> seeds = {{"l_humerus", {0, 0, -9}}, {"l_ulna", {0, 30, 0}}};
  const BoneSeparationResult r = separate_bones(m, std::nullopt, seeds);
  ASSERT_FALSE(r.missing.empty());
  EXPECT_EQ(r.missing[0].rfind("l_ulna: its landmark at (0.0, 30.0, 0.0) mm LPS is ", 0), 0u) << r.missing[0];
  EXPECT_NE(r.missing[0].find("from the bone mask"), std::string::npos) << r.missing[0];
  ASSERT_NE(r.find("l_humerus"), nullptr);
  EXPECT_EQ(r.find("l_ulna"), nullptr);  // reserved: no heuristic gives the name to another piece
  BoneSeparationOptions strict;
  strict.strict_seeds = true;
  try {
    separate_bones(m, std::nullopt, seeds, strict);
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("'l_ulna'"), std::string::npos) << w;
    EXPECT_NE(w.find("from the bone mask (limit max_seed_distance_mm = 5 mm)"), std::string::npos) << w;
  }
  EXPECT_THROW(separate_bones(m, std::nullopt, {{"a", {0, 0, -9}}, {"a", {0, 0, 9}}}), InvalidInputError);
  EXPECT_THROW(separate_bones(m, std::nullopt, {{"", {0, 0, -9}}}), InvalidInputError);
}

TEST(BoneSeparation, BadInputAndOptions) {
  LabelMap empty = make_mask({8, 8, 8}, dvec3(1.0), [](const dvec3&) { return false; });
  EXPECT_THROW(separate_bones(empty), InvalidInputError);
  BoneSeparationOptions o;
  o.constriction_ratio = 1.5;
  EXPECT_NE(o.validate().find("constriction_ratio"), std::string::npos);
  EXPECT_THROW(separate_bones(dumbbell(1.5), std::nullopt, {}, o), ConfigError);
}

TEST(BoneSeparation, SingleBoneMaskKeepsPlacementAndVoxels) {
  const BoneSeparationResult r = separate_bones(dumbbell(1.5), std::nullopt, {}, no_jump_splits());
  ASSERT_EQ(r.bones.size(), 2u);
  for (const auto& b : r.bones) {
    const LabelMap one = single_bone_mask(r, b.label, 2);
    std::int64_t n = 0;
    dvec3 c(0.0);
    for (std::int64_t k = 0; k < one.geometry.dims[2]; ++k)
      for (std::int64_t j = 0; j < one.geometry.dims[1]; ++j)
        for (std::int64_t i = 0; i < one.geometry.dims[0]; ++i)
          if (one.at(i, j, k)) ++n, c += one.geometry.index_to_physical(dvec3(i, j, k));
    EXPECT_EQ(n, b.voxel_count);
    EXPECT_NEAR(glm::length(c / static_cast<double>(n) - b.centroid), 0.0, 1e-9);
    EXPECT_LT(one.geometry.voxel_count(), r.labels.geometry.voxel_count());
  }
  EXPECT_THROW(single_bone_mask(r, 3), InvalidInputError);
}

TEST(BoneSeparation, AxesFromTheMirrorPlaneAndTheHeavierEnd) {
  // A midline rod along LPS z with a big ball (skull) at +z and a small one (pygostyle) at -z, and a pair
  // of lateral rods at x = +/-8 mm and a ventral plate at y = -6 (so that y = 0 is no mirror plane):
  // the mirror plane is x = 0, anterior +z.
  const LabelMap m = make_mask({40, 30, 120}, dvec3(0.6), [](const dvec3& p) {
    if (std::abs(p.x) <= 6 && std::abs(p.y + 6) <= 0.8 && std::abs(p.z) <= 12) return true;
    return segment_distance(p, dvec3(0, 0, -25), dvec3(0, 0, 20)) <= 1.5 || glm::length(p - dvec3(0, 0, 28)) <= 6 ||
           glm::length(p - dvec3(0, 0, -31)) <= 2.5 || segment_distance(p, dvec3(8, 0, -10), dvec3(8, 0, 10)) <= 1.2 ||
           segment_distance(p, dvec3(-8, 0, -10), dvec3(-8, 0, 10)) <= 1.2;
  });
  const BoneSeparationResult r = separate_bones(m);
  EXPECT_GT(r.axes.left.x, 0.99);
  EXPECT_GT(r.axes.anterior.z, 0.99);
  EXPECT_NEAR(glm::dot(r.axes.dorsal, glm::cross(r.axes.anterior, r.axes.left)), 1.0, 1e-9);
  const SeparatedBone* skull = r.find("skull");
  ASSERT_NE(skull, nullptr);
  EXPECT_NEAR(skull->centroid.z, 28.0, 1.0);
  // With the plane given flipped, left follows the given normal.
  const BoneSeparationResult g = separate_bones(m, Plane{{-1, 0, 0}, {0, 0, 0}});
  EXPECT_TRUE(g.axes.plane_given);
  EXPECT_LT(g.axes.left.x, -0.99);
}

// Found on the phantom family (two of twenty variants, solid bones with no joint space): a pygostyle fused to the
// synsacrum rivals the skull in volume, and the heavier end was taken for the head. When the end pieces are alike,
// the end the midline reaches farther from the centroid is the head: the neck and skull beyond the trunk.
TEST(BoneSeparation, AnteriorFromTheMidlinesReachWhenTheEndsWeighAlike) {
  // A trunk (a thick rod) at -20..0 on LPS z and a thin neck to +36; past gaps of about 3 mm a skull ball of
  // radius 3 at +42 and a tail ball a little larger (radius 3.2) at -29; lateral rods and a ventral plate fix
  // the mirror plane.
  const LabelMap m = make_mask({40, 30, 170}, dvec3(0.6), [](const dvec3& p) {
    if (std::abs(p.x) <= 6 && std::abs(p.y + 6) <= 0.8 && std::abs(p.z + 10) <= 8) return true;
    return segment_distance(p, dvec3(0, 0, -20), dvec3(0, 0, 0)) <= 3.0 ||
           segment_distance(p, dvec3(0, 0, 0), dvec3(0, 0, 35)) <= 1.0 || glm::length(p - dvec3(0, 0, 42)) <= 3.0 ||
           glm::length(p - dvec3(0, 0, -29)) <= 3.2 || segment_distance(p, dvec3(8, 0, -18), dvec3(8, 0, -2)) <= 1.2 ||
           segment_distance(p, dvec3(-8, 0, -18), dvec3(-8, 0, -2)) <= 1.2;
  });
  const BoneSeparationResult r = separate_bones(m);
  EXPECT_GT(r.axes.anterior.z, 0.99) << r.axes.evidence;
  EXPECT_NE(r.axes.evidence.find("the midline reaches"), std::string::npos) << r.axes.evidence;
}

// A mask broken into more pieces than a label map holds (a thin cortex at coarse voxels) is not an error: the 255
// largest pieces are labelled and the warnings say how many smaller ones were left, as specks are.
TEST(BoneSeparation, MoreThan255PiecesKeepsTheLargestAndSaysSo) {
  // 300 cubes on a 10 x 6 x 5 lattice, 2 voxels a side (8 mm3), every tenth 3 voxels a side (27 mm3).
  LabelMap m;
  m.geometry.dims = {50, 30, 25};
  m.geometry.spacing = dvec3(1.0);
  m.voxels.assign(static_cast<std::size_t>(m.geometry.voxel_count()), 0);
  int cube = 0;
  for (int c = 0; c < 5; ++c)
    for (int b = 0; b < 6; ++b)
      for (int a = 0; a < 10; ++a, ++cube) {
        const int side = cube % 10 == 0 ? 3 : 2;
        for (int k = 0; k < side; ++k)
          for (int j = 0; j < side; ++j)
            for (int i = 0; i < side; ++i) m.at(5 * a + i, 5 * b + j, 5 * c + k) = 1;
      }
  const BoneSeparationResult r = separate_bones(m);
  ASSERT_EQ(r.bones.size(), 255u);
  int large = 0;
  for (const SeparatedBone& bone : r.bones) large += bone.voxel_count == 27;
  EXPECT_EQ(large, 30);
  bool said = false;
  for (const std::string& w : r.warnings)
    said |= w.find("300 pieces") != std::string::npos &&
            w.find("the 45 smallest (each at most 8.0 mm3") != std::string::npos;
  EXPECT_TRUE(said);
}

}  // namespace
}  // namespace ivorybill::rig
